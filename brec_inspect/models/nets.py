"""Small one-hidden-layer networks (paper §IV: "one hidden layer with five nodes"), trained all at once.

β-Comparison needs one controller x → y per skill and AANN-Comparison one auto-associative net e → e per
skill. Each of these nets is tiny (≈100 weights), so training them one after another is dominated by the
per-step overhead of torch, not by arithmetic. Here every net of a library is one slice of a batched
model: a step is a handful of batched matrix products for all nets together, with the two layers'
gradients and Adam written out by hand (`train_batched`; `train_batched_autograd` is the same training
with torch's autograd and torch.optim.Adam, checked against it in the tests). Nets of different sizes are
zero-padded to the largest; padded inputs are zero and padded outputs carry no loss, so their weights get
zero gradient and never move (they are cut off again before the weights are returned).

Each net has its own seed (initial weights and the order of its mini-batches) and takes steps only while
it has data left in an epoch, so a net trained here is the net it would be if it were trained alone:
adding a skill to a library does not change the other skills' networks.

Scoring needs only the forward pass, which brec_inspect.models.net_weights runs without torch on the CPU;
`torch_predict` here is that forward pass on another device.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, replace

import numpy as np
import torch

from brec_inspect.errors import BrecError
from brec_inspect.models.base import ProgressFn
from brec_inspect.models.net_weights import BATCH_SIZE, LEARNING_RATE, NetTask, NetWeights

ADAM_BETAS = (0.9, 0.999)
ADAM_EPS = 1e-8

_FUSED_ADAM_DEVICES = ("cpu", "cuda")
"""Where torch.optim.Adam runs as one fused kernel per step (the same update; measured on the default
library's ten nets: training 25 % faster on the CPU than Adam's default per-tensor loop)."""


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
    """The torch device named `device`, with a one-line error where it does not exist."""
    try:
        dev = torch.device(device)
    except (RuntimeError, ValueError) as err:
        raise BrecError(f"device {device!r} is not a torch device ({err})") from err
    if dev.type == "cuda" and not torch.cuda.is_available():
        raise BrecError(f"device {device!r}: this torch build or machine has no CUDA GPU; use device 'cpu'")
    if dev.type == "mps" and not torch.backends.mps.is_available():
        raise BrecError(f"device {device!r}: MPS is not available here; use device 'cpu'")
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
    if hidden < 1:
        raise BrecError(f"hidden must be >= 1, got {hidden}")
    if epochs < 0:
        raise BrecError(f"epochs must be >= 0, got {epochs}")
    if batch_size < 1:
        raise BrecError(f"batch_size must be >= 1, got {batch_size}")
    if not tasks:
        return []
    dev = torch_device(device)
    with _one_thread(dev):
        net = batched(tasks, hidden, batch_size, dev)
        return net.weights(train_batched(net, epochs, learning_rate, progress), tasks)


def torch_predict(weights: NetWeights, inputs: np.ndarray, device: str = "cpu") -> np.ndarray:
    """The net's output for every row of `inputs` (n, d_in) → (n, d_out), float64, computed by torch on
    `device` (`net_weights.predict` runs it for any device but the CPU)."""
    dev = torch_device(device)
    with torch.no_grad(), _one_thread(dev):
        xt = torch.as_tensor(np.asarray(inputs, dtype=np.float32), device=dev)
        w1, b1, w2, b2 = (
            torch.as_tensor(a, device=dev) for a in (weights.w1, weights.b1, weights.w2, weights.b2)
        )
        out = torch.tanh(xt @ w1 + b1) @ w2 + b2
    return out.cpu().numpy().astype(np.float64)


@dataclass(frozen=True)
class Batched:
    """Every net's data and initial weights, zero-padded into batched tensors (net k is row k).

    x (k, n_max, d_in) and y (k, n_max, d_out) hold the samples; params (k, P) the flat initial weights
    (see `views`); loss_weight[s] (k, B, d_out) = 1 / (valid samples × real outputs) on the valid cells of
    mini-batch s and 0 on padding, so that Σ loss_weight · (out − y)² is each net's mean squared error.
    """

    x: torch.Tensor
    y: torch.Tensor
    params: torch.Tensor
    loss_weight: tuple[torch.Tensor, ...]
    n: np.ndarray
    hidden: int
    batch_size: int
    generators: tuple[torch.Generator, ...]

    @property
    def d_in(self) -> int:
        return self.x.shape[2]

    @property
    def d_out(self) -> int:
        return self.y.shape[2]

    @property
    def steps_per_epoch(self) -> int:
        return math.ceil(int(self.n.max()) / self.batch_size)

    def views(self, p: torch.Tensor) -> tuple[torch.Tensor, ...]:
        """w1 (k, d_in, h), b1 (k, 1, h), w2 (k, h, d_out), b2 (k, 1, d_out) as views into flat p (k, P)."""
        k, d_in, hidden, d_out = p.shape[0], self.d_in, self.hidden, self.d_out
        a = d_in * hidden
        b = a + hidden
        c = b + hidden * d_out
        return (
            p[:, :a].view(k, d_in, hidden),
            p[:, a:b].view(k, 1, hidden),
            p[:, b:c].view(k, hidden, d_out),
            p[:, c:].view(k, 1, d_out),
        )

    def shuffled(self) -> tuple[torch.Tensor, torch.Tensor]:
        """This epoch's samples of every net in its own random order (one draw per net and epoch), padded
        to whole mini-batches: mini-batch s is then the slice [s·B, (s+1)·B) of the sample axis."""
        k = len(self.n)
        order = torch.zeros(k, self.steps_per_epoch * self.batch_size, dtype=torch.long)
        for i, g in enumerate(self.generators):
            order[i, : self.n[i]] = torch.randperm(int(self.n[i]), generator=g)
        order = order.to(self.x.device)
        xs = torch.gather(self.x, 1, order[:, :, None].expand(-1, -1, self.d_in))
        ys = torch.gather(self.y, 1, order[:, :, None].expand(-1, -1, self.d_out))
        return xs, ys

    def forward(self, layers: Sequence[torch.Tensor], xb: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Hidden activations (k, B, h) and outputs (k, B, d_out) of the nets (w1, b1, w2, b2) on xb."""
        w1, b1, w2, b2 = layers
        h = torch.tanh(torch.baddbmm(b1, xb, w1))
        return h, torch.baddbmm(b2, h, w2)

    def loss(
        self, layers: Sequence[torch.Tensor], xb: torch.Tensor, yb: torch.Tensor, weight: torch.Tensor
    ) -> torch.Tensor:
        """Σ over nets of each net's mean squared error on its mini-batch: the nets' losses are independent
        sums, so the gradient of this total with respect to net k's weights is net k's own gradient."""
        _, out = self.forward(layers, xb)
        return ((out - yb).square() * weight).sum()

    def reordered(self, order: np.ndarray) -> Batched:
        """The same nets in the order `order` (row i of the result is net order[i] of this one)."""
        idx = torch.as_tensor(order, device=self.x.device)
        return replace(
            self, x=self.x[idx], y=self.y[idx], params=self.params[idx],
            loss_weight=tuple(w[idx] for w in self.loss_weight), n=self.n[order],
            generators=tuple(self.generators[i] for i in order),
        )  # fmt: skip

    def weights(self, p: torch.Tensor, tasks: Sequence[NetTask]) -> list[NetWeights]:
        """The trained weights p (k, P), cut back to each net's true input and output sizes."""
        w1, b1, w2, b2 = (a.detach().cpu().numpy() for a in self.views(p))
        out = []
        for i, t in enumerate(tasks):
            di, do = t.inputs.shape[1], t.targets.shape[1]
            out.append(
                NetWeights(w1[i, :di].copy(), b1[i, 0].copy(), w2[i, :, :do].copy(), b2[i, 0, :do].copy())
            )
        return out


