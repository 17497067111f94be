"""Placement of objects in a spawn disc without overlap.

- :func:`sample_in_disc`: points in a disc, pairwise at least a separation apart, by rejection.

Example:
    >>> rng = np.random.default_rng(0)
    >>> points = sample_in_disc(rng, center=(0.0, 0.6), radius=0.1, count=3, min_separation=0.05)
    >>> points.shape
    (3, 2)
    >>> bool(np.all(np.linalg.norm(points - np.array([0.0, 0.6]), axis=1) <= 0.1))
    True
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["SpawnError", "sample_in_disc"]


class SpawnError(ValueError):
    """The objects do not fit into the spawn region."""


def sample_in_disc(
    rng: np.random.Generator,
    *,
    center: Sequence[float],
    radius: float,
    count: int,
    min_separation: float,
    occupied: Sequence[Sequence[float]] = (),
    max_tries: int = 2000,
    occupied_separation: float | None = None,
) -> np.ndarray:
    """Samples ``count`` xy points uniformly in a disc, apart from each other and from ``occupied``.

    Args:
        rng: Source of randomness.
        center: xy centre of the disc.
        radius: Disc radius in metres.
        count: Number of points.
        min_separation: Minimum distance between any two points (and to ``occupied`` points).
        occupied: xy points already taken (e.g. a fixed goal).
        max_tries: Rejection-sampling attempts per point before giving up.
        occupied_separation: Minimum distance from a new point to an ``occupied`` point, when it
            differs from ``min_separation`` (e.g. a large target among small distractors);
            ``None`` uses ``min_separation``.

    Returns:
        Array of shape ``(count, 2)``.

    Raises:
        SpawnError: If the points cannot be placed; the message names the radius and separation.
    """
    center_xy = np.asarray(center, dtype=np.float64)[:2]
    taken = [np.asarray(p, dtype=np.float64)[:2] for p in occupied]
    taken_separation = min_separation if occupied_separation is None else occupied_separation
    # Packing bound: discs of diameter min_separation must fit into a disc of radius + sep/2.
    needed = len(taken) * (taken_separation / 2.0) ** 2 + count * (min_separation / 2.0) ** 2
    if needed > 0.9 * (radius + min_separation / 2.0) ** 2 * 0.9069:
        raise SpawnError(
            f"A spawn radius of {radius:.3f} m is too small to fit {count + len(taken)} objects "
            f"{min_separation:.3f} m apart; use a larger spawn_radius or fewer distractors."
        )
    points: list[np.ndarray] = []
    for _ in range(count):
        for _attempt in range(max_tries):
            r = radius * np.sqrt(rng.uniform())
            theta = rng.uniform(0.0, 2.0 * np.pi)
            candidate = center_xy + r * np.array([np.cos(theta), np.sin(theta)])
            if all(np.linalg.norm(candidate - p) >= taken_separation for p in taken) and all(
                np.linalg.norm(candidate - p) >= min_separation for p in points
            ):
                points.append(candidate)
                break
        else:
            raise SpawnError(
                f"Could not place {count} objects {min_separation:.3f} m apart in a spawn disc of "
                f"radius {radius:.3f} m after {max_tries} tries each; use a larger spawn_radius "
                "or fewer distractors."
            )
    return np.array(points, dtype=np.float64).reshape(count, 2)
