"""Meta-World task facts, table textures and split presets (data only; imports no simulator).

- :class:`MetaWorldTask`: what the scene needs to know about one Meta-World task.
- :data:`METAWORLD_TASKS`: the four hand-wired tasks (spawn discs around the workspace centre).
- :func:`range_task`: the task of any other MT50 task (Meta-World's own spawn ranges).
- :data:`METAWORLD_TABLES`: table texture name -> file under ``metaworld/assets/textures/``.
- :data:`METAWORLD_TABLE_NAMES`: every table texture a scene offers: those files and the
  generated ones (:mod:`~transmask_gym.scenes.generated_tables`).
- :data:`METAWORLD_MIX_TABLES`: the tables of the ``"mix"`` training mix
  (:mod:`~transmask_gym.data.table_mix`); :data:`METAWORLD_UNSEEN_TABLES`: the held-out
  tables of the ``"ood-texture-unseen"`` split, which no preset or mix trains on.
- :data:`METAWORLD_PRESETS`: the split presets: ``"id"``, the combined ``"ood"`` and one split
  per OOD factor (:func:`~transmask_gym.scenes.options.factor_presets`).
- :data:`WORKSPACE_CENTER`: xy centre of every spawn disc.
- :func:`get_task`: a task by name (hand-wired or any MT50 task); an unknown name lists the
  covered ones.

Spawn region. Every object (target, goal, distractors) spawns uniformly in a disc of
``spawn_radius`` around :data:`WORKSPACE_CENTER` ``(0, 0.7)``, the middle of Meta-World's own
object and goal ranges. With the OOD radius (0.2 m) the disc spans x in [-0.2, 0.2] and
y in [0.5, 0.9]: inside the table (x in [-0.7, 0.7], y in [0.2, 1.0]) and inside the hand's
mocap range of all three tasks (x in [-0.5, 0.5], y in [0.4, 1.0]), so no clipping is needed at
0.2 m; the scene clips the disc to :data:`REACH_RADIUS` (0.25 m) around the centre so that larger
user radii stay within the robot's reach and the table's retaining walls.

Every other MT50 task (``spawn="range"``) keeps Meta-World's own spawn: in the ID split its
objects and goal are drawn from the task's own initial-position range
(``_random_reset_space``); a split that widens the target's region widens that range about its
centre by ``target_radius / ID radius`` (2 for ``ood``; see
:mod:`~transmask_gym.scenes.metaworld.ranges`). Its distractors avoid a per-task keep-out
(:mod:`~transmask_gym.scenes.metaworld.keepout`).

Example:
    >>> get_task("pick-place-v3").policy
    'SawyerPickPlaceV3Policy'
    >>> sorted(METAWORLD_TABLES)
    ['darkwood', 'granite', 'marble', 'wood']
    >>> METAWORLD_PRESETS["ood-texture-unseen"].table
    ('gen-8', 'gen-9', 'gen-10', 'gen-11')
"""

from __future__ import annotations

from dataclasses import dataclass

from transmask_gym.scenes.generated_tables import GENERATED_TABLES
from transmask_gym.scenes.metaworld.coverage import coverage_message
from transmask_gym.scenes.metaworld.mt50 import (
    DEFAULT_KEEPOUT,
    IRRELEVANT_TARGET,
    MT50_TASKS,
    KeepOutSpec,
    keepout_spec,
)
from transmask_gym.scenes.options import SplitPreset, factor_presets

__all__ = [
    "METAWORLD_MIX_TABLES",
    "METAWORLD_PRESETS",
    "METAWORLD_TABLES",
    "METAWORLD_TABLE_NAMES",
    "METAWORLD_TASKS",
    "METAWORLD_UNSEEN_TABLES",
    "REACH_RADIUS",
    "WORKSPACE_CENTER",
    "MetaWorldTask",
    "get_task",
    "range_task",
]

WORKSPACE_CENTER: tuple[float, float] = (0.0, 0.7)
"""xy centre (metres, world frame) of the spawn discs."""

REACH_RADIUS = 0.25
"""Largest spawn radius that keeps every object on the table and within the hand's reach."""


