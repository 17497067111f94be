"""Applies a :class:`~transmask_gym.scenes.randomization.RandomizationDraw` to a Meta-World model.

- :class:`MetaWorldRandomizer`: the shared
  :class:`~transmask_gym.scenes.model_randomizer.ModelRandomizer` (recolours and hides
  distractors, sets lights) on a Meta-World scene's model.
- :func:`parked_xy`: the parking slot of distractor ``i``.

Parked distractors (see :mod:`transmask_gym.scenes.randomization`) rest on the table at a fixed
slot beyond the hand's reach (``|x| = 0.65`` m; Meta-World clips the hand to ``|x| <= 0.525``),
with every geom's alpha set to 0, which MuJoCo does not draw (nor count in segmentation).
"""

from __future__ import annotations

from transmask_gym.scenes.model_randomizer import ModelRandomizer

__all__ = ["PARKED_X", "MetaWorldRandomizer", "parked_xy"]

PARKED_X = 0.65
"""``|x|`` (m) of the parking slots: on the table, beyond the hand's reach."""

_PARKED_Y = (0.45, 0.6, 0.75, 0.9)


def parked_xy(index: int) -> tuple[float, float]:
    """The parking slot of distractor ``index`` (right edge of the table, then the left edge)."""
    side = 1.0 if (index // len(_PARKED_Y)) % 2 == 0 else -1.0
    return side * PARKED_X, _PARKED_Y[index % len(_PARKED_Y)]


class MetaWorldRandomizer(ModelRandomizer):
    """:class:`~transmask_gym.scenes.model_randomizer.ModelRandomizer` of a Meta-World scene.

    Args:
        model: The scene's ``MjModel``.
        distractor_bodies: Body ids of the distractor slots, in layout order.
    """
