"""``z = M' s`` from the sparsemax mask's support alone: the training path at large ``n``.

- :class:`SparseSupport`: the nonzero entries of ``M = sparsemax(logits)``, row by row.
- :func:`find_support`: that support, found from the previous thresholds without a dense loop.
- :func:`sparse_scaled_product`: :func:`~transmask_gym.masking.scaled_product.scaled_product`
  of ``sparsemax(logits)``, differentiable in the state and the logits, on the support only.

After a few optimiser steps the default mask's ``3n x n`` rows hold a few dozen nonzero entries
each, yet the dense path runs Newton's threshold search over every entry, multiplies by the
whole matrix and returns an ``m x n`` gradient that the sparsemax backward then zeroes off the
support. The gradient of the logits is zero off the support (``grad = support * (g - mean of g
over the support)``), and every term of ``dL/dM`` that survives, ``c_j * (h^T s)_ij``, the row
term ``a_i M_ij`` and the column term ``b_j``, is needed only there. So this path:

1. takes as candidates the elements above the previous optimiser step's thresholds less a
   slack (three passes over the dense logits: a comparison, a count and ``nonzero``);
2. runs Newton's method on those candidates alone (from below: the threshold of the elements
   above any guess is a top-k threshold, at most the root) and keeps the support, after
   checking that the threshold is above every element that was left out (then it solves the
   whole row's equation; else the dense path takes this step);
3. multiplies with a CSR matrix (``z = W s^T``, ``W = diag(r) M diag(c)`` on the support) and,
   backwards, samples ``h^T s`` on the support (``torch.sparse.sampled_addmm``), applies the
   scales' and the sparsemax's terms there, and scatters the result into the logits' gradient.

The values and gradients equal the dense path's (the same formulas, summed in another order).
:func:`find_support` returns ``None`` where the dense path is the better or the only choice:
no previous thresholds (the first step), small masks, rows that are still dense (near the
uniform start) or, rarely, a candidate set that rounding left too small.

Example:
    >>> import torch
    >>> from transmask_gym.masking.scaled_product import scaled_product
    >>> from transmask_gym.masking.sparsemax import sparsemax_with_threshold
    >>> logits = torch.tensor([[3.0, 0.0, -1.0], [0.2, 0.1, 0.0]])
    >>> mask, threshold = sparsemax_with_threshold(logits)
    >>> support = find_support(logits, threshold, min_size=0, max_density=1.0)
    >>> support.nnz
    4
    >>> state = torch.tensor([[1.0, 2.0, 3.0]])
    >>> z = sparse_scaled_product(state, logits, support, True, 0.5)
    >>> bool(torch.allclose(z, scaled_product(state, mask, True, 0.5)))
    True
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any

import torch

from transmask_gym.masking.scaled_product import (
    column_slopes,
    column_weights,
    inverse_norms,
    row_terms,
)

__all__ = [
    "MAX_DENSITY",
    "MIN_SIZE",
    "SLACK",
    "SparseSupport",
    "find_support",
    "sparse_scaled_product",
]

MIN_SIZE = 100_000
"""Masks of fewer entries (``m * n``) take the dense path: their passes cost less than the
sparse path's extra operations."""
MAX_DENSITY = 0.1
"""Candidate sets denser than this fraction of the mask take the dense path."""
SLACK = 0.05
"""How far below the previous thresholds the candidates start, by default (the thresholds move
by a few thousandths per optimiser step at a learning rate of 1e-3 and ``logit_scale`` 30)."""

with warnings.catch_warnings():  # torch warns once per process that CSR support is in beta
    warnings.simplefilter("ignore")
    torch.sparse_csr_tensor(
        torch.zeros(2, dtype=torch.long), torch.zeros(0, dtype=torch.long), torch.zeros(0), (1, 1)
    ).to_dense()


