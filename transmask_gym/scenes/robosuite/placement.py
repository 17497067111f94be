"""A robosuite placement sampler for a spawn disc.

- :class:`DiscSampler`: a robosuite ``ObjectPositionSampler`` that draws object centres uniformly
  in a disc, keeps every pair of objects apart by the sum of their horizontal radii plus a
  clearance (room for the open fingers between neighbours) and draws a random yaw per object
  (an object named in ``yaw_symmetry`` within its fundamental domain: a cube, symmetric under
  quarter turns, in [-45°, 45°), which reaches every pose it can physically have);
  a pass that jams is restarted. Objects named in ``region_radii`` spawn in a disc of their
  own radius about the same centre (the factor-wise splits widen the distractors' or the task
  objects' region alone).
  Objects without joints (visual markers such as a goal) take part in the placement, so that
  nothing spawns on them, and are returned apart in :attr:`DiscSampler.markers`. A placement that
  does not fit raises :class:`~transmask_gym.scenes.sampling.SpawnError`.

robosuite is imported by this module: import it only where robosuite is used.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from transmask_gym._gl import prepare_simulator

prepare_simulator("robosuite")  # the extra is there, the GL back end chosen: then robosuite

from robosuite.utils.placement_samplers import ObjectPositionSampler  # noqa: E402

from transmask_gym.scenes.sampling import SpawnError  # noqa: E402

__all__ = ["DEFAULT_CLEARANCE", "DiscSampler"]

DEFAULT_CLEARANCE = 0.015
_BATCH = 32  # candidate points drawn at once
Placement = tuple[Any, Any, Any]


class DiscSampler(ObjectPositionSampler):
    """Places robosuite objects uniformly in a disc on the table, apart from each other.

    Args:
        name: Sampler name.
        mujoco_objects: Objects in placement order (earlier ones are placed first).
        center: xy centre of the disc (world frame).
        radius: Disc radius in metres (object centres lie inside it).
        table_height: z of the table top.
        rng: The generator every draw comes from; replace :attr:`rng` to reseed.
        clearance: Free gap between the footprints (horizontal radii) of any two objects.
        z_offset: Height above the table at which objects are dropped.
        max_tries: Draws per object before a placement pass gives up.
        restarts: Placement passes before raising (sequential placement can jam).
        region_radii: Object name to the radius of its own spawn disc (others use ``radius``).
        yaw_symmetry: Object name to the order ``k`` of its rotational symmetry about the
            vertical (4 for a cube): its yaw is drawn in ``[-pi/k, pi/k)``, so each physical
            pose appears with one quaternion (others: the full circle). Why: a cube turned by a
            quarter turn is the same cube, but its quaternion is not, and the scripted experts'
            alignment command (the yaw error modulo a quarter turn) would be a sawtooth of the
            observed quaternion with four jumps, which a regressor from ~100 demonstrations
            cannot fit (seen on Lift: BC 2/30 with the full circle, 27/30 within a quarter turn).
    """

    def __init__(
        self,
        name: str,
        mujoco_objects: Sequence[Any],
        *,
        center: Sequence[float],
        radius: float,
        table_height: float,
        rng: np.random.Generator,
        clearance: float = DEFAULT_CLEARANCE,
        z_offset: float = 0.01,
        max_tries: int = 256,
        restarts: int = 50,
        region_radii: Mapping[str, float] | None = None,
        yaw_symmetry: Mapping[str, int] | None = None,
    ) -> None:
        super().__init__(
            name=name,
            mujoco_objects=list(mujoco_objects),
            ensure_object_boundary_in_range=False,
            ensure_valid_placement=True,
            reference_pos=(float(center[0]), float(center[1]), float(table_height)),
            z_offset=z_offset,
            rng=rng,
        )
        self.radius = float(radius)
        self.clearance = float(clearance)
        self.max_tries = int(max_tries)
        self.restarts = int(restarts)
        self.region_radii = {str(k): float(v) for k, v in (region_radii or {}).items()}
        self.yaw_symmetry = {str(k): int(v) for k, v in (yaw_symmetry or {}).items()}
        if any(order < 1 for order in self.yaw_symmetry.values()):
            raise ValueError(f"yaw_symmetry orders must be >= 1, got {self.yaw_symmetry}.")
        self.markers: dict[str, Placement] = {}

    def _draw_xy(self, count: int, radius: float) -> np.ndarray:
        """``count`` points uniformly in the disc of ``radius``, shape ``(count, 2)``."""
        r = radius * np.sqrt(self.rng.uniform(size=count))
        theta = self.rng.uniform(0.0, 2.0 * np.pi, size=count)
        offsets = np.stack([r * np.cos(theta), r * np.sin(theta)], axis=1)
        return np.asarray(self.reference_pos[:2]) + offsets

    def _place_all(self, placed: dict[str, Placement]) -> dict[str, Placement] | None:
        """One pass of sequential rejection sampling; ``None`` when an object did not fit.

        Two objects keep their footprints (horizontal radii) plus the clearance apart; an object
        and a marker only their footprints.
        """
        centres = [np.asarray(pos[:2], dtype=np.float64) for pos, _, _ in placed.values()]
        radii = [float(other.horizontal_radius) for _, _, other in placed.values()]
        movable = [bool(other.joints) for _, _, other in placed.values()]
        for obj in self.mujoco_objects:
            radius, moves = float(obj.horizontal_radius), bool(obj.joints)
            gaps = np.array(
                [
                    radius + r + (self.clearance if moves and m else 0.0)
                    for r, m in zip(radii, movable, strict=True)
                ]
            )
            xy = None
            for _ in range(max(1, self.max_tries // _BATCH)):
                candidates = self._draw_xy(_BATCH, self.region_radii.get(obj.name, self.radius))
                if centres:
                    distance = np.linalg.norm(
                        candidates[:, None] - np.array(centres)[None], axis=-1
                    )
                    valid = np.flatnonzero(np.all(distance >= gaps, axis=1))
                else:
                    valid = np.arange(_BATCH)
                if valid.size:
                    xy = candidates[valid[0]]
                    break
            if xy is None:
                return None
            z = self.reference_pos[2] + self.z_offset - obj.bottom_offset[-1]
            order = self.yaw_symmetry.get(obj.name)  # one draw either way
            yaw = (
                self.rng.uniform(0.0, 2.0 * np.pi)
                if order is None
                else self.rng.uniform(-np.pi / order, np.pi / order)
            )
            quat = np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])
            placed[obj.name] = ((float(xy[0]), float(xy[1]), float(z)), quat, obj)
            centres.append(xy)
            radii.append(radius)
            movable.append(moves)
        return placed

    def sample(
        self,
        fixtures: dict[str, Placement] | None = None,
        reference: Any = None,
        on_top: bool = True,
    ) -> dict[str, Placement]:
        """Places every object; returns those with joints and keeps markers in :attr:`markers`.

        Args:
            fixtures: Placements already made (name to ``(pos, quat, object)``); kept clear of.
            reference: Unused (the disc's centre is the reference).
            on_top: Unused (objects rest on the table).

        Returns:
            Object name to ``(pos, quat (w, x, y, z), object)`` for the objects with joints.

        Raises:
            SpawnError: If the objects cannot be placed apart in the disc.
        """
        for _ in range(self.restarts):
            placed = self._place_all(dict(fixtures or {}))
            if placed is not None:
                break
        else:
            raise SpawnError(
                f"A spawn radius of {self.radius:.3f} m is too small to place "
                f"{len(self.mujoco_objects)} objects {self.clearance:.3f} m apart; use a larger "
                "spawn_radius or fewer distractors."
            )
        self.markers = {name: p for name, p in placed.items() if not p[2].joints}
        return {name: p for name, p in placed.items() if p[2].joints}
