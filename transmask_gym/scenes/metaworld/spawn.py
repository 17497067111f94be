"""Where the target, the goal and the distractors of a Meta-World scene spawn.

- :class:`Placement`: one episode's sampled positions.
- :class:`SpawnPlan`: the spawn discs and separations of one scene; :meth:`SpawnPlan.sample`.
- :data:`CLEARANCE`: free gap (m) kept between any two footprints.

The target and the goal lie in a disc of ``radius`` around the workspace centre, the
distractors in a disc of ``distractor_spawn_radius`` around it (by default the same disc; the
factor-wise splits widen one of the two). The target and the goal are drawn first, at least the
task's ``min_goal_distance`` apart (Meta-World's own rule: its reset loops forever on a closer
pair), the one farther from the robot being the goal where the task
says so (``goal_beyond_target``, as in Meta-World's own object and goal ranges). The
distractors then avoid the target, the goal and each other by their footprint radii plus
:data:`CLEARANCE`.

Example:
    >>> from transmask_gym.scenes.metaworld.tasks import get_task
    >>> plan = SpawnPlan.for_task(get_task("push-v3"), radius=0.1, distractors=4, lookalike=False)
    >>> placement = plan.sample(np.random.default_rng(0))
    >>> placement.distractors_xy.shape
    (4, 2)
    >>> bool(np.linalg.norm(placement.target_xy - placement.goal_xyz[:2]) >= 0.15)
    True
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from transmask_gym.scenes.metaworld.model import BLOCK_HALF_SIZE
from transmask_gym.scenes.metaworld.tasks import REACH_RADIUS, WORKSPACE_CENTER, MetaWorldTask
from transmask_gym.scenes.sampling import SpawnError, sample_in_disc

__all__ = ["CLEARANCE", "Placement", "SpawnPlan"]

CLEARANCE = 0.01
_PAIR_ATTEMPTS = 200
_PAIR_TRIES = 50
_PLACEMENT_ATTEMPTS = 50


@dataclass(frozen=True)
class Placement:
    """One episode's sampled positions (world frame, metres).

    Attributes:
        target_xy: The target's xy.
        goal_xyz: The goal, for tasks whose goal is sampled; ``None`` when it follows the target.
        distractors_xy: ``(N, 2)`` distractor positions.
    """

    target_xy: np.ndarray
    goal_xyz: np.ndarray | None
    distractors_xy: np.ndarray


@dataclass(frozen=True)
class SpawnPlan:
    """The spawn disc of one scene and the separations it keeps.

    Attributes:
        task: The Meta-World task.
        radius: Spawn disc radius in metres of the target and the goal.
        distractors: Number of distractors.
        distractor_radius: Footprint radius of one distractor.
        distractor_spawn_radius: Spawn disc radius of the distractors; ``None``: ``radius``.
    """

    task: MetaWorldTask
    radius: float
    distractors: int
    distractor_radius: float
    distractor_spawn_radius: float | None = None

    @classmethod
    def for_task(
        cls,
        task: MetaWorldTask,
        *,
        radius: float,
        distractors: int,
        lookalike: bool,
        distractor_spawn_radius: float | None = None,
    ) -> SpawnPlan:
        """The plan for ``task``, checked by one trial draw.

        Raises:
            ValueError: If a radius exceeds :data:`REACH_RADIUS`.
            SpawnError: If the objects do not fit into the disc; the message says so.
        """
        for name, value in (
            ("spawn_radius", radius),
            ("distractor_radius", distractor_spawn_radius),
        ):
            if value is not None and value > REACH_RADIUS:
                raise ValueError(
                    f"{name}={value} m reaches beyond the table and the robot's reach; use at "
                    f"most {REACH_RADIUS} m."
                )
        if task.goal_sampled and 2.0 * radius < task.min_goal_distance:
            raise SpawnError(
                f"A spawn radius of {radius:.3f} m is too small: {task.name} needs the target and "
                f"the goal {task.min_goal_distance} m apart, so use spawn_radius >= "
                f"{task.min_goal_distance / 2.0:.3f} m."
            )
        footprint = task.target_radius if lookalike else BLOCK_HALF_SIZE * np.sqrt(2.0)
        plan = cls(
            task=task,
            radius=radius,
            distractors=distractors,
            distractor_radius=footprint,
            distractor_spawn_radius=distractor_spawn_radius,
        )
        plan.sample(np.random.default_rng(0))
        return plan

    @property
    def center(self) -> tuple[float, float]:
        """The disc's xy centre."""
        return WORKSPACE_CENTER

    def sample(self, rng: np.random.Generator) -> Placement:
        """Draws the positions of one episode from ``rng``.

        A draw whose distractors got stuck (sequential rejection can paint itself into a corner
        in a crowded disc) is redrawn from scratch, up to a fixed number of times.

        Raises:
            SpawnError: If the objects cannot be placed.
        """
        error = SpawnError(f"Could not place the objects in {_PLACEMENT_ATTEMPTS} attempts.")
        for _ in range(_PLACEMENT_ATTEMPTS):
            try:
                return self._sample_once(rng)
            except SpawnError as failure:
                error = failure
        raise error

    def _sample_once(self, rng: np.random.Generator) -> Placement:
        target_xy, goal_xy = self._sample_target_goal(rng)
        occupied = (
            [target_xy.tolist()] if goal_xy is None else [target_xy.tolist(), goal_xy.tolist()]
        )
        distractors_xy = sample_in_disc(
            rng,
            center=self.center,
            radius=self.radius
            if self.distractor_spawn_radius is None
            else self.distractor_spawn_radius,
            count=self.distractors,
            min_separation=2.0 * self.distractor_radius + CLEARANCE,
            occupied=occupied,
            occupied_separation=self.task.target_radius + self.distractor_radius + CLEARANCE,
            max_tries=200,
        )
        goal_xyz = None
        if goal_xy is not None:
            low, high = self.task.goal_z or (self.task.object_z, self.task.object_z)
            goal_xyz = np.array([*goal_xy, rng.uniform(low, high)])
        return Placement(target_xy=target_xy, goal_xyz=goal_xyz, distractors_xy=distractors_xy)

    def _sample_target_goal(self, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray | None]:
        if not self.task.goal_sampled:
            (target_xy,) = sample_in_disc(
                rng, center=self.center, radius=self.radius, count=1, min_separation=0.0
            )
            return target_xy, None
        # A little above Meta-World's bound, so that its own `< min_goal_distance` test never loops.
        separation = self.task.min_goal_distance + 1e-3
        for _ in range(_PAIR_ATTEMPTS):
            try:
                target_xy, goal_xy = sample_in_disc(
                    rng,
                    center=self.center,
                    radius=self.radius,
                    count=2,
                    min_separation=separation,
                    max_tries=_PAIR_TRIES,
                )
            except SpawnError:
                continue
            if self.task.goal_beyond_target and goal_xy[1] < target_xy[1]:
                # Ordering the pair by y keeps its distance distribution; the target's marginal
                # then leans towards the robot's side of the disc, the goal's away from it.
                target_xy, goal_xy = goal_xy, target_xy
            return target_xy, goal_xy
        raise SpawnError(
            f"Could not place the target and the goal {separation:.3f} m apart in a spawn disc of "
            f"radius {self.radius:.3f} m; use a larger spawn_radius."
        )
