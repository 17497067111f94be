"""What the baselines' extractors share: the layout they are given.

- :func:`layout_of`: ``state_layout`` keywords as a :class:`~transmask_gym.StateLayout` that
  fits the state size.

Their option checks are :mod:`transmask_gym.checks` (the mask's options use them too).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from transmask_gym.layout import StateLayout

__all__ = ["layout_of"]


def layout_of(state_layout: Mapping[str, Any] | None, n: int, method: str) -> StateLayout | None:
    """The layout of ``state_layout`` (``None`` stays ``None``), checked to describe ``n``.

    Raises:
        ValueError: If the layout describes another number of elements.
    """
    if state_layout is None:
        return None
    layout = StateLayout.from_dict(state_layout)
    if layout.size != n:
        raise ValueError(
            f"The {method} extractor's state_layout describes {layout.size} elements, but the "
            f"observation space has {n}."
        )
    return layout
