"""Small one-hidden-layer networks (paper §IV: "one hidden layer with five nodes"), trained all at once.

β-Comparison needs one controller x → y per skill and AANN-Comparison one auto-associative net e → e per
skill. Each of these nets is tiny (≈100 weights), so training them one after another is dominated by the
per-step overhead of torch, not by arithmetic. Here every net of a library is one slice of a batched
model: a step is a handful of batched matrix products for all nets together, with the gradients written
out by hand (two layers) and Adam applied to one flat parameter tensor. Nets of different sizes are
zero-padded to the largest; padded inputs are zero and padded outputs carry no loss, so their weights get
zero gradient and never move (they are cut off again before the weights are returned).

Each net has its own seed (initial weights and the order of its mini-batches) and takes steps only while
it has data left in an epoch (Adam is masked per net), so a net trained here is the net it would be if it
were trained alone: adding a skill to a library does not change the other skills' networks.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np
import torch

from brec_inspect.errors import BrecError
from brec_inspect.models.base import ProgressFn

BATCH_SIZE = 32
"""Mini-batch size. The paper counts training in epochs (100); with batches of 32 a 4000-sample demonstration
gives 125 updates per epoch, enough for a 5-node net to converge within the paper's 100 epochs."""

LEARNING_RATE = 0.01
"""Adam step size; measured: the reconstruction loss of the sample skills levels off well before epoch 100."""

_ADAM_BETAS = (0.9, 0.999)
_ADAM_EPS = 1e-8


@dataclass(frozen=True)
class NetTask:
    """One network to train: inputs (n, d_in) → targets (n, d_out), float, with its own seed."""

    inputs: np.ndarray
    targets: np.ndarray
    seed: int


@dataclass(frozen=True)
class NetWeights:
    """A trained net: out = tanh(x @ w1 + b1) @ w2 + b2. Shapes (d_in, h), (h,), (h, d_out), (d_out,)."""

    w1: np.ndarray
    b1: np.ndarray
    w2: np.ndarray
    b2: np.ndarray

    def arrays(self, prefix: str) -> dict[str, np.ndarray]:
        return {
            f"{prefix}/w1": self.w1,
            f"{prefix}/b1": self.b1,
            f"{prefix}/w2": self.w2,
            f"{prefix}/b2": self.b2,
        }

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray], prefix: str) -> NetWeights:
        return cls(*(np.asarray(arrays[f"{prefix}/{k}"], dtype=np.float32) for k in ("w1", "b1", "w2", "b2")))


@contextmanager
def _one_thread(dev: torch.device) -> Iterator[None]:
    """Run torch on one CPU thread: these nets are far too small to gain from more, and on a busy machine
    (measured: 2 cores, several other processes) two threads made training 40x slower by waiting on each
    other at every one of the thousands of tiny operations."""
    if dev.type != "cpu":
        yield
        return
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(before)


def torch_device(device: str) -> torch.device:
    """The torch device for `--device`, with a one-line error where it does not exist."""
    try:
        dev = torch.device(device)
    except (RuntimeError, ValueError) as err:
        raise BrecError(f"--device {device!r} is not a torch device ({err})") from err
    if dev.type == "cuda" and not torch.cuda.is_available():
        raise BrecError(f"--device {device}: this torch build or machine has no CUDA GPU; use --device cpu")
    if dev.type == "mps" and not torch.backends.mps.is_available():
        raise BrecError(f"--device {device}: MPS is not available here; use --device cpu")
    return dev


def train_networks(
    tasks: Sequence[NetTask],
    hidden: int,
    epochs: int,
    device: str = "cpu",
    batch_size: int = BATCH_SIZE,
    learning_rate: float = LEARNING_RATE,
    progress: ProgressFn | None = None,
) -> list[NetWeights]:
    """Train every task's net for `epochs` passes over its own data (mini-batch Adam, mean squared error).

    Deterministic on the CPU for given seeds: each net draws from its own torch.Generator, the global RNG is
    never used (torch runs on one thread meanwhile, see _one_thread).
    """
    if hidden < 1 or epochs < 0:
        raise BrecError(f"--hidden must be >= 1 and --epochs >= 0, got {hidden} and {epochs}")
    if not tasks:
        return []
    dev = torch_device(device)
    with _one_thread(dev):
        return _train(tasks, hidden, epochs, dev, batch_size, learning_rate, progress)