@dataclass(frozen=True)
class MetaWorldTask:
    """What the scene needs to know about one Meta-World task.

    Attributes:
        name: Meta-World's name, e.g. ``"pick-place-v3"``.
        policy: Class name of Meta-World's scripted policy in ``metaworld.policies``; ``None``:
            the one ``metaworld.policies.ENV_POLICY_MAP`` names for the task.
        target_joint: The joint that moves the target; its body gives the target's quaternion.
            ``None`` (range tasks): the quaternion is Meta-World's own observation.
        target_radius: Footprint radius of the target on the table, in metres.
        goal_sampled: Whether the goal is sampled (pick-place, push) or follows the target (dial).
        goal_z: ``(low, high)`` goal height range (Meta-World's own); ``None`` keeps the object's z.
        object_z: Height of the target's rest position in Meta-World's reset vector.
        min_goal_distance: Meta-World's minimum xy distance between target and goal (its reset
            loops forever on a closer pair, so the scene never samples one).
        goal_beyond_target: The goal lies farther from the robot (larger y) than the target, as
            in Meta-World's own ranges; its scripted policies push and carry away from the robot
            and fail more often the other way.
        target_relevant: Whether the target's pose is relevant to the task.
        spawn: ``"disc"`` (the hand-wired spawn discs of the module docstring) or ``"range"``
            (Meta-World's own spawn range, widened for OOD; distractors avoid ``keepout``).
        keepout: Distractor keep-out settings (``"range"`` tasks).
    """

    name: str
    policy: str | None
    target_joint: str | None
    target_radius: float
    goal_sampled: bool
    goal_z: tuple[float, float] | None
    object_z: float
    min_goal_distance: float
    goal_beyond_target: bool
    target_relevant: bool = True
    spawn: str = "disc"
    keepout: KeepOutSpec = DEFAULT_KEEPOUT


METAWORLD_TASKS: dict[str, MetaWorldTask] = {
    task.name: task
    for task in (
        MetaWorldTask(
            name="pick-place-v3",
            policy="SawyerPickPlaceV3Policy",
            target_joint="objjoint",
            target_radius=0.02,
            goal_sampled=True,
            goal_z=(0.05, 0.3),
            object_z=0.02,
            min_goal_distance=0.15,
            goal_beyond_target=True,
        ),
        MetaWorldTask(
            name="push-v3",
            policy="SawyerPushV3Policy",
            target_joint="objjoint",
            target_radius=0.02,
            goal_sampled=True,
            goal_z=None,
            object_z=0.02,
            min_goal_distance=0.15,
            goal_beyond_target=True,
        ),
        MetaWorldTask(
            name="dial-turn-v3",
            policy="SawyerDialTurnV3Policy",
            target_joint="knob_Joint_1",
            target_radius=0.05,
            goal_sampled=False,
            goal_z=None,
            object_z=0.0,
            min_goal_distance=0.0,
            goal_beyond_target=False,
        ),
        MetaWorldTask(
            name="reach-v3",
            policy="SawyerReachV3Policy",
            target_joint="objjoint",
            target_radius=0.02,
            goal_sampled=True,
            goal_z=(0.05, 0.3),
            object_z=0.02,
            min_goal_distance=0.15,
            goal_beyond_target=True,
            target_relevant=False,
        ),
    )
}

METAWORLD_TABLES: dict[str, str] = {
    "wood": "wood2.png",  # Meta-World's own table texture (T_table)
    "marble": "marble.png",
    "granite": "granite.png",
    "darkwood": "darkwood.png",
}

METAWORLD_TABLE_NAMES: tuple[str, ...] = (*METAWORLD_TABLES, *GENERATED_TABLES)

# The training mix: the ID table, two of the shipped textures and eight generated ones; the
# ``ood`` table (marble) and the last four generated tables stay out of every training mix.
METAWORLD_MIX_TABLES: tuple[str, ...] = ("wood", "granite", "darkwood", *GENERATED_TABLES[:8])
METAWORLD_UNSEEN_TABLES: tuple[str, ...] = GENERATED_TABLES[8:]

METAWORLD_PRESETS: dict[str, SplitPreset] = factor_presets(
    id_table="wood",
    ood_table="marble",
    id_radius=0.1,
    ood_radius=0.2,
    unseen_tables=METAWORLD_UNSEEN_TABLES,
)


def range_task(name: str) -> MetaWorldTask:
    """The task ``name`` of MT50 with Meta-World's own spawn range (``spawn="range"``).

    Example:
        >>> task = range_task("drawer-open-v3")
        >>> task.spawn, task.policy, task.keepout.path_width
        ('range', None, 0.05)
    """
    return MetaWorldTask(
        name=name,
        policy=None,
        target_joint=None,
        target_radius=0.0,
        goal_sampled=False,
        goal_z=None,
        object_z=0.0,
        min_goal_distance=0.0,
        goal_beyond_target=False,
        target_relevant=name not in IRRELEVANT_TARGET,
        spawn="range",
        keepout=keepout_spec(name),
    )


def get_task(name: str) -> MetaWorldTask:
    """The task called ``name``: a hand-wired one, or any other MT50 task as a range task.

    Raises:
        ValueError: For a name outside MT50; the message lists the covered tasks (those whose
            expert passed :mod:`benchmarks/metaworld_coverage.py`) and why the others are not.
    """
    if name in METAWORLD_TASKS:
        return METAWORLD_TASKS[name]
    if name in MT50_TASKS:
        return range_task(name)

    raise ValueError(
        f"Unknown Meta-World task {name!r}; known tasks: the MT50 tasks {list(MT50_TASKS)}. "
        f"{coverage_message()}"
    )