@dataclass(frozen=True)
class SparseSupport:
    """The nonzero entries of ``M = sparsemax(logits)`` for one value of the logits.

    Attributes:
        shape: ``(m, n)`` of the mask.
        rows: ``(nnz,)`` row of each entry, in row-major order.
        columns: ``(nnz,)`` column of each entry.
        crow: ``(m + 1,)`` CSR row offsets.
        flat: ``(nnz,)`` index of each entry in the flattened ``(m * n,)`` logits.
        largest: ``(m,)`` each row's largest logit.
        tau: ``(m,)`` each row's threshold, relative to ``largest``.
        sizes: ``(m,)`` each row's support size, as floats.
        shift: How far the thresholds moved from the search's start (the largest change).
    """

    shape: tuple[int, int]
    rows: torch.Tensor
    columns: torch.Tensor
    crow: torch.Tensor
    flat: torch.Tensor
    largest: torch.Tensor
    tau: torch.Tensor
    sizes: torch.Tensor
    shift: float = 0.0

    @property
    def nnz(self) -> int:
        """The number of nonzero entries of the mask."""
        return int(self.rows.numel())

    def threshold(self) -> torch.Tensor:
        """The rows' absolute thresholds, shaped ``(m, 1)``: the next search's start."""
        return (self.tau + self.largest).unsqueeze(1)

    def row_max(self) -> torch.Tensor:
        """Each row's largest weight, ``(m,)`` (that of its largest logit, ``-tau``)."""
        return -self.tau

    def values(self, logits: torch.Tensor) -> torch.Tensor:
        """The mask's nonzero weights ``(logits - largest) - tau`` at the support, ``(nnz,)``."""
        relative = logits.detach().reshape(-1).index_select(0, self.flat)
        return relative.sub_(self.gather(self.largest)).sub_(self.gather(self.tau))

    def column_mass(self, logits: torch.Tensor, columns: torch.Tensor) -> torch.Tensor:
        """``M[:, columns].sum()`` of ``M = sparsemax(logits)``, differentiable in ``logits``.

        Computed on the support: each row's threshold is ``(sum of its support's logits - 1) /
        size``, so the gradient is sparsemax's (zero off the support).

        Args:
            logits: The ``(m, n)`` logits this support was found for.
            columns: Indices of the columns whose weight is summed.
        """
        picked = logits.reshape(-1).index_select(0, self.flat)
        threshold = (_segment_sum(self.rows, picked, self.shape[0]) - 1.0) / self.sizes
        inside = torch.zeros(self.shape[1], dtype=torch.bool, device=logits.device)
        inside[columns.to(logits.device)] = True
        weights = picked - self.gather(threshold)
        return weights[inside.index_select(0, self.columns)].sum()

    def gather(self, per_row: torch.Tensor) -> torch.Tensor:
        """``per_row[rows]``: a ``(m,)`` tensor's value at each entry, ``(nnz,)``."""
        return per_row.index_select(0, self.rows)

    def matrix(self, values: torch.Tensor) -> torch.Tensor:
        """A CSR ``(m, n)`` matrix with ``values`` at the support."""
        return torch.sparse_csr_tensor(
            self.crow, self.columns, values, self.shape, check_invariants=False
        )


def _segment_sum(rows: torch.Tensor, values: torch.Tensor, size: int) -> torch.Tensor:
    return values.new_zeros(size).index_add_(0, rows, values)


