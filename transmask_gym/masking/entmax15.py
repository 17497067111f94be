"""1.5-entmax over the last dimension without a sort: the ``entmax15`` row normaliser.

- :func:`entmax15`: ``p_i = max(y_i - tau, 0) ** 2`` with ``y = logits / 2`` and ``tau`` such
  that the row sums to one; equal to ``entmax.entmax15(logits, dim=-1)`` (values and
  gradients).

The ``entmax`` package finds ``tau`` with a full sort of every row. Here ``tau`` comes from
Newton's method on ``f(tau) = sum_i max(y_i - tau, 0) ** 2 - 1``, convex and decreasing up to
the row's largest ``y``: from a start at or below the root (``max(y) - 1`` always is) every step
stays at or below it and the steps rise to it. Once the elements above ``tau`` stop changing,
``tau`` is recomputed exactly from that support, as the package does from its sorted prefix
(the smaller root of ``sum over the support of (y_i - tau) ** 2 = 1``), and kept when it is
consistent (the support is exactly the elements above it); otherwise Newton goes on. The
backward pass is the package's: ``grad_x = s * grad - s * (sum(s * grad) / sum(s))`` with
``s = sqrt(p)``.

Example:
    >>> import torch
    >>> entmax15(torch.tensor([[3.0, 0.0, -3.0], [1.0, 0.0, -9.0]])).round(decimals=4).tolist()
    [[1.0, 0.0, 0.0], [0.8306999802589417, 0.16930000483989716, 0.0]]
"""

from __future__ import annotations

from typing import Any

import torch

__all__ = ["entmax15"]

_MAX_NEWTON_STEPS = 100


def _exact_threshold(y: torch.Tensor, support: torch.Tensor) -> torch.Tensor:
    """The smaller root of ``sum_S (y - tau) ** 2 = 1`` over the support ``S`` (0 / 1 floats)."""
    size = support.sum(dim=-1, keepdim=True)
    mean = (y * support).sum(dim=-1, keepdim=True) / size
    mean_square = (y.square() * support).sum(dim=-1, keepdim=True) / size
    # As in the entmax package: tau = mean - sqrt((1 - size * (mean_square - mean^2)) / size).
    delta = (1.0 - size * (mean_square - mean.square())) / size
    return mean - delta.clamp_min(0.0).sqrt()


def _entmax15_forward(logits: torch.Tensor) -> torch.Tensor:
    y = logits.detach() / 2.0
    y = y - y.amax(dim=-1, keepdim=True)  # as in the package: the largest is 0
    tau = torch.full_like(y[..., :1], -1.0)  # max(y) - 1: at most the root
    support = torch.sign((y - tau).clamp_min(0.0))
    for _ in range(_MAX_NEWTON_STEPS):
        excess = (y - tau).clamp_min_(0.0)
        # Newton's step on the convex, decreasing f: from below the root it stays below.
        value = excess.square().sum(dim=-1, keepdim=True) - 1.0
        slope = 2.0 * excess.sum(dim=-1, keepdim=True)
        tau = tau + value / slope
        new_support = torch.sign((y - tau).clamp_min_(0.0))
        if torch.equal(new_support, support):
            exact = _exact_threshold(y, support)
            consistent = ((y > exact).to(y) == support).all()
            if bool(consistent):
                return (y - exact).clamp_min_(0.0).square_()
        support = new_support
    return (y - tau).clamp_min_(0.0).square_()  # not reached in practice: Newton's own tau


class _Entmax15(torch.autograd.Function):
    @staticmethod
    def forward(ctx: Any, logits: torch.Tensor) -> torch.Tensor:
        probabilities = _entmax15_forward(logits)
        ctx.save_for_backward(probabilities)
        return probabilities

    @staticmethod
    def backward(ctx: Any, grad: torch.Tensor) -> torch.Tensor:
        (probabilities,) = ctx.saved_tensors
        root = probabilities.sqrt()
        weighted = grad * root
        share = weighted.sum(dim=-1, keepdim=True) / root.sum(dim=-1, keepdim=True)
        return weighted.sub_(share * root)


def entmax15(logits: torch.Tensor) -> torch.Tensor:
    """1.5-entmax of the last dimension of ``logits``: rows become sparse probability vectors.

    Equal to ``entmax.entmax15(logits, dim=-1)`` (values and gradients) without its sort.

    Args:
        logits: A floating-point tensor with a last dimension of at least one element.

    Returns:
        A tensor shaped like ``logits`` whose last-dimension slices are non-negative and sum to
        one.

    Raises:
        ValueError: For a tensor that is not floating point or has an empty last dimension.
    """
    if not logits.is_floating_point():
        raise ValueError(f"entmax15 needs floating-point logits, got dtype {logits.dtype}.")
    if logits.ndim == 0 or logits.shape[-1] == 0:
        raise ValueError(
            f"entmax15 needs a last dimension with at least one element, got shape "
            f"{tuple(logits.shape)}."
        )
    result: torch.Tensor = _Entmax15.apply(logits)
    return result
