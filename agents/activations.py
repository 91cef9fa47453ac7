"""A faster CPU ``tanh`` for the SB3 policies: numpy's vectorised kernel inside a torch autograd function.

torch's CPU ``tanh`` (2.13, the pinned CPU wheel) is several times slower than
``numpy.tanh``'s vectorised kernel and far slower than ``relu`` on the same tensor
(``python benchmarks/activation_speed.py``, ``benchmarks/results/activation-speed.md``); in the update of
a small PPO tanh network it is one of the larger single costs. :class:`FastTanh` is the same
function, ``tanh``, computed by numpy (within one float32 ulp of torch's, and the function the numpy actor
of :mod:`agents.learned` evaluates at inference), with the gradient ``g · (1 − y²)`` from torch's own
``tanh_backward``. Name it in a ``policy_kwargs`` string as ``activation_fn=FastTanh``
(:func:`agents.learned_hparams.eval_kwargs` puts it in scope); the manifest records the activation as
``tanh``. Tensors that are not on the CPU, or not float32/float64, fall back to ``torch.tanh``.

Not bit-identical to ``nn.Tanh``: the two kernels round some values differently in the last bit, so a
recipe trained with one does not retrain bit-identically with the other.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

__all__ = ["FastTanh", "fast_tanh"]

_NUMPY_DTYPES = (torch.float32, torch.float64)


class _FastTanhFunction(torch.autograd.Function):
    """``y = tanh(x)`` by ``numpy.tanh``; ``dx = g · (1 − y²)`` by ``torch.ops.aten.tanh_backward``."""

    @staticmethod
    def forward(ctx: torch.autograd.function.FunctionCtx, x: torch.Tensor) -> torch.Tensor:  # type: ignore[override]
        a = x.detach().numpy()
        y = torch.from_numpy(np.tanh(a, out=np.empty(a.shape, dtype=a.dtype)))  # out=: an array for 0-d too
        ctx.save_for_backward(y)
        return y

    @staticmethod
    @torch.autograd.function.once_differentiable
    def backward(ctx: torch.autograd.function.FunctionCtx, grad: torch.Tensor) -> torch.Tensor:  # type: ignore[override]
        (y,) = ctx.saved_tensors
        return torch.ops.aten.tanh_backward(grad, y)


def fast_tanh(x: torch.Tensor) -> torch.Tensor:
    """``tanh(x)``, by numpy for CPU float32/float64 tensors and by ``torch.tanh`` otherwise."""
    if x.device.type != "cpu" or x.dtype not in _NUMPY_DTYPES:
        return torch.tanh(x)
    return _FastTanhFunction.apply(x)


class FastTanh(nn.Module):
    """Drop-in for ``nn.Tanh`` (no parameters) that computes :func:`fast_tanh`."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return fast_tanh(x)
