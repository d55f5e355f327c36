"""The two layers' gradients and Adam written out by hand, as an independent derivation to check the
autograd trainer (brec_inspect.models.nets) against, and the baseline that bench/train_nets.py times it
against. Both work on the same `nets.Batched` (padded data, initial weights, per-net shuffling)."""

from __future__ import annotations

import numpy as np
import torch

from brec_inspect.models import nets


def manual_steps(net: nets.Batched, epochs: int, learning_rate: float) -> torch.Tensor:
    """nets.train_batched's training with the gradients and Adam written out by hand: Adam's moments and
    step count are kept per net and masked where a net has no data left in the epoch."""
    p = net.params.clone()
    k = p.shape[0]
    m = torch.zeros_like(p)
    v = torch.zeros_like(p)
    beta1, beta2 = nets.ADAM_BETAS
    b = net.batch_size
    active = [(s * b < net.n) for s in range(net.steps_per_epoch)]
    masks = [torch.as_tensor(a[:, None], device=p.device) for a in active]
    adam_steps = np.zeros(k)
    for _ in range(epochs):
        xs, ys = net.shuffled()
        for s in range(net.steps_per_epoch):
            batch = slice(s * b, (s + 1) * b)
            grad = manual_gradient(net, p, xs[:, batch], ys[:, batch], net.loss_weight[s])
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
            p.addcdiv_(m * factors[0, :, None], v.sqrt() * factors[1, :, None] + nets.ADAM_EPS, value=-1.0)
    return p


def manual_gradient(
    net: nets.Batched, p: torch.Tensor, xb: torch.Tensor, yb: torch.Tensor, weight: torch.Tensor
) -> torch.Tensor:
    """d(net.loss)/dp for all nets at once, written out for the two layers (k, P)."""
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