def batched(tasks: Sequence[NetTask], hidden: int, batch_size: int, dev: torch.device) -> Batched:
    """Pad every task's data into one Batched and draw each net's initial weights from its own seed."""
    k = len(tasks)
    n = np.asarray([len(t.inputs) for t in tasks])
    if n.min() == 0:
        raise BrecError("cannot train a network on a demonstration with no samples")
    d_in = max(t.inputs.shape[1] for t in tasks)
    d_out = max(t.targets.shape[1] for t in tasks)
    x = torch.zeros(k, int(n.max()), d_in)
    y = torch.zeros(k, int(n.max()), d_out)
    out_mask = np.zeros((k, d_out))
    params = torch.zeros(k, d_in * hidden + hidden + hidden * d_out + d_out)
    generators = []
    for i, t in enumerate(tasks):
        x[i, : n[i], : t.inputs.shape[1]] = torch.as_tensor(t.inputs, dtype=torch.float32)
        y[i, : n[i], : t.targets.shape[1]] = torch.as_tensor(t.targets, dtype=torch.float32)
        out_mask[i, : t.targets.shape[1]] = 1.0
        generators.append(torch.Generator().manual_seed(int(t.seed)))
    steps = math.ceil(int(n.max()) / batch_size)
    loss_weight = []
    for s in range(steps):
        position = s * batch_size + np.arange(batch_size)
        valid = (position[None, :] < n[:, None]).astype(np.float64)  # (k, B)
        n_valid = np.maximum(valid.sum(axis=1), 1.0)
        w = valid[:, :, None] * out_mask[:, None, :] / (n_valid * out_mask.sum(axis=1))[:, None, None]
        loss_weight.append(torch.as_tensor(w, dtype=torch.float32, device=dev))
    net = Batched(x, y, params, tuple(loss_weight), n, hidden, batch_size, tuple(generators))
    for i, t in enumerate(tasks):
        _init_params(net.views(params[i : i + 1]), t.inputs.shape[1], t.targets.shape[1], generators[i])
    return replace(net, x=x.to(dev), y=y.to(dev), params=params.to(dev))


