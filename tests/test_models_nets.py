"""The batched small-network trainer: its hand-written gradients and Adam against torch's autograd,
torch.optim.Adam and finite differences; each net independent of the others; its errors."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch
from conftest import SAMPLE_LOGS, assert_clean_error, run_cli

from brec_inspect.errors import BrecError
from brec_inspect.models import nets
from brec_inspect.models.aann import AANNComparison
from brec_inspect.stream import EventStream, StreamSource


def _tasks(seed: int) -> list[nets.NetTask]:
    """Random nets of different input/output sizes and lengths (so padding and masked steps both occur)."""
    rng = np.random.default_rng(seed)
    x = rng.random((150, 4)).astype(np.float32)
    y = rng.random((150, 2)).astype(np.float32)
    return [
        nets.NetTask(x, y, 11),
        nets.NetTask(x[:70, :3], x[:70, :3], 12),  # fewer inputs and outputs, a shorter epoch
        nets.NetTask(x[:101], y[:101, :1], 13),  # a last mini-batch of 5 samples
    ]


def _float64(net: nets.Batched) -> nets.Batched:
    return dataclasses.replace(
        net, x=net.x.double(), y=net.y.double(), params=net.params.double(),
        loss_weight=tuple(w.double() for w in net.loss_weight),
    )  # fmt: skip


def _random_batch(seed: int) -> tuple[nets.Batched, torch.Tensor, torch.Tensor, torch.Tensor, int]:
    """Random float64 nets (weights and biases all non-zero) and one mini-batch s of their shuffled data."""
    net = _float64(nets.batched(_tasks(seed), hidden=5, batch_size=32, dev=torch.device("cpu")))
    gen = torch.Generator().manual_seed(seed)
    net = dataclasses.replace(net, params=torch.randn(net.params.shape, generator=gen, dtype=torch.float64))
    xs, ys = net.shuffled()
    s = 3  # the third net's last, partial mini-batch; the second net has no data left here
    return net, xs[:, s * 32 : (s + 1) * 32], ys[:, s * 32 : (s + 1) * 32], net.loss_weight[s], s


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_hand_written_gradient_is_autograds(seed):
    net, xb, yb, weight, s = _random_batch(seed)
    p = net.params.clone().requires_grad_(True)
    (expected,) = torch.autograd.grad(net.loss(net.views(p), xb, yb, weight), p)
    got = nets.gradient(net, net.params, xb, yb, weight)
    assert expected.abs().max() > 1e-3  # a real gradient, not zeros on both sides
    np.testing.assert_allclose(got.numpy(), expected.numpy(), rtol=0, atol=1e-6)
    # Padding carries no gradient: the second net's unused inputs/outputs, and all of it in a batch it lacks.
    assert not (s * 32 < net.n[1]) and torch.all(got[1] == 0)


def test_the_loss_gradient_passes_gradcheck_in_float64():
    net, xb, yb, weight, _ = _random_batch(4)
    layers = tuple(layer.clone().requires_grad_(True) for layer in net.views(net.params))
    assert torch.autograd.gradcheck(lambda *ls: net.loss(ls, xb, yb, weight), layers, eps=1e-6, atol=1e-6)


def test_the_loss_is_each_nets_mean_squared_error():
    net, xb, yb, weight, _ = _random_batch(5)
    _, out = net.forward(net.views(net.params), xb)
    expected = 0.0
    for k, task in enumerate(_tasks(5)):
        rows = int((weight[k, :, 0] > 0).sum())
        if rows:
            cols = task.targets.shape[1]
            expected += float(((out[k, :rows, :cols] - yb[k, :rows, :cols]) ** 2).mean())
    assert float(net.loss(net.views(net.params), xb, yb, weight)) == pytest.approx(
        expected, rel=1e-6
    )  # weights kept in float32


def test_hand_written_adam_is_torch_adam():
    """The whole training (masked steps, bias correction) by hand and with autograd + torch.optim.Adam."""
    tasks = _tasks(6)
    by_hand = nets.train_networks(tasks, hidden=5, epochs=4, batch_size=32, learning_rate=0.01)
    net = nets.batched(tasks, hidden=5, batch_size=32, dev=torch.device("cpu"))
    initial = net.weights(net.params, tasks)
    by_torch = net.weights(nets.train_batched_autograd(net, epochs=4, learning_rate=0.01), tasks)
    for hand, auto, start in zip(by_hand, by_torch, initial, strict=True):
        for name in ("w1", "b1", "w2", "b2"):
            np.testing.assert_allclose(getattr(hand, name), getattr(auto, name), rtol=0, atol=1e-6)
        assert np.abs(hand.w1 - start.w1).max() > 1e-2  # both really trained


def _stream(x: np.ndarray) -> EventStream:
    sensors = tuple(f"s{i}" for i in range(x.shape[1] - 2))
    return EventStream(
        np.arange(len(x)) / 10.0,
        x[:, :-2],
        x[:, -2:],
        sensors,
        ("left", "right"),
        StreamSource("mem", "test"),
    )


def test_changing_one_skills_data_leaves_the_other_skills_net_unchanged():
    rng = np.random.default_rng(7)
    a, b, b_other = rng.random((120, 5)), rng.random((90, 5)), rng.random((200, 5)) * 0.5
    one = AANNComparison(epochs=3, seed=2).fit({"A": [_stream(a)], "B": [_stream(b)]}).state_arrays()
    two = AANNComparison(epochs=3, seed=2).fit({"A": [_stream(a)], "B": [_stream(b_other)]}).state_arrays()
    # The same up to float32 rounding: with B longer, A's Adam update takes the masked code path.
    for name in ("w1", "b1", "w2", "b2"):
        np.testing.assert_allclose(one[f"aann/A/{name}"], two[f"aann/A/{name}"], rtol=0, atol=1e-6)
    assert np.abs(one["aann/B/w1"] - two["aann/B/w1"]).max() > 1e-3


def test_settings_errors_name_the_parameter():
    tasks = _tasks(8)
    with pytest.raises(BrecError, match=r"^hidden must be >= 1, got 0$"):
        nets.train_networks(tasks, hidden=0, epochs=1)
    with pytest.raises(BrecError, match=r"^epochs must be >= 0, got -1$"):
        nets.train_networks(tasks, hidden=5, epochs=-1)
    with pytest.raises(BrecError, match=r"^batch_size must be >= 1, got 0$"):
        nets.train_networks(tasks, hidden=5, epochs=1, batch_size=0)
    with pytest.raises(BrecError, match=r"^device 'nonsense' is not a torch device"):
        nets.train_networks(tasks, hidden=5, epochs=1, device="nonsense")


def test_cuda_without_a_gpu_is_a_one_line_error(tmp_path):
    if torch.cuda.is_available():
        pytest.skip("this machine has a GPU")
    with pytest.raises(BrecError, match=r"^device 'cuda': this torch build or machine has no CUDA GPU"):
        nets.train_networks(_tasks(9), hidden=5, epochs=1, device="cuda")
    result = run_cli(
        "train", "-o", tmp_path / "x.brec", "A=sample_logs/skills/FLW.csv", "--device", "cuda", "-q"
    )
    assert_clean_error(result, "CUDA")
    assert not (tmp_path / "x.brec").exists()


def _torch_and_numpy_outputs(net: nets.NetWeights, inputs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    from brec_inspect.models.net_weights import predict

    return nets.torch_predict(net, inputs, "cpu"), predict(net, inputs, "cpu")


def test_numpy_forward_is_torchs_on_the_default_library():
    """The forward pass that scores logs on the CPU (NumPy) against torch's, every net of the library."""
    from brec_inspect.importers import load_log
    from brec_inspect.models.library import SkillLibrary, default_library_path
    from brec_inspect.stream import resample

    library = SkillLibrary.load(default_library_path())
    scaled, _ = library.scale(resample(load_log(SAMPLE_LOGS / "slalom_demonstration.csv"), 10.0))
    checked = 0
    for net in library.recognizers["aann"].networks_:
        by_torch, by_numpy = _torch_and_numpy_outputs(net, scaled.events)
        np.testing.assert_allclose(by_numpy, by_torch, rtol=0, atol=1e-6)
        checked += 1
    for net in library.recognizers["beta"].controllers_:
        by_torch, by_numpy = _torch_and_numpy_outputs(net, scaled.x)
        np.testing.assert_allclose(by_numpy, by_torch, rtol=0, atol=1e-6)
        assert by_numpy.dtype == np.float64 and by_numpy.shape == (scaled.n_samples, scaled.y.shape[1])
        assert by_numpy.flags.c_contiguous  # a row per sample in memory too, as torch gave: sums over a row
        checked += 1
    assert checked == 2 * len(library.skills)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_numpy_forward_is_torchs_on_random_nets(seed):
    rng = np.random.default_rng(seed)
    d_in, hidden, d_out = rng.integers(1, 12), rng.integers(1, 9), rng.integers(1, 12)
    net = nets.NetWeights(
        *(rng.uniform(-1, 1, shape).astype(np.float32) for shape in ((d_in, hidden), (hidden,),
                                                                       (hidden, d_out), (d_out,)))
    )  # fmt: skip
    inputs = rng.uniform(-0.2, 1.2, (5000, d_in))
    by_torch, by_numpy = _torch_and_numpy_outputs(net, inputs)
    np.testing.assert_allclose(by_numpy, by_torch, rtol=0, atol=1e-6)
    assert np.abs(by_torch).max() > 0.1  # real outputs, not zeros on both sides


def test_a_device_other_than_the_cpu_is_still_checked_when_scoring():
    from brec_inspect.models.net_weights import predict

    net = nets.NetWeights(np.ones((2, 3), np.float32), np.zeros(3, np.float32), np.ones((3, 1), np.float32),
                          np.zeros(1, np.float32))  # fmt: skip
    with pytest.raises(BrecError, match=r"^device 'nonsense' is not a torch device"):
        predict(net, np.zeros((4, 2)), "nonsense")