def find_support(
    logits: torch.Tensor,
    start: torch.Tensor | None,
    *,
    min_size: int | None = None,
    max_density: float | None = None,
    slack: float | None = None,
) -> SparseSupport | None:
    """The support of ``sparsemax(logits)`` (rows of the last dimension), or ``None``.

    Args:
        logits: ``(m, n)`` logits (read without gradient).
        start: The rows' thresholds of a nearby call (``(m, 1)``, e.g. the previous optimiser
            step's); the result does not depend on it, only whether it is found this way.
        min_size: ``None`` for masks of fewer than this many entries (default
            :data:`MIN_SIZE`).
        max_density: ``None`` when more than this fraction of the entries are candidates
            (default :data:`MAX_DENSITY`).
        slack: How far below ``start`` candidates are taken (default :data:`SLACK`): more
            than the thresholds fall between the calls, or the search gives ``None``.

    Returns:
        The support, or ``None`` when the dense path should compute the mask (no ``start``, a
        small or still dense mask, or a threshold that fell by more than ``slack``).
    """
    if logits.ndim != 2 or start is None or start.shape != (logits.shape[0], 1):
        return None
    m, n = logits.shape
    if m * n < (MIN_SIZE if min_size is None else min_size):
        return None
    if max_density is None:
        max_density = MAX_DENSITY
    x = logits.detach()
    # Candidates: the elements above the start less a slack. Whatever the slack, the result is
    # exact: it is checked below, and a row whose threshold fell by more goes back to the
    # dense path.
    floor = start.reshape(-1).to(x) - (SLACK if slack is None else slack)
    candidates = x > floor.unsqueeze(1)
    if int(torch.count_nonzero(candidates)) > max_density * m * n:
        return None
    flat = candidates.view(-1).nonzero().squeeze(1)
    rows = torch.div(flat, n, rounding_mode="floor")
    values = x.view(-1).index_select(0, flat)
    # A row's largest logit is among its candidates whenever it has any.
    largest = x.new_full((m,), -torch.inf).scatter_reduce_(0, rows, values, "amax")
    if not bool(torch.isfinite(largest).all()):
        return None  # a row without candidates: its threshold fell by more than the slack
    relative = values - largest.index_select(0, rows)
    floor = floor - largest
    offsets = rows.new_zeros(m + 1)
    torch.cumsum(torch.bincount(rows, minlength=m), dim=0, out=offsets[1:])

    def row_sums(per_entry: torch.Tensor) -> torch.Tensor:
        return torch.segment_reduce(per_entry, "sum", offsets=offsets)

    # Newton's step from any tau, the threshold of the elements above it, is a top-k threshold
    # and so at most the root; from the start (at most largest - 1/n: the largest is above it)
    # it lands just below the root, and the steps after rise to it. The sets above two
    # thresholds are nested, so equal sizes mean equal sets: then tau is the root.
    guess = (start.reshape(-1).to(x) - largest).clamp(-1.0, -1.0 / n)
    inside = (relative > guess.index_select(0, rows)).to(relative)
    sizes = row_sums(inside)
    tau = guess
    for step in range(n + 1):
        tau = (row_sums(relative * inside) - 1.0) / sizes
        new_inside = (relative > tau.index_select(0, rows)).to(relative)
        new_sizes = row_sums(new_inside)
        # After the first step the sets only shrink in exact arithmetic; one that grows has met
        # an element within rounding of its threshold (it would flip back and forth): done.
        if torch.equal(new_sizes, sizes) or (step > 0 and not bool((new_sizes < sizes).any())):
            break
        inside, sizes = new_inside, new_sizes
    # The candidates' threshold solves the whole row's equation when no other element is above
    # it: those are all at or below the floor.
    if not bool((tau >= floor).all()):
        return None
    keep = inside.nonzero().squeeze(1)
    flat, rows = flat.index_select(0, keep), rows.index_select(0, keep)
    crow = rows.new_zeros(m + 1)
    crow[1:] = torch.cumsum(torch.bincount(rows, minlength=m), dim=0)
    return SparseSupport(
        shape=(m, n),
        rows=rows,
        columns=flat - rows * n,
        crow=crow,
        flat=flat,
        largest=largest,
        tau=tau,
        sizes=sizes,
        shift=float((tau + largest - start.reshape(-1).to(x)).abs().max()),
    )