def _train(
    tasks: Sequence[NetTask],
    hidden: int,
    epochs: int,
    dev: torch.device,
    batch_size: int,
    learning_rate: float,
    progress: ProgressFn | None,
) -> list[NetWeights]:
    k = len(tasks)
    n = [len(t.inputs) for t in tasks]
    if min(n) == 0:
        raise BrecError("cannot train a network on a demonstration with no samples")
    d_in = max(t.inputs.shape[1] for t in tasks)
    d_out = max(t.targets.shape[1] for t in tasks)
    n_max = max(n)

    x = torch.zeros(k, n_max, d_in)
    y = torch.zeros(k, n_max, d_out)
    out_mask = np.zeros((k, d_out))
    p = torch.zeros(k, _n_params(d_in, hidden, d_out))
    generators = []
    for i, t in enumerate(tasks):
        x[i, : n[i], : t.inputs.shape[1]] = torch.as_tensor(t.inputs, dtype=torch.float32)
        y[i, : n[i], : t.targets.shape[1]] = torch.as_tensor(t.targets, dtype=torch.float32)
        out_mask[i, : t.targets.shape[1]] = 1.0
        g = torch.Generator().manual_seed(int(t.seed))
        generators.append(g)
        _init_params(_views(p[i : i + 1], d_in, hidden, d_out), t.inputs.shape[1], t.targets.shape[1], g)
    x, y, p = x.to(dev), y.to(dev), p.to(dev)
    m = torch.zeros_like(p)
    v = torch.zeros_like(p)
    beta1, beta2 = _ADAM_BETAS
    steps_per_epoch = math.ceil(n_max / batch_size)
    plan = _BatchPlan.make(np.asarray(n), steps_per_epoch, batch_size, out_mask, dev)
    adam_steps = np.zeros(k)

    for epoch in range(epochs):
        # One gather per epoch puts every net's shuffled samples in order; batches are then plain slices.
        order = torch.zeros(k, steps_per_epoch * batch_size, dtype=torch.long)
        for i, g in enumerate(generators):
            order[i, : n[i]] = torch.randperm(n[i], generator=g)
        order = order.to(dev)
        xs = torch.gather(x, 1, order[:, :, None].expand(-1, -1, d_in))
        ys = torch.gather(y, 1, order[:, :, None].expand(-1, -1, d_out))
        for s in range(steps_per_epoch):
            batch = slice(s * batch_size, (s + 1) * batch_size)
            grad = _gradient(p, xs[:, batch], ys[:, batch], plan.loss_weight[s], d_in, hidden, d_out)
            active = plan.active[s]
            adam_steps += active
            if active.all():
                m.mul_(beta1).add_(grad, alpha=1 - beta1)
                v.mul_(beta2).addcmul_(grad, grad, value=1 - beta2)
            else:  # some nets have no data left this epoch: they keep their state
                mask = plan.active_mask[s]
                m.copy_(torch.where(mask, m * beta1 + (1 - beta1) * grad, m))
                v.copy_(torch.where(mask, v * beta2 + (1 - beta2) * grad * grad, v))
            t = np.maximum(adam_steps, 1)
            step = np.where(active, learning_rate / (1 - beta1**t), 0.0)
            root = 1.0 / np.sqrt(1 - beta2**t)
            factors = torch.as_tensor(np.stack([step, root]), dtype=torch.float32, device=dev)
            p.addcdiv_(m * factors[0, :, None], v.sqrt() * factors[1, :, None] + _ADAM_EPS, value=-1.0)
        if progress is not None:
            progress(epoch + 1, epochs)

    p_cpu = p.cpu()
    weights = []
    for i, t in enumerate(tasks):
        w1, b1, w2, b2 = (a[0].numpy().copy() for a in _views(p_cpu[i : i + 1], d_in, hidden, d_out))
        di, do = t.inputs.shape[1], t.targets.shape[1]
        weights.append(NetWeights(w1[:di], b1[0], w2[:, :do], b2[0, :do]))
    return weights


def predict(weights: NetWeights, inputs: np.ndarray, device: str = "cpu") -> np.ndarray:
    """The net's output for every row of `inputs` (n, d_in) → (n, d_out), float64."""
    dev = torch_device(device)
    with torch.no_grad(), _one_thread(dev):
        xt = torch.as_tensor(np.asarray(inputs, dtype=np.float32), device=dev)
        w1, b1, w2, b2 = (
            torch.as_tensor(a, device=dev) for a in (weights.w1, weights.b1, weights.w2, weights.b2)
        )
        out = torch.tanh(xt @ w1 + b1) @ w2 + b2
    return out.cpu().numpy().astype(np.float64)


