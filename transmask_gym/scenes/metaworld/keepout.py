"""Where distractors must not start in a range task: the keep-out, and placement outside it.

- :class:`KeepOut`: boxes, discs and corridors in the table plane; :meth:`KeepOut.blocks`.
- :func:`task_keepout`: one episode's keep-out from the task's geometry, objects, goal and hand.
- :func:`task_bodies`: the bodies of the task's own objects (every root body but the robot's, the
  table's and the scene's distractors).
- :class:`DistractorRegion`: the rectangle distractors are drawn in; :func:`distractor_region`.
- :func:`place_outside`: distractor positions in the region, clear of the keep-out and each other.

The settings come from :class:`~transmask_gym.scenes.metaworld.mt50.KeepOutSpec` (defaults and
per-task overrides are data in :mod:`~transmask_gym.scenes.metaworld.mt50`).

Example:
    >>> keepout = KeepOut(boxes=np.array([[-0.1, 0.6, 0.1, 0.8]]), discs=np.zeros((0, 3)),
    ...                   corridors=np.array([[0.0, 0.4, 0.3, 0.4, 0.05]]))
    >>> keepout.blocks(np.array([[0.0, 0.7], [0.2, 0.42], [0.3, 0.7]]), pad=0.0).tolist()
    [True, True, False]
    >>> region = DistractorRegion(low=(-0.3, 0.3), high=(0.3, 0.9))
    >>> xy = place_outside(np.random.default_rng(0), region, keepout, count=3, footprint=0.03)
    >>> bool(keepout.blocks(xy, pad=0.03).any())
    False
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any

import numpy as np

from transmask_gym.scenes.metaworld.mt50 import KeepOutSpec
from transmask_gym.scenes.sampling import SpawnError

__all__ = [
    "ID_DISTRACTOR_HALF",
    "TABLE_REACH_HIGH",
    "TABLE_REACH_LOW",
    "DistractorRegion",
    "KeepOut",
    "distractor_region",
    "place_outside",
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
_TRIES = 2000
_ATTEMPTS = 20


@dataclass(frozen=True)
class KeepOut:
    """Regions of the table plane (world xy, metres) where no distractor may start.

    Attributes:
        boxes: ``(N, 4)`` rectangles ``x_min, y_min, x_max, y_max``.
        discs: ``(M, 3)`` discs ``x, y, radius``.
        corridors: ``(K, 5)`` segments with a half-width ``x0, y0, x1, y1, half_width``.
    """

    boxes: np.ndarray
    discs: np.ndarray
    corridors: np.ndarray

    def blocks(self, xy: np.ndarray, pad: float) -> np.ndarray:
        """Whether a footprint of radius ``pad`` at each point of ``xy`` (``(P, 2)``) overlaps."""
        points = np.atleast_2d(np.asarray(xy, dtype=np.float64))
        hit = np.zeros(len(points), dtype=bool)
        for x0, y0, x1, y1 in self.boxes:
            dx = np.maximum(np.maximum(x0 - points[:, 0], points[:, 0] - x1), 0.0)
            dy = np.maximum(np.maximum(y0 - points[:, 1], points[:, 1] - y1), 0.0)
            hit |= np.hypot(dx, dy) <= pad  # 0 inside the box
        for x, y, radius in self.discs:
            hit |= np.hypot(points[:, 0] - x, points[:, 1] - y) < radius + pad
        for x0, y0, x1, y1, half in self.corridors:
            start, segment = np.array([x0, y0]), np.array([x1 - x0, y1 - y0])
            length2 = float(segment @ segment)
            t = np.zeros(len(points))
            if length2 > 0.0:
                t = np.clip((points - start) @ segment / length2, 0.0, 1.0)
            nearest = start + t[:, None] * segment
            hit |= np.linalg.norm(points - nearest, axis=1) < half + pad
        return hit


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


def _geometry_boxes(model: Any, data: Any, bodies: list[int], spec: KeepOutSpec) -> np.ndarray:
    geoms = np.flatnonzero(np.isin(model.geom_bodyid, bodies))
    boxes = []
    for geom in geoms:
        rotation = data.geom_xmat[geom].reshape(3, 3)
        centre = data.geom_xpos[geom] + rotation @ model.geom_aabb[geom, :3]
        half = np.abs(rotation) @ model.geom_aabb[geom, 3:]
        if centre[2] - half[2] > spec.geometry_height or half[:2].max() > spec.surface_extent:
            continue
        grow = half[:2] + spec.geometry_margin
        boxes.append([*(centre[:2] - grow), *(centre[:2] + grow)])
    return np.asarray(boxes, dtype=np.float64).reshape(-1, 4)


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
        boxes=_geometry_boxes(model, data, bodies, spec),
        discs=np.asarray(discs, dtype=np.float64),
        corridors=np.asarray(corridors, dtype=np.float64),
    )


@dataclass(frozen=True)
class DistractorRegion:
    """The rectangle (world xy) in which distractors of a range task are drawn."""

    low: tuple[float, float]
    high: tuple[float, float]

    def free_fraction(self, keepout: KeepOut, pad: float, grid: int = 40) -> float:
        """The share of the rectangle where a footprint of radius ``pad`` clears the keep-out."""
        xs = np.linspace(self.low[0], self.high[0], grid)
        ys = np.linspace(self.low[1], self.high[1], grid)
        points = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
        return float(1.0 - keepout.blocks(points, pad).mean())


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
    return DistractorRegion(low=(round(low[0], 6), round(low[1], 6)), high=(high[0], high[1]))


def place_outside(
    rng: np.random.Generator,
    region: DistractorRegion,
    keepout: KeepOut,
    *,
    count: int,
    footprint: float,
    clearance: float = 0.01,
    task: str = "the task",
) -> np.ndarray:
    """``count`` distractor positions in ``region``, clear of ``keepout`` and of each other.

    Args:
        rng: Source of randomness.
        region: Where distractors may start.
        keepout: Where they may not.
        count: Number of distractors.
        footprint: Radius of one distractor's footprint.
        clearance: Free gap kept around every footprint.
        task: Task name for the error message.

    Returns:
        ``(count, 2)`` positions.

    Raises:
        SpawnError: If they cannot be placed; the message says how much of the region is free.
    """
    pad = footprint + clearance
    low, high = np.asarray(region.low), np.asarray(region.high)
    for _ in range(_ATTEMPTS):
        points: list[np.ndarray] = []
        for _index in range(count):
            candidates = rng.uniform(low, high, size=(_TRIES, 2))
            free = ~keepout.blocks(candidates, pad)
            for point in points:
                free &= np.linalg.norm(candidates - point, axis=1) >= 2.0 * footprint + clearance
            if not free.any():
                break
            points.append(candidates[int(np.argmax(free))])
        if len(points) == count:
            return np.asarray(points, dtype=np.float64).reshape(count, 2)
    raise SpawnError(
        f"Could not place {count} distractors outside the keep-out of {task} in the region "
        f"x in [{low[0]:.2f}, {high[0]:.2f}], y in [{low[1]:.2f}, {high[1]:.2f}] (only "
        f"{region.free_fraction(keepout, pad):.0%} of it is free); use fewer distractors or a "
        "larger distractor_radius."
    )
