"""The options a TransMask method takes from ``method_kwargs`` (its mask's size, start, speed).

- :class:`TransMaskOptions`: ``rows_per_element``, ``temperature``, ``logit_scale``,
  ``init_std``, ``init_diagonal`` and ``column_scale``; a field left at ``None`` keeps the
  method's own value.

Example:
    >>> TransMaskOptions(init_diagonal=0.5).init_diagonal
    0.5
    >>> TransMaskOptions(temperature=0.0)
    Traceback (most recent call last):
    ...
    ValueError: temperature must be a positive finite number, got 0.0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from transmask_gym.baselines.common import check_positive_int
from transmask_gym.masking.extractor import COLUMN_SCALES

__all__ = ["TransMaskOptions"]


@dataclass(frozen=True)
class TransMaskOptions:
    """A TransMask method's mask size, start and speed (``None``: the method's value).

    Attributes:
        rows_per_element: Rows of ``M`` per state element (1: the paper's square mask).
        temperature: Divides the logits before row normalisation.
        logit_scale: Learning-rate multiplier of the direct logits under Adam.
        init_std: Initial logit noise of the direct logits.
        init_diagonal: Initial logit of each row's own element over the others' 0.
        column_scale: ``"none"``, ``"count"`` or ``"phased-count"`` (see
            :class:`~transmask_gym.masking.TransMask`).
    """

    rows_per_element: int | None = None
    temperature: float | None = None
    logit_scale: float | None = None
    init_std: float | None = None
    init_diagonal: float | None = None
    column_scale: str | None = None

    def __post_init__(self) -> None:
        if self.rows_per_element is not None:
            check_positive_int("rows_per_element", self.rows_per_element)
        for name in ("temperature", "logit_scale"):
            value = getattr(self, name)
            if value is not None and not (_is_number(value) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive finite number, got {value!r}.")
        if self.init_std is not None and not (
            _is_number(self.init_std) and math.isfinite(self.init_std) and self.init_std >= 0
        ):
            raise ValueError(f"init_std must be a finite number >= 0, got {self.init_std!r}.")
        if self.init_diagonal is not None and not (
            _is_number(self.init_diagonal) and math.isfinite(self.init_diagonal)
        ):
            raise ValueError(f"init_diagonal must be a finite number, got {self.init_diagonal!r}.")
        if self.column_scale is not None and self.column_scale not in COLUMN_SCALES:
            raise ValueError(
                f"column_scale must be one of {list(COLUMN_SCALES)}, got {self.column_scale!r}."
            )


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)