def _n_params(d_in: int, hidden: int, d_out: int) -> int:
    return d_in * hidden + hidden + hidden * d_out + d_out


def _views(p: torch.Tensor, d_in: int, hidden: int, d_out: int) -> tuple[torch.Tensor, ...]:
    """w1 (k, d_in, h), b1 (k, 1, h), w2 (k, h, d_out), b2 (k, 1, d_out) as views into the flat p (k, P)."""
    k = p.shape[0]
    a = d_in * hidden
    b = a + hidden
    c = b + hidden * d_out
    return (
        p[:, :a].view(k, d_in, hidden),
        p[:, a:b].view(k, 1, hidden),
        p[:, b:c].view(k, hidden, d_out),
        p[:, c:].view(k, 1, d_out),
    )


def _init_params(views: tuple[torch.Tensor, ...], d_in: int, d_out: int, g: torch.Generator) -> None:
    """Glorot-uniform weights on the net's true (unpadded) inputs and outputs, zero biases."""
    w1, _, w2, _ = views
    hidden = w1.shape[2]
    lim1 = math.sqrt(6.0 / (d_in + hidden))
    lim2 = math.sqrt(6.0 / (hidden + d_out))
    w1[0, :d_in] = (torch.rand(d_in, hidden, generator=g) * 2 - 1) * lim1
    w2[0, :, :d_out] = (torch.rand(hidden, d_out, generator=g) * 2 - 1) * lim2


def _gradient(
    p: torch.Tensor,
    xb: torch.Tensor,
    yb: torch.Tensor,
    loss_weight: torch.Tensor,
    d_in: int,
    hidden: int,
    d_out: int,
) -> torch.Tensor:
    """d(loss)/dp for all nets at once, loss_k = Σ_cells loss_weight · (out − y)² (see _BatchPlan)."""
    w1, b1, w2, b2 = _views(p, d_in, hidden, d_out)
    h = torch.tanh(torch.baddbmm(b1, xb, w1))
    out = torch.baddbmm(b2, h, w2)
    d_out_grad = (out - yb).mul_(loss_weight)
    g_w2 = torch.bmm(h.transpose(1, 2), d_out_grad)
    g_b2 = d_out_grad.sum(dim=1)
    d_pre = torch.bmm(d_out_grad, w2.transpose(1, 2)).mul_(1 - h * h)
    g_w1 = torch.bmm(xb.transpose(1, 2), d_pre)
    g_b1 = d_pre.sum(dim=1)
    k = p.shape[0]
    return torch.cat([g_w1.reshape(k, -1), g_b1, g_w2.reshape(k, -1), g_b2], dim=1)


@dataclass(frozen=True)
class _BatchPlan:
    """What is the same in every epoch: which nets have data in batch s, and each cell's loss weight.

    loss_weight[s] (k, B, d_out) = 2 / (valid samples × real outputs) on valid cells, 0 on padding, so that
    (out − y) · loss_weight is the gradient of each net's mean squared error.
    """

    loss_weight: tuple[torch.Tensor, ...]
    active: tuple[np.ndarray, ...]
    active_mask: tuple[torch.Tensor, ...]

    @classmethod
    def make(
        cls, n: np.ndarray, steps: int, batch_size: int, out_mask: np.ndarray, dev: torch.device
    ) -> _BatchPlan:
        weights, active, masks = [], [], []
        for s in range(steps):
            position = s * batch_size + np.arange(batch_size)
            valid = (position[None, :] < n[:, None]).astype(np.float64)  # (k, B)
            n_valid = np.maximum(valid.sum(axis=1), 1.0)
            w = (
                2.0
                * valid[:, :, None]
                * out_mask[:, None, :]
                / (n_valid * out_mask.sum(axis=1))[:, None, None]
            )
            weights.append(torch.as_tensor(w, dtype=torch.float32, device=dev))
            act = valid.sum(axis=1) > 0
            active.append(act)
            masks.append(torch.as_tensor(act[:, None], device=dev))
        return cls(tuple(weights), tuple(active), tuple(masks))
