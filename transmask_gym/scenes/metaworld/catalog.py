"""The Meta-World scenes' ids (data only; imports no simulator).

- :data:`METAWORLD_SCENES`: the four hand-wired scenes (pick-place, push, dial-turn, reach).
- :data:`METAWORLD_TASK_SCENES`: one scene per other covered MT50 task
  (:func:`~transmask_gym.scenes.metaworld.coverage.covered_tasks`), all
  ``TransMask/metaworld-<task>-v0``.
- :func:`metaworld_scene_id`: the id of a task's scene.
- :func:`unknown_scene_hint`: for an unknown ``TransMask/metaworld-...`` id, why it is not there.

``TransMask/metaworld-reach-v0`` is the small task of the RL tests and examples: the hand reaches
a sampled goal; Meta-World's puck stays in the scene as an irrelevant object (see
:class:`~transmask_gym.scenes.metaworld.tasks.MetaWorldTask`'s ``target_relevant``).

Example:
    >>> metaworld_scene_id("drawer-open-v3")
    'TransMask/metaworld-drawer-open-v0'
"""

from __future__ import annotations

from transmask_gym.scenes.metaworld.coverage import coverage_message, covered_tasks
from transmask_gym.scenes.metaworld.mt50 import MT50_TASKS
from transmask_gym.scenes.spec import SceneSpec

__all__ = [
    "METAWORLD_SCENES",
    "METAWORLD_TASK_SCENES",
    "metaworld_scene_id",
    "unknown_scene_hint",
]

_SCENE_CLASS = "transmask_gym.scenes.metaworld.scene:MetaWorldScene"
_ENTRY_POINT = "transmask_gym.scenes.factory:make_scene_instance"
_HAND_WIRED = ("pick-place-v3", "push-v3", "dial-turn-v3", "reach-v3")
_MAX_EPISODE_STEPS = 500  # Meta-World's own max_path_length


def metaworld_scene_id(task: str) -> str:
    """``TransMask/metaworld-<task without -v3>-v0``."""
    return f"TransMask/metaworld-{task.removesuffix('-v3')}-v0"


def _spec(task: str) -> SceneSpec:
    return SceneSpec(
        id=metaworld_scene_id(task),
        entry_point=_ENTRY_POINT,
        simulator="metaworld",
        task=task,
        max_episode_steps=_MAX_EPISODE_STEPS,
        kwargs={"scene_class": _SCENE_CLASS, "task": task},
    )


METAWORLD_SCENES: tuple[SceneSpec, ...] = tuple(_spec(task) for task in _HAND_WIRED)

METAWORLD_TASK_SCENES: tuple[SceneSpec, ...] = tuple(
    _spec(task) for task in covered_tasks() if task not in _HAND_WIRED
)


def unknown_scene_hint(scene_id: str) -> str:
    """Why ``scene_id`` is no Meta-World scene: the covered tasks, and the reason for the rest.

    Returns an empty string for an id that does not start like a Meta-World scene's.
    """
    prefix = "TransMask/metaworld-"
    if not scene_id.startswith(prefix):
        return ""
    name, _, version = scene_id[len(prefix) :].rpartition("-")
    task = f"{name}-v3"
    if task in MT50_TASKS and task in covered_tasks() and version != "v0":
        return f" Did you mean {metaworld_scene_id(task)!r}?"
    head = (
        f"{task} is an MT50 task that is not covered."
        if task in MT50_TASKS
        else f"{task!r} is not an MT50 task."
    )
    return f" {head} {coverage_message()}"
