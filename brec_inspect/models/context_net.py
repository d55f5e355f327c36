"""Context-Comparison's other classifier: a small net trained with torch, or a seed ensemble of them.

    α_t(β) = softmax(W2 · tanh(W1 · z_t + b1) + b2)_β,   z_t the standardised window features

(a multinomial logistic model with `hidden=0`). It was Context-Comparison's classifier until the forest
(brec_inspect.models.forest) measured better on every random draw (docs/experiments.md, "A forest for
Context-Comparison"); libraries written with it load and score as they did, and `classifier="net"` still
trains it. Its state is plain arrays: each layer's weights and bias, input first (`context/w0`,
`context/b0`, …); an ensemble's further members stacked under EXTRA_MEMBERS. Scoring is NumPy.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from brec_inspect.errors import BrecError
from brec_inspect.models.base import ProgressFn

Layers = list[tuple[np.ndarray, np.ndarray]]
"""One net: (weights (inputs, outputs), bias (outputs,)) per layer, input first."""

EXTRA_MEMBERS = "context/extra_members/"
"""Where the layers of an ensemble's members after the first are stored, stacked along a first axis
(`context/extra_members/w0` is (members - 1, features, hidden)); the first member's are `context/w0` …,
so a one-net library has exactly the arrays of one written before ensembles."""

NET_ARRAYS = tuple(f"context/{kind}{i}" for i in (0, 1) for kind in "wb") + tuple(
    f"{EXTRA_MEMBERS}{kind}{i}" for i in (0, 1) for kind in "wb"
)
"""Every array a net (or an ensemble of one hidden layer) may hold."""


def member_seed(seed: int, member: int) -> int:
    """The seed of an ensemble's member: the recognizer's own for the first (so a one-net recognizer is
    the one `seed` always trained), one drawn from both for the others (NumPy's SeedSequence, so not
    another small seed's first member, as `seed + member` would be)."""
    if member == 0:
        return seed
    return int(np.random.SeedSequence([seed, member]).generate_state(1, np.uint64)[0] >> np.uint64(1))


def train_net(
    z: np.ndarray, labels: np.ndarray, n_classes: int, hidden: int, epochs: int, batch_size: int, seed: int,
    progress: ProgressFn | None,
) -> Layers:  # fmt: skip
    """One net trained on standardised features z with its own start and batch order (`seed`), every class
    weighted the same however many frames it has."""
    import torch  # only training needs it: scoring (`net_probabilities`) is NumPy

    torch.manual_seed(seed)
    inputs = torch.as_tensor(z, dtype=torch.float32)
    targets = torch.as_tensor(labels, dtype=torch.int64)
    k = n_classes
    if hidden > 0:
        model = torch.nn.Sequential(
            torch.nn.Linear(z.shape[1], hidden), torch.nn.Tanh(), torch.nn.Linear(hidden, k)
        )
    else:
        model = torch.nn.Sequential(torch.nn.Linear(z.shape[1], k))
    counts = np.bincount(labels, minlength=k).astype(np.float64)
    weight = torch.as_tensor(len(labels) / (k * np.maximum(counts, 1.0)), dtype=torch.float32)
    loss_fn = torch.nn.CrossEntropyLoss(weight=weight)
    optimiser = torch.optim.Adam(model.parameters(), lr=0.01, weight_decay=1e-4)
    generator = torch.Generator().manual_seed(seed)
    before = torch.get_num_threads()
    torch.set_num_threads(1)  # a small model: more threads only wait on each other on a busy machine
    try:
        for epoch in range(epochs):
            order = torch.randperm(len(targets), generator=generator)
            for batch in order.split(batch_size):
                optimiser.zero_grad()
                loss_fn(model(inputs[batch]), targets[batch]).backward()
                optimiser.step()
            if progress is not None:
                progress(epoch + 1, epochs)
    finally:
        torch.set_num_threads(before)
    layers = [m for m in model if isinstance(m, torch.nn.Linear)]
    return [
        (m.weight.detach().numpy().T.astype(np.float64), m.bias.detach().numpy().astype(np.float64))
        for m in layers
    ]


def net_probabilities(members: list[Layers], standardised: np.ndarray) -> np.ndarray:
    """The mean of the members' softmax for standardised features (n, n_features), row by row."""
    total = None
    for layers in members:
        h = standardised
        for i, (w, b) in enumerate(layers):
            h = h @ w + b
            if i < len(layers) - 1:
                h = np.tanh(h)
        h = h - h.max(axis=1, keepdims=True)
        e = np.exp(h)
        p = e / e.sum(axis=1, keepdims=True)
        total = p if total is None else total + p
    return total / len(members)


def net_arrays(members: list[Layers]) -> dict[str, np.ndarray]:
    """The members' layers as library arrays: the first's as `context/w0` …, the others' stacked."""
    arrays: dict[str, np.ndarray] = {}
    first, others = members[0], members[1:]
    for i, (w, b) in enumerate(first):
        arrays[f"context/w{i}"] = w
        arrays[f"context/b{i}"] = b
        if others:
            arrays[f"{EXTRA_MEMBERS}w{i}"] = np.stack([layers[i][0] for layers in others])
            arrays[f"{EXTRA_MEMBERS}b{i}"] = np.stack([layers[i][1] for layers in others])
    return arrays


def nets_from_arrays(arrays: Mapping[str, np.ndarray], n_features: int, n_classes: int) -> list[Layers]:
    """The members `net_arrays` wrote, their layers checked to fit n_features inputs and n_classes outputs.

    Raises:
        BrecError: the layers do not fit together, or an ensemble's members are not the first's shapes.
    """
    layers, i = [], 0
    while f"context/w{i}" in arrays:
        layers.append((np.asarray(arrays[f"context/w{i}"], dtype=np.float64),
                       np.asarray(arrays[f"context/b{i}"], dtype=np.float64)))  # fmt: skip
        i += 1
    width = n_features
    for w, b in layers:
        if w.ndim != 2 or w.shape[0] != width or b.shape != (w.shape[1],):
            raise BrecError("Context-Comparison state: layer shapes do not fit together")
        width = w.shape[1]
    if not layers or width != n_classes:
        raise BrecError(f"Context-Comparison state does not fit {n_classes} skills")
    return [layers, *_extra_members(arrays, layers)]


def _extra_members(arrays: Mapping[str, np.ndarray], first: Layers) -> list[Layers]:
    """The layers of an ensemble's members after the first (none for one net), each shaped as the
    first member's.

    Raises:
        BrecError: their arrays are not exactly the first member's layers, stacked once per member.
    """
    names = sorted(k for k in arrays if k.startswith(EXTRA_MEMBERS))
    if not names:
        return []
    expected = sorted(f"{EXTRA_MEMBERS}{kind}{i}" for i in range(len(first)) for kind in "wb")
    if names != expected:
        raise BrecError(
            f"Context-Comparison state: the ensemble's members hold {', '.join(names)}; expected "
            f"{', '.join(expected)} (one weight and one bias per layer of the first member)"
        )
    stacked = [
        tuple(np.asarray(arrays[f"{EXTRA_MEMBERS}{kind}{i}"], dtype=np.float64) for kind in "wb")
        for i in range(len(first))
    ]
    count = stacked[0][0].shape[0] if stacked[0][0].ndim == 3 else 0
    for (w, b), (w_first, b_first) in zip(stacked, first, strict=True):
        if count < 1 or w.shape != (count, *w_first.shape) or b.shape != (count, *b_first.shape):
            raise BrecError(
                f"Context-Comparison state: an ensemble member's layer is {w.shape[1:]} + {b.shape[1:]} "
                f"for {count} members, expected {w_first.shape} + {b_first.shape} per member (the first's)"
            )
    return [[(w[j], b[j]) for w, b in stacked] for j in range(count)]
