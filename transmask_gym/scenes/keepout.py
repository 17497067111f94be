"""Keep-out regions in the table plane, and distractor placement outside them (any simulator).

- :class:`KeepOut`: boxes, discs and corridors in the table plane; :meth:`KeepOut.blocks`.
- :func:`geometry_boxes`: the xy bounding boxes of geoms that stand on the table's surface.
- :class:`DistractorRegion`: the rectangle distractors are drawn in.
- :func:`place_outside`: distractor positions in the region, clear of the keep-out and each other.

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

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from transmask_gym.scenes.sampling import SpawnError

__all__ = ["DistractorRegion", "KeepOut", "geometry_boxes", "place_outside"]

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


def geometry_boxes(
    model: Any,
    data: Any,
    geoms: Sequence[int] | np.ndarray,
    *,
    margin: float,
    height: float,
    surface_extent: float,
    floor_z: float = 0.0,
    surface_top: float | None = None,
) -> np.ndarray:
    """The xy bounding boxes (grown by ``margin``) of the geoms that obstruct the table's surface.

    Args:
        model: The ``MjModel``.
        data: Its ``MjData`` (the current poses).
        geoms: Geom ids to consider.
        margin: Growth of each box, metres.
        height: Geoms whose lowest point lies more than this above ``floor_z`` are left out.
        surface_extent: Geoms wider than this (xy half-extent) are surfaces, left out.
        floor_z: Height of the surface distractors rest on.
        surface_top: Geoms whose highest point lies below ``floor_z + surface_top`` are part of
            the surface (a bin's floor), left out; ``None`` keeps them.

    Returns:
        ``(N, 4)`` boxes ``x_min, y_min, x_max, y_max``.
    """
    boxes = []
    for geom in np.asarray(geoms, dtype=np.int64):
        rotation = data.geom_xmat[geom].reshape(3, 3)
        centre = data.geom_xpos[geom] + rotation @ model.geom_aabb[geom, :3]
        half = np.abs(rotation) @ model.geom_aabb[geom, 3:]
        if centre[2] - half[2] > floor_z + height or half[:2].max() > surface_extent:
            continue
        if surface_top is not None and centre[2] + half[2] < floor_z + surface_top:
            continue
        grow = half[:2] + margin
        boxes.append([*(centre[:2] - grow), *(centre[:2] + grow)])
    return np.asarray(boxes, dtype=np.float64).reshape(-1, 4)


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
