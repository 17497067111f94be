"""``z = M' s`` for the mask ``M' = diag(r) M diag(c)`` without forming ``M'``: the training path.

- :func:`row_factors`: ``r_i = 1 / ||M_i||`` (the unit-L2 row scale).
- :func:`column_factors`: ``c_j = max(sum_i M_ij, 1) ** -exponent`` (the column scale).
- :func:`scaled_product`: ``z = ((s * c) @ M^T) * r`` with a hand-written backward pass.

The extractor's matrix :meth:`~transmask_gym.masking.TransMask.weights` is ``M'``; in training
its ``m x n`` scalings and their gradients (three matrix products and several ``m x n`` passes
under autograd) are most of the mask's cost besides the row normaliser. Here the factors scale
the ``(batch, n)`` state and the ``(batch, m)`` output instead, and the backward pass needs two
matrix products (``h^T s`` for ``M`` and, only when the state needs a gradient, ``h M``) and
three ``m x n`` passes, with ``h = r * dL/dz``:
``dL/dM = c * h^T s + a M + b``, ``a_i = -r_i^3 sum_b (dL/dz * z / r)_bi`` (rows),
``b_j = -exponent * max(sum_i M_ij, 1)^(-exponent - 1) * sum_i (M * h^T s)_ij`` (columns of
weight at least 1). The exponent itself takes no gradient (the phased scale reads it without).

Example:
    >>> import torch
    >>> mask = torch.tensor([[1.0, 0.0], [0.5, 0.5], [0.0, 1.0]])
    >>> state = torch.tensor([[2.0, 4.0]])
    >>> z = scaled_product(state, mask, row_scale=True, column_exponent=0.5)
    >>> weights = mask * row_factors(mask)[:, None] * column_factors(mask, 0.5)
    >>> bool(torch.allclose(z, state @ weights.T))
    True
"""

from __future__ import annotations

from typing import Any

import torch

__all__ = [
    "column_factors",
    "column_slopes",
    "column_weights",
    "inverse_norms",
    "row_factors",
    "row_terms",
    "scaled_product",
]

_MIN_NORM = 1e-12


def inverse_norms(norms: torch.Tensor) -> torch.Tensor:
    """``1 / max(norm, 1e-12)``: the row factors from the rows' L2 norms."""
    return norms.clamp_min(_MIN_NORM).reciprocal()


def row_factors(mask: torch.Tensor) -> torch.Tensor:
    """``1 / max(||M_i||, 1e-12)`` for each row of the ``(m, n)`` mask, shape ``(m,)``."""
    return inverse_norms(torch.linalg.vector_norm(mask, dim=1))


def row_terms(grad: torch.Tensor, z: torch.Tensor, row: torch.Tensor) -> torch.Tensor:
    """``a_i = -r_i^2 sum_b (dL/dz * z)_bi`` (0 at the norm floor): ``dL/dM_ij = a_i M_ij``.

    Args:
        grad: ``dL/dz``, ``(batch, m)``.
        z: The features after the row scale, ``(batch, m)``.
        row: The row factors ``r``, ``(m,)``.
    """
    norm_above_floor = row < 1.0 / _MIN_NORM
    return -(grad * z).sum(dim=0) * row.square() * norm_above_floor


def column_weights(sums: torch.Tensor, exponent: torch.Tensor | float) -> torch.Tensor:
    """``max(column sum, 1) ** -exponent``: the column factors from the columns' sums."""
    return sums.clamp_min(1.0).pow(-exponent)


def column_slopes(sums: torch.Tensor, exponent: torch.Tensor | float) -> torch.Tensor:
    """``d column_weights / d sum``, with clamp's convention at a sum of 1 (the gradient passes)."""
    return (sums >= 1.0) * (-exponent) * sums.clamp_min(1.0).pow(-exponent - 1)


def column_factors(mask: torch.Tensor, exponent: torch.Tensor | float) -> torch.Tensor:
    """``max(column weight, 1) ** -exponent`` for each column of the mask, shape ``(n,)``.

    Only columns with more than one row's weight are scaled: a faint column is not amplified.
    """
    return column_weights(mask.sum(dim=0), exponent)


class _ScaledProduct(torch.autograd.Function):
    @staticmethod
    def forward(
        ctx: Any,
        state: torch.Tensor,
        mask: torch.Tensor,
        row_scale: bool,
        column_exponent: torch.Tensor | float | None,
    ) -> torch.Tensor:
        column = None if column_exponent is None else column_factors(mask, column_exponent)
        scaled_state = state if column is None else state * column
        z = torch.nn.functional.linear(scaled_state, mask)
        row = row_factors(mask) if row_scale else None
        if row is not None:
            z.mul_(row)
        ctx.column_exponent = column_exponent
        ctx.save_for_backward(state, mask, z, *(t for t in (row, column) if t is not None))
        ctx.has = (row is not None, column is not None)
        return z

    @staticmethod
    def backward(ctx: Any, grad: torch.Tensor) -> tuple[torch.Tensor | None, ...]:
        state, mask, z, *factors = ctx.saved_tensors
        has_row, has_column = ctx.has
        row = factors[0] if has_row else None
        column = factors[-1] if has_column else None
        h = grad if row is None else grad * row
        grad_state = None
        if ctx.needs_input_grad[0]:
            grad_state = h @ mask
            if column is not None:
                grad_state = grad_state * column
        grad_mask = None
        if ctx.needs_input_grad[1]:
            grad_mask = h.T @ state  # (m, n): dL/dM before the column factors
            if column is not None:
                slope = column_slopes(mask.sum(dim=0), ctx.column_exponent)
                grad_column = (mask * grad_mask).sum(dim=0)
                grad_mask.mul_(column).add_(grad_column * slope)
            if row is not None:
                # z / r is M s' (row by row); d r_i / d M_ij = -r_i^3 M_ij above the norm floor.
                grad_mask.addcmul_(row_terms(grad, z, row).unsqueeze(1), mask)
        return grad_state, grad_mask, None, None


def scaled_product(
    state: torch.Tensor,
    mask: torch.Tensor,
    row_scale: bool,
    column_exponent: torch.Tensor | float | None,
) -> torch.Tensor:
    """``z = state @ (diag(r) M diag(c))^T``, differentiable in ``state`` and ``mask``.

    Args:
        state: ``(batch, n)`` standardised state.
        mask: ``(m, n)`` row-normalised mask ``M``.
        row_scale: Whether the rows are scaled to unit L2 norm (:func:`row_factors`).
        column_exponent: The exponent of :func:`column_factors` (a float or a 0-d tensor, read
            without gradient), or ``None`` for no column scale.

    Returns:
        The ``(batch, m)`` features.
    """
    if isinstance(column_exponent, torch.Tensor):
        column_exponent = column_exponent.detach()
    result: torch.Tensor = _ScaledProduct.apply(state, mask, row_scale, column_exponent)
    return result