class _SparseScaledProduct(torch.autograd.Function):
    @staticmethod
    def forward(
        ctx: Any,
        state: torch.Tensor,
        logits: torch.Tensor,
        support: SparseSupport,
        row_scale: bool,
        column_exponent: torch.Tensor | float | None,
    ) -> torch.Tensor:
        m, n = support.shape
        values = support.values(logits)
        weights = values
        column = sums = None
        if column_exponent is not None:
            sums = _segment_sum(support.columns, values, n)
            column = column_weights(sums, column_exponent)
            weights = values * column.index_select(0, support.columns)
        row = None
        if row_scale:
            row = inverse_norms(_segment_sum(support.rows, values.square(), m).sqrt_())
        if row is not None:
            weights = weights * support.gather(row)
        matrix = support.matrix(weights)
        z = torch.mm(matrix, state.t()).t().contiguous()
        ctx.support = support
        ctx.column_exponent = column_exponent
        ctx.has = (row is not None, column is not None)
        saved = [t for t in (row, column, sums) if t is not None]
        ctx.save_for_backward(state, values, weights, z, *saved)
        return z

    @staticmethod
    def backward(ctx: Any, grad: torch.Tensor) -> tuple[torch.Tensor | None, ...]:
        support: SparseSupport = ctx.support
        m, n = support.shape
        state, values, weights, z, *saved = ctx.saved_tensors
        has_row, has_column = ctx.has
        row = saved[0] if has_row else None
        column, sums = (saved[-2], saved[-1]) if has_column else (None, None)
        h = grad if row is None else grad * row
        grad_state = None
        if ctx.needs_input_grad[0]:
            # h (diag(r) M diag(c)) without r: the row factors are in h already.
            unrowed = weights if row is None else weights / support.gather(row)
            grad_state = torch.mm(support.matrix(unrowed).t(), h.t()).t()
        grad_logits = None
        if ctx.needs_input_grad[1]:
            pattern = support.matrix(torch.zeros_like(values))
            sampled = torch.sparse.sampled_addmm(pattern, h.t().contiguous(), state, beta=0.0)
            products = sampled.values()  # (h^T s) at the support: dL/dM before the factors
            grad_mask = products
            if column is not None and sums is not None:
                exponent = ctx.column_exponent
                grad_column = _segment_sum(support.columns, values * products, n)
                grad_mask = products * column.index_select(0, support.columns)
                grad_mask += (grad_column * column_slopes(sums, exponent)).index_select(
                    0, support.columns
                )
            if row is not None:
                grad_mask = grad_mask + support.gather(row_terms(grad, z, row)) * values
            # sparsemax's backward on the support: subtract each row's mean.
            means = _segment_sum(support.rows, grad_mask, m) / support.sizes
            on_support = grad_mask - support.gather(means)
            grad_logits = on_support.new_zeros(m * n).index_put_((support.flat,), on_support)
            grad_logits = grad_logits.view(m, n)
        return grad_state, grad_logits, None, None, None


def sparse_scaled_product(
    state: torch.Tensor,
    logits: torch.Tensor,
    support: SparseSupport,
    row_scale: bool,
    column_exponent: torch.Tensor | float | None,
) -> torch.Tensor:
    """``scaled_product(state, sparsemax(logits), row_scale, column_exponent)`` on the support.

    Args:
        state: ``(batch, n)`` standardised state.
        logits: ``(m, n)`` logits (after the temperature), the mask's source.
        support: :func:`find_support` of exactly these logits.
        row_scale: Whether the rows are scaled to unit L2 norm.
        column_exponent: The column scale's exponent (read without gradient), or ``None``.

    Returns:
        The ``(batch, m)`` features, differentiable in ``state`` and ``logits``.
    """
    if isinstance(column_exponent, torch.Tensor):
        column_exponent = column_exponent.detach()
    result: torch.Tensor = _SparseScaledProduct.apply(
        state, logits, support, row_scale, column_exponent
    )
    return result
