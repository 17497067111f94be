"""The options a TransMask method takes from ``method_kwargs`` (its mask's size, start, speed).

- :class:`TransMaskOptions`: ``rows_per_element``, ``temperature``, ``logit_scale``,
  ``init_std``, ``init_diagonal``, ``column_scale`` and ``image_penalty``; a field left at
  ``None`` keeps the method's own value. The values are checked by
  :class:`~transmask_gym.masking.config.TransMaskConfig`, the one place that validates mask
  options.

Example:
    >>> TransMaskOptions(init_diagonal=0.5).init_diagonal
    0.5
    >>> TransMaskOptions(temperature=0.0)
    Traceback (most recent call last):
    ...
    ValueError: temperature must be a positive number, got 0.0 (TransMaskConfig.temperature).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from transmask_gym.masking.config import TransMaskConfig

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
            :class:`~transmask_gym.masking.config.TransMaskConfig`).
        image_penalty: Weight of the penalty on ``M``'s mass in image-feature columns.
    """

    rows_per_element: int | None = None
    temperature: float | None = None
    logit_scale: float | None = None
    init_std: float | None = None
    init_diagonal: float | None = None
    column_scale: str | None = None
    image_penalty: float | None = None

    def __post_init__(self) -> None:
        given = {
            name: value for name, value in dataclasses.asdict(self).items() if value is not None
        }
        TransMaskConfig.from_keywords(**given)  # raises ValueError naming a bad value