def _init_params(views: tuple[torch.Tensor, ...], d_in: int, d_out: int, g: torch.Generator) -> None:
    """Glorot-uniform weights on the net's true (unpadded) inputs and outputs, zero biases."""
    w1, _, w2, _ = views
    hidden = w1.shape[2]
    lim1 = math.sqrt(6.0 / (d_in + hidden))
    lim2 = math.sqrt(6.0 / (hidden + d_out))
    w1[0, :d_in] = (torch.rand(d_in, hidden, generator=g) * 2 - 1) * lim1
    w2[0, :, :d_out] = (torch.rand(hidden, d_out, generator=g) * 2 - 1) * lim2


def train_batched_autograd(
    net: Batched, epochs: int, learning_rate: float, progress: ProgressFn | None = None
) -> torch.Tensor:
    """`train_batched` with torch's autograd and torch.optim.Adam: the reference it is tested against and
    the trainer to switch to when the network's shape changes (no gradient to re-derive).

    A net takes a step only while it has data left in the epoch. Nets with the same number of mini-batches
    per epoch take their steps together, so each such group is one parameter tensor of the optimizer;
    with the groups sorted longest first, the nets that step at mini-batch s are a prefix of the batch.
    A group that does not step has no gradient, and Adam leaves its weights and moments alone, so every
    net's Adam state counts its own steps only.
    """
    per_epoch = -(-net.n // net.batch_size)  # mini-batches per epoch of each net
    order = np.argsort(-per_epoch, kind="stable")
    net = net.reordered(order)
    per_epoch = per_epoch[order]
    starts = np.flatnonzero(np.r_[True, per_epoch[1:] != per_epoch[:-1]])
    stops = np.r_[starts[1:], len(order)]
    groups = [
        tuple(layer.clone().requires_grad_(True) for layer in net.views(net.params[a:b]))
        for a, b in zip(starts, stops, strict=True)
    ]
    dev = net.params.device
    optimizer = torch.optim.Adam(
        [layer for group in groups for layer in group], lr=learning_rate, betas=ADAM_BETAS, eps=ADAM_EPS,
        fused=dev.type in _FUSED_ADAM_DEVICES,
    )  # fmt: skip
    b = net.batch_size
    stepping = [int((per_epoch[starts] > s).sum()) for s in range(net.steps_per_epoch)]  # groups
    for epoch in range(epochs):
        xs, ys = net.shuffled()
        for s, g in enumerate(stepping):
            k = int(stops[g - 1])
            layers = groups[0] if g == 1 else [torch.cat(same) for same in zip(*groups[:g], strict=True)]
            batch = slice(s * b, (s + 1) * b)
            loss = net.loss(layers, xs[:k, batch], ys[:k, batch], net.loss_weight[s][:k])
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            optimizer.step()
        if progress is not None:
            progress(epoch + 1, epochs)
    with torch.no_grad():
        flat = torch.cat(
            [torch.cat([layer.reshape(len(layer), -1) for layer in group], 1) for group in groups]
        )
        trained = torch.empty_like(net.params)
        trained[torch.as_tensor(order, device=dev)] = flat
    return trained


def train_batched(
    net: Batched, epochs: int, learning_rate: float, progress: ProgressFn | None = None
) -> torch.Tensor:
    """Mini-batch Adam on every net at once, gradients and Adam written out by hand (`gradient`): the
    trained params (k, P), laid out as `net.params`. Adam's moments and step count are kept per net and
    masked where a net has no data left in the epoch. The same training as `train_batched_autograd`
    (tests/test_models_nets.py checks the two agree to 1e-6), measured faster (bench/train_nets.py)."""
    p = net.params.clone()
    k = p.shape[0]
    m = torch.zeros_like(p)
    v = torch.zeros_like(p)
    beta1, beta2 = ADAM_BETAS
    b = net.batch_size
    active = [(s * b < net.n) for s in range(net.steps_per_epoch)]
    masks = [torch.as_tensor(a[:, None], device=p.device) for a in active]
    adam_steps = np.zeros(k)
    for epoch in range(epochs):
        xs, ys = net.shuffled()
        for s in range(net.steps_per_epoch):
            batch = slice(s * b, (s + 1) * b)
            grad = gradient(net, p, xs[:, batch], ys[:, batch], net.loss_weight[s])
            adam_steps += active[s]
            if active[s].all():
                m.mul_(beta1).add_(grad, alpha=1 - beta1)
                v.mul_(beta2).addcmul_(grad, grad, value=1 - beta2)
            else:  # some nets have no data left this epoch: they keep their state
                m.copy_(torch.where(masks[s], m * beta1 + (1 - beta1) * grad, m))
                v.copy_(torch.where(masks[s], v * beta2 + (1 - beta2) * grad * grad, v))
            t = np.maximum(adam_steps, 1)
            step = np.where(active[s], learning_rate / (1 - beta1**t), 0.0)
            root = 1.0 / np.sqrt(1 - beta2**t)
            factors = torch.as_tensor(np.stack([step, root]), dtype=torch.float32, device=p.device)
            p.addcdiv_(m * factors[0, :, None], v.sqrt() * factors[1, :, None] + ADAM_EPS, value=-1.0)
        if progress is not None:
            progress(epoch + 1, epochs)
    return p


def gradient(
    net: Batched, p: torch.Tensor, xb: torch.Tensor, yb: torch.Tensor, weight: torch.Tensor
) -> torch.Tensor:
    """d(net.loss)/dp for all nets at once, written out for the two layers (k, P): what autograd would give,
    in fewer operations."""
    w2 = net.views(p)[2]
    h, out = net.forward(net.views(p), xb)
    d_out_grad = (out - yb).mul_(weight).mul_(2.0)
    g_w2 = torch.bmm(h.transpose(1, 2), d_out_grad)
    g_b2 = d_out_grad.sum(dim=1)
    d_pre = torch.bmm(d_out_grad, w2.transpose(1, 2)).mul_(1 - h * h)
    g_w1 = torch.bmm(xb.transpose(1, 2), d_pre)
    g_b1 = d_pre.sum(dim=1)
    k = p.shape[0]
    return torch.cat([g_w1.reshape(k, -1), g_b1, g_w2.reshape(k, -1), g_b2], dim=1)
