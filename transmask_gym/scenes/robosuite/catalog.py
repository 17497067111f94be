"""The robosuite scenes' ids (data only; imports no simulator).

Horizons at 20 Hz control: Lift 200 steps (10 s), Stack and Push 300 (15 s; a push across the
0.2 m OOD disc can need to re-approach the cube).
"""

from __future__ import annotations

from transmask_gym.scenes.spec import SceneSpec

__all__ = ["ROBOSUITE_SCENES"]

_SCENE_CLASS = "transmask_gym.scenes.robosuite.scene:RobosuiteScene"
_ENTRY_POINT = "transmask_gym.scenes.factory:make_scene_instance"

ROBOSUITE_SCENES: tuple[SceneSpec, ...] = tuple(
    SceneSpec(
        id=f"TransMask/robosuite-{task.lower()}-v0",
        entry_point=_ENTRY_POINT,
        simulator="robosuite",
        task=task,
        max_episode_steps=horizon,
        kwargs={"scene_class": _SCENE_CLASS, "task": task},
    )
    for task, horizon in (("Lift", 200), ("Stack", 300), ("Push", 300))
)
