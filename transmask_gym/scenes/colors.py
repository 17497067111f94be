"""Distractor colours: distinct RGBA colours, none close to a target's red.

- :data:`DISTRACTOR_RGBA`: the palette, in the order distractors take it.
- :func:`distractor_rgba`: the colour of distractor ``i``.
"""

from __future__ import annotations

__all__ = ["DISTRACTOR_RGBA", "distractor_rgba"]

DISTRACTOR_RGBA: tuple[tuple[float, float, float, float], ...] = (
    (0.10, 0.45, 0.90, 1.0),  # blue
    (0.15, 0.70, 0.25, 1.0),  # green
    (0.95, 0.80, 0.10, 1.0),  # yellow
    (0.60, 0.25, 0.75, 1.0),  # purple
    (0.10, 0.75, 0.80, 1.0),  # cyan
    (0.95, 0.50, 0.10, 1.0),  # orange
    (0.50, 0.50, 0.50, 1.0),  # grey
    (0.95, 0.45, 0.70, 1.0),  # pink
)


def distractor_rgba(index: int) -> tuple[float, float, float, float]:
    """The colour of distractor ``index`` (the palette is reused cyclically)."""
    return DISTRACTOR_RGBA[index % len(DISTRACTOR_RGBA)]
