"""Gradient reversal layer (Ganin & Lempitsky 2015): identity forward, gradient × −λ backward."""

from __future__ import annotations

import torch
from torch import Tensor, nn


class _GradientReversal(torch.autograd.Function):
    @staticmethod
    def forward(ctx, x: Tensor, lambda_: float) -> Tensor:  # type: ignore[override]
        ctx.lambda_ = float(lambda_)
        return x.view_as(x)

    @staticmethod
    def backward(ctx, grad: Tensor) -> tuple[Tensor, None]:  # type: ignore[override]
        return -ctx.lambda_ * grad, None


def reverse_gradient(x: Tensor, lambda_: float = 1.0) -> Tensor:
    """Return ``x`` unchanged; the gradient flowing back through it is scaled by ``-lambda_``."""
    return _GradientReversal.apply(x, lambda_)


class GradientReversal(nn.Module):
    """Module form of :func:`reverse_gradient` with a fixed ``lambda_``."""

    def __init__(self, lambda_: float = 1.0) -> None:
        super().__init__()
        self.lambda_ = lambda_

    def forward(self, x: Tensor) -> Tensor:
        return reverse_gradient(x, self.lambda_)

    def extra_repr(self) -> str:
        return f"lambda_={self.lambda_}"
