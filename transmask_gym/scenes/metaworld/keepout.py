"""Where distractors must not start in a Meta-World range task: the episode's keep-out.

- :func:`task_keepout`: one episode's keep-out from the task's geometry, objects, goal and hand.
- :func:`task_bodies`: the bodies of the task's own objects (every root body but the robot's, the
  table's and the scene's distractors).
- :func:`distractor_region`: the rectangle distractors are drawn in (widened for OOD).
- :data:`ID_DISTRACTOR_HALF`, :data:`TABLE_REACH_LOW`, :data:`TABLE_REACH_HIGH`.

The settings come from :class:`~transmask_gym.scenes.metaworld.mt50.KeepOutSpec` (defaults and
per-task overrides are data in :mod:`~transmask_gym.scenes.metaworld.mt50`); the regions and the
placement are :mod:`transmask_gym.scenes.keepout`'s.

Example:
    >>> distractor_region(1.0)
    DistractorRegion(low=(-0.3, 0.45), high=(0.3, 0.85))
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np

from transmask_gym.scenes.keepout import DistractorRegion, KeepOut, geometry_boxes
from transmask_gym.scenes.metaworld.mt50 import KeepOutSpec

__all__ = [
    "ID_DISTRACTOR_HALF",
    "TABLE_REACH_HIGH",
    "TABLE_REACH_LOW",
    "distractor_region",
    "task_bodies",
    "task_keepout",
]

_SCENE_ROOTS = frozenset({"tablelink", "RetainingWall", "base", "mocap"})
ID_DISTRACTOR_CENTRE = (0.0, 0.65)
ID_DISTRACTOR_HALF = (0.3, 0.2)
"""Half extents (m) of the ID distractor rectangle around ``(0, 0.65)``: x in [-0.3, 0.3],
y in [0.45, 0.85]."""
TABLE_REACH_LOW = (-0.45, 0.4)
TABLE_REACH_HIGH = (0.45, 0.95)
"""The table area within the hand's reach that distractors are kept inside."""


def task_bodies(model: Any, exclude: set[int]) -> list[int]:
    """Root bodies of the task's own objects and every body below them.

    Args:
        model: The scene's ``MjModel``.
        exclude: Body ids to leave out (the distractors).
    """
    roots = {
        body
        for body in range(1, model.nbody)
        if model.body_parentid[body] == 0
        and model.body(body).name not in _SCENE_ROOTS
        and body not in exclude
    }
    return [body for body in range(1, model.nbody) if int(model.body_rootid[body]) in roots]


def task_keepout(
    model: Any,
    data: Any,
    *,
    spec: KeepOutSpec,
    bodies: list[int],
    hand_xy: np.ndarray,
    objects_xy: np.ndarray,
    goal_xy: np.ndarray,
) -> KeepOut:
    """The keep-out of one episode, after Meta-World's reset placed the task.

    Args:
        model: The scene's ``MjModel``.
        data: Its ``MjData`` (the reset's poses).
        spec: The task's keep-out settings.
        bodies: The task's own bodies (:func:`task_bodies`).
        hand_xy: The hand's start in the plane.
        objects_xy: ``(K, 2)`` task object positions (Meta-World's observation).
        goal_xy: The goal in the plane.

    Returns:
        The union of geometry boxes, object and goal discs, and the hand-path corridors.
    """
    objects = np.asarray(objects_xy, dtype=np.float64).reshape(-1, 2)
    goal = np.asarray(goal_xy, dtype=np.float64)[:2]
    discs = [[*xy, spec.object_radius] for xy in objects] + [[*goal, spec.goal_radius]]
    waypoints = [np.asarray(hand_xy, dtype=np.float64)[:2], *objects, goal]
    corridors = [[*start, *end, spec.path_width] for start, end in itertools.pairwise(waypoints)]
    return KeepOut(
        boxes=geometry_boxes(
            model,
            data,
            np.flatnonzero(np.isin(model.geom_bodyid, bodies)),
            margin=spec.geometry_margin,
            height=spec.geometry_height,
            surface_extent=spec.surface_extent,
        ),
        discs=np.asarray(discs, dtype=np.float64),
        corridors=np.asarray(corridors, dtype=np.float64),
    )


def distractor_region(scale: float) -> DistractorRegion:
    """The ID rectangle (:data:`ID_DISTRACTOR_HALF`) widened by ``scale``, kept within reach.

    Example:
        >>> distractor_region(2.0)
        DistractorRegion(low=(-0.45, 0.4), high=(0.45, 0.95))
    """
    cx, cy = ID_DISTRACTOR_CENTRE
    hx, hy = (scale * half for half in ID_DISTRACTOR_HALF)
    low = (max(cx - hx, TABLE_REACH_LOW[0]), max(cy - hy, TABLE_REACH_LOW[1]))
    high = (min(cx + hx, TABLE_REACH_HIGH[0]), min(cy + hy, TABLE_REACH_HIGH[1]))
    return DistractorRegion(
        low=(round(low[0], 6), round(low[1], 6)), high=(round(high[0], 6), round(high[1], 6))
    )
