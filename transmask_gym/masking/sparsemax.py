"""Sparsemax over the last dimension without a sort: the mask's default row normaliser.

- :func:`sparsemax`: the Euclidean projection of each row onto the probability simplex.
- :func:`sparsemax_with_threshold`: the same and each row's threshold, from an optional guess.
- :func:`sparsemax_threshold`: each row's threshold ``tau`` and support size (no gradient).

``sparsemax(x)_i = max(x_i - tau, 0)``, where ``tau`` solves ``sum_i max(x_i - tau, 0) = 1``.
The ``entmax`` package finds ``tau`` with a full sort of every row; on the CPU (one thread)
sorting the default mask's ``3n x n`` logits is most of an optimiser step at ``n = 256`` and
more than all the rest at ``n = 1024`` (``benchmarks/mask_step_cost.py``). Here ``tau`` comes
from Newton's method on the convex, decreasing, piecewise-linear
``f(tau) = sum_i max(x_i - tau, 0) - 1``: the step from any ``tau`` is the threshold of the
elements above it, ``(sum of them - 1) / their count``, a top-k threshold and so never above
the root; from there the support shrinks at each step until it stops changing, and then
``tau`` is exact (typically 2-8 steps, fewer from the previous optimiser step's threshold;
each step a few vectorised passes over all rows at once; at most ``n + 1``). The result
depends only on the final support, not on the start. The backward pass reuses the forward's
support: ``grad_x = support * (grad - mean of grad over the support)``.

Example:
    >>> import torch
    >>> sparsemax(torch.tensor([[2.0, 0.0, -2.0], [0.5, 0.5, 0.0]])).tolist()
    [[1.0, 0.0, 0.0], [0.5, 0.5, 0.0]]
"""

from __future__ import annotations

from typing import Any

import torch

__all__ = ["sparsemax", "sparsemax_threshold", "sparsemax_with_threshold"]


def sparsemax_threshold(
    logits: torch.Tensor, start: torch.Tensor | None = None
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Each row's threshold ``tau``, its support size and the sparsemax itself (no gradient).

    Args:
        logits: Tensor of at least one dimension; its last dimension is projected.
        start: Optional first guess of ``tau`` (shaped like the result's ``tau``), e.g. the
            threshold of the previous optimiser step: the result is the same (bit for bit),
            found in fewer steps when the guess is close. It is clipped to
            ``[max - 1, max - 1 / n]``, which holds the root.

    Returns:
        ``(tau, size, probabilities)``: the rows' thresholds and the number of their elements
        above them (as floats), both shaped like ``logits`` with a last dimension of 1, and
        ``max(logits - tau, 0)``.
    """
    largest = logits.detach().amax(dim=-1, keepdim=True)
    x = logits.detach() - largest  # as in entmax: the rounding is that of the probabilities
    n = x.shape[-1]
    # The root is the largest of the rows' top-k thresholds (sum of the k largest - 1) / k
    # (k = 1: -1; k = n: (sum - 1) / n), and lies in [-1, -1/n] (the largest weight is at
    # most 1 and at least 1/n).
    if start is None or start.shape != largest.shape:
        tau = ((x.sum(dim=-1, keepdim=True) - 1.0) / n).clamp_min_(-1.0)
    else:
        tau = (start.to(x) - largest).clamp_(-1.0, -1.0 / n)
    excess = (x - tau).clamp_min_(0.0)
    above = torch.sign(excess)  # 0 / 1 as floats: bool tensors cost conversions on the CPU
    size = above.sum(dim=-1, keepdim=True)
    for step in range(n + 1):
        # The threshold of the elements above tau: a top-k threshold, so at most the root, and
        # Newton's step from tau. It depends only on the support, not on the path to it.
        tau = (torch.mul(x, above, out=excess).sum(dim=-1, keepdim=True) - 1.0) / size
        torch.sub(x, tau, out=excess).clamp_min_(0.0)
        new_size = torch.sign(excess, out=above).sum(dim=-1, keepdim=True)
        # Equal sizes mean equal supports (they are nested), so tau solves its own support's
        # equation: it is the root. After the first step the supports only shrink in exact
        # arithmetic; one that grows has met an element within rounding of its threshold (it
        # would flip back and forth).
        converged = torch.equal(new_size, size) or (step > 0 and not (new_size < size).any())
        size = new_size  # the count of the returned probabilities' support
        if converged:
            break
    return tau + largest, size, excess


class _Sparsemax(torch.autograd.Function):
    """Sparsemax of the last dimension and its threshold; the backward uses the support."""

    @staticmethod
    def forward(
        ctx: Any, logits: torch.Tensor, start: torch.Tensor | None
    ) -> tuple[torch.Tensor, torch.Tensor]:
        tau, size, probabilities = sparsemax_threshold(logits, start)
        ctx.save_for_backward(probabilities, size)
        ctx.mark_non_differentiable(tau)
        return probabilities, tau

    @staticmethod
    def backward(
        ctx: Any, grad: torch.Tensor, _grad_tau: torch.Tensor | None
    ) -> tuple[torch.Tensor, None]:
        probabilities, size = ctx.saved_tensors
        support = torch.sign(probabilities)
        on_support = grad * support
        mean = on_support.sum(dim=-1, keepdim=True).div_(size)
        return on_support.addcmul_(mean, support, value=-1.0), None


def sparsemax_with_threshold(
    logits: torch.Tensor, start: torch.Tensor | None = None
) -> tuple[torch.Tensor, torch.Tensor]:
    """:func:`sparsemax` and each row's threshold, from an optional guess of the threshold.

    Passing back the threshold of the previous call as ``start`` (for logits that moved a
    little, as in training) finds the same result in fewer Newton steps.

    Args:
        logits: See :func:`sparsemax`.
        start: A guess of the thresholds, shaped like ``logits`` with a last dimension of 1
            (another shape is ignored).

    Returns:
        ``(probabilities, tau)``; only ``probabilities`` carries a gradient.

    Example:
        >>> import torch
        >>> probabilities, tau = sparsemax_with_threshold(torch.tensor([[1.0, 0.5, -1.0]]))
        >>> probabilities.tolist(), tau.tolist()
        ([[0.75, 0.25, 0.0]], [[0.25]])
    """
    _check_logits(logits)
    probabilities, tau = _Sparsemax.apply(logits, start)
    return probabilities, tau


def _check_logits(logits: torch.Tensor) -> None:
    if not logits.is_floating_point():
        raise ValueError(f"sparsemax needs floating-point logits, got dtype {logits.dtype}.")
    if logits.ndim == 0 or logits.shape[-1] == 0:
        raise ValueError(
            f"sparsemax needs a last dimension with at least one element, got shape "
            f"{tuple(logits.shape)}."
        )


def sparsemax(logits: torch.Tensor) -> torch.Tensor:
    """Sparsemax of the last dimension of ``logits``: rows become sparse probability vectors.

    Equal to ``entmax.sparsemax(logits, dim=-1)`` (values and gradients) without its sort.

    Args:
        logits: A floating-point tensor with a last dimension of at least one element.

    Returns:
        A tensor shaped like ``logits`` whose last-dimension slices are non-negative and sum to
        one; elements at or below their row's threshold are exactly zero.

    Raises:
        ValueError: For a tensor that is not floating point or has an empty last dimension.
    """
    return sparsemax_with_threshold(logits)[0]
