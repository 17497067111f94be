"""Domain randomisation of the robosuite scenes: the shared model writes plus robosuite parking.

- :class:`RobosuiteRandomizer`: :class:`~transmask_gym.scenes.model_randomizer.ModelRandomizer`
  (recolours and hides distractors, scales and tilts the lights) plus :meth:`park`.
- :func:`parked_xyz`: the parking slot of distractor ``i``.

Parked distractors (see :mod:`transmask_gym.scenes.randomization`) rest on the floor beside the
table (``|y| = 0.7`` m; the table spans ``|y| <= 0.4``), well beyond the Panda's reach
(0.85 m; the nearest slot is 1.2 m from its base), with every geom's alpha set to 0 (not drawn,
not segmented) and zero velocity: nothing touches them, so they stay still. Their state group
reads that fixed pose.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from transmask_gym.scenes.model_randomizer import ModelRandomizer
from transmask_gym.scenes.randomization import RandomizationDraw

__all__ = ["PARKED_Y", "RobosuiteRandomizer", "parked_xyz"]

PARKED_Y = 0.7
"""``|y|`` (m) of the parking slots: on the floor beside the table."""

_PARKED_X = (-0.2, 0.0, 0.2, 0.4)


def parked_xyz(index: int, half_height: float) -> tuple[float, float, float]:
    """The parking slot of distractor ``index`` (the left side of the table, then the right).

    Example:
        >>> parked_xyz(0, 0.02), parked_xyz(5, 0.02)
        ((-0.2, 0.7, 0.02), (0.0, -0.7, 0.02))
    """
    side = 1.0 if (index // len(_PARKED_X)) % 2 == 0 else -1.0
    return _PARKED_X[index % len(_PARKED_X)], side * PARKED_Y, float(half_height)


class RobosuiteRandomizer(ModelRandomizer):
    """The shared model randomiser of a robosuite scene, with the free-joint parking.

    Args:
        model: The live ``MjModel`` (``sim.model._model``; a new randomiser after a hard reset).
        distractor_bodies: Body ids of the distractor slots (free-joint boxes), in layout order.
        half_heights: Each distractor's half height (m): its centre's height when parked.
    """

    def __init__(
        self, model: Any, distractor_bodies: Sequence[int], half_heights: Sequence[float]
    ) -> None:
        super().__init__(model, distractor_bodies)
        joints = [int(model.body_jntadr[body]) for body in distractor_bodies]
        self._qpos = [int(model.jnt_qposadr[joint]) for joint in joints]
        self._dof = [int(model.jnt_dofadr[joint]) for joint in joints]
        self._half_heights = [float(h) for h in half_heights]

    def park(self, data: Any, draw: RandomizationDraw) -> None:
        """Moves the slots ``draw`` leaves inactive to their parking pose, at rest.

        Call ``mujoco.mj_forward`` (robosuite: ``sim.forward()``) afterwards.
        """
        active = set(draw.active)
        for index, (qpos, dof) in enumerate(zip(self._qpos, self._dof, strict=True)):
            if index in active:
                continue
            data.qpos[qpos : qpos + 3] = parked_xyz(index, self._half_heights[index])
            data.qpos[qpos + 3 : qpos + 7] = (1.0, 0.0, 0.0, 0.0)
            data.qvel[dof : dof + 6] = 0.0
