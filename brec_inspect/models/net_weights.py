"""A small network without torch: what it is trained on (`NetTask`), its trained weights (`NetWeights`) and
its forward pass (`predict`), for β- and AANN-Comparison.

Scoring a log only runs the forward pass, out = tanh(x · w1 + b1) · w2 + b2, a few (n, d) × (d, 5) products.
On the CPU that is NumPy in float32, the precision the nets were trained in (torch's own forward gives the
same outputs to 1e-6, tests/test_models_nets.py), so `brec-inspect segment` does not import torch (2.7 s of
its start-up). Another device (`--device cuda|mps`) runs torch's forward (brec_inspect.models.nets), which
is imported only then, as it is for training.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

BATCH_SIZE = 32
"""Mini-batch size. The paper counts training in epochs (100); with batches of 32 a 4000-sample demonstration
gives 125 updates per epoch, enough for a 5-node net to converge within the paper's 100 epochs."""

LEARNING_RATE = 0.01
"""Adam step size; measured: the reconstruction loss of the sample skills levels off well before epoch 100."""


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


def forward(weights: NetWeights, inputs: np.ndarray) -> np.ndarray:
    """The net's output for every row of `inputs` (n, d_in) → (n, d_out), computed in float32 with NumPy,
    returned as float64.

    The samples lie along the rows of a transposed copy, and each layer is a sum over its inputs of one
    weight column times one input row: a dozen contiguous element-wise passes. A BLAS product of these
    shapes ((n, 10) × (10, 5)) spends its time splitting the rows among threads (measured 3x slower than
    this on a busy 2-core machine) and gives bits that depend on the split."""
    x = np.ascontiguousarray(np.asarray(inputs).T, dtype=np.float32)  # (d_in, n)
    hidden = _layer(x, weights.w1, weights.b1)
    np.tanh(hidden, out=hidden)
    return np.ascontiguousarray(_layer(hidden, weights.w2, weights.b2).T, dtype=np.float64)  # rows: samples


def _layer(x: np.ndarray, w: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(w.T · x + b) in float32 for inputs x (d, n): the outputs (k, n), summed over the d inputs in order."""
    w = np.asarray(w, dtype=np.float32)
    out = np.empty((w.shape[1], x.shape[1]), dtype=np.float32)
    out[:] = np.asarray(b, dtype=np.float32)[:, None]
    term = np.empty_like(out)
    for j in range(w.shape[0]):
        np.multiply(w[j][:, None], x[j][None, :], out=term)
        out += term
    return out


def predict(weights: NetWeights, inputs: np.ndarray, device: str = "cpu") -> np.ndarray:
    """The net's output for every row of `inputs` (n, d_in) → (n, d_out), float64: NumPy on the CPU,
    torch on any other device (a one-line error where that device does not exist)."""
    if device == "cpu":
        return forward(weights, inputs)
    from brec_inspect.models.nets import torch_predict  # torch only where a GPU is asked for

    return torch_predict(weights, inputs, device)
