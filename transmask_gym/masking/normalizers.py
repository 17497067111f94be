"""Row normalisers for the mask logits: each row of ``M`` becomes a probability vector.

- :data:`ROW_NORMALIZERS`: name to function (``"softmax"``, ``"sparsemax"``, ``"entmax15"``).
- :func:`row_normalize`: normalise every row of a logit matrix, with a temperature.

Both sparse normalisers can put exactly zero weight on a column, which is how irrelevant state
elements drop out of ``z = M s``. Sparsemax is :func:`~transmask_gym.masking.sparsemax.sparsemax`
(the ``entmax`` package's values and gradients without its per-row sort, several times faster on
the mask's ``3n x n`` logits); 1.5-entmax is the ``entmax`` package's on rows of fewer than
:data:`SORT_FREE_ENTMAX15_FROM` elements (a sort of a short row is cheap) and
:func:`~transmask_gym.masking.entmax15.entmax15` (the same values and gradients, no sort) on
longer rows.

Example:
    >>> import torch
    >>> rows = row_normalize(torch.tensor([[2.0, 0.0, -2.0]]), "sparsemax")
    >>> rows.tolist()
    [[1.0, 0.0, 0.0]]
    >>> float(row_normalize(torch.zeros(2, 4), "softmax").sum(dim=1)[0])
    1.0
"""

from __future__ import annotations

from collections.abc import Callable

import torch
from entmax import entmax15 as sorted_entmax15

from transmask_gym.masking.entmax15 import entmax15
from transmask_gym.masking.sparsemax import sparsemax

__all__ = ["ROW_NORMALIZERS", "SORT_FREE_ENTMAX15_FROM", "row_normalize"]

SORT_FREE_ENTMAX15_FROM = 128
"""Row length from which 1.5-entmax takes Newton's threshold search instead of a sort."""


def _softmax(logits: torch.Tensor) -> torch.Tensor:
    return torch.softmax(logits, dim=-1)


def _entmax15(logits: torch.Tensor) -> torch.Tensor:
    if logits.shape[-1] < SORT_FREE_ENTMAX15_FROM:
        return sorted_entmax15(logits, dim=-1)
    return entmax15(logits)


ROW_NORMALIZERS: dict[str, Callable[[torch.Tensor], torch.Tensor]] = {
    "softmax": _softmax,
    "sparsemax": sparsemax,
    "entmax15": _entmax15,
}


def row_normalize(logits: torch.Tensor, name: str, temperature: float = 1.0) -> torch.Tensor:
    """Normalises each row of ``logits / temperature`` with the named normaliser.

    Args:
        logits: Tensor whose last dimension is normalised.
        name: One of :data:`ROW_NORMALIZERS`.
        temperature: Positive divisor of the logits; below 1 sharpens, above 1 flattens.

    Returns:
        A tensor of the same shape whose rows are non-negative and sum to one.
    """
    if name not in ROW_NORMALIZERS:
        raise ValueError(
            f"Unknown normalization {name!r}; choose one of {sorted(ROW_NORMALIZERS)}."
        )
    return ROW_NORMALIZERS[name](logits if temperature == 1.0 else logits / temperature)
