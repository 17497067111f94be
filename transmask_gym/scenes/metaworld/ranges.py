"""Meta-World's own spawn range of a task, widened for OOD splits.

- :func:`scaled_range`: the task's initial-position range widened about its centre.
- :data:`HAND_LOW`, :data:`HAND_HIGH`: Meta-World's hand space, to which a widened range of
  positions is clipped.

Every Meta-World task draws its reset vector (object and goal positions, in blocks of xyz)
uniformly from ``_random_reset_space``. The scene keeps that draw (Meta-World's own code, seeded
from the scene) and only swaps the box: ``scale=1`` is the task's own range (ID), ``scale=2``
doubles each half-width about the centre (OOD). A widened box of xyz blocks is clipped to the
hand's reach, so every object stays where the robot can get at it.

Example:
    >>> low, high = scaled_range(np.array([-0.1, 0.6, 0.0]), np.array([0.1, 0.7, 0.0]), 2.0)
    >>> low.round(3).tolist(), high.round(3).tolist()
    ([-0.2, 0.55, 0.0], [0.2, 0.75, 0.0])
"""

from __future__ import annotations

import numpy as np

__all__ = ["HAND_HIGH", "HAND_LOW", "scaled_range"]

HAND_LOW = np.array([-0.525, 0.348, -0.0525])
"""Meta-World's ``SawyerXYZEnv._HAND_SPACE`` low corner."""
HAND_HIGH = np.array([0.525, 1.025, 0.7])
"""Meta-World's ``SawyerXYZEnv._HAND_SPACE`` high corner."""


def scaled_range(low: np.ndarray, high: np.ndarray, scale: float) -> tuple[np.ndarray, np.ndarray]:
    """``[low, high]`` widened about its centre by ``scale`` and clipped to the hand's reach.

    Args:
        low: Low corner of the task's reset range.
        high: High corner.
        scale: Half-width factor (1: unchanged).

    Returns:
        The new ``(low, high)``; blocks of three are clipped to ``[HAND_LOW, HAND_HIGH]`` when
        the range is made of xyz blocks (the range itself is never shrunk by the clip).

    Raises:
        ValueError: For a non-positive or non-finite scale.
    """
    if not np.isfinite(scale) or scale <= 0.0:
        raise ValueError(f"The range scale must be a positive number, got {scale!r}.")
    low = np.asarray(low, dtype=np.float64)
    high = np.asarray(high, dtype=np.float64)
    centre, half = (low + high) / 2.0, (high - low) / 2.0
    new_low, new_high = centre - scale * half, centre + scale * half
    if low.size % 3 == 0 and scale > 1.0:
        blocks = low.size // 3
        new_low = np.maximum(new_low, np.minimum(np.tile(HAND_LOW, blocks), low))
        new_high = np.minimum(new_high, np.maximum(np.tile(HAND_HIGH, blocks), high))
    return new_low, new_high
