"""The Meta-World scenes' ids (data only; imports no simulator).

``TransMask/metaworld-reach-v0`` is the small task of the RL tests and examples: the hand reaches
a sampled goal; Meta-World's puck stays in the scene as an irrelevant object (see
:class:`~transmask_gym.scenes.metaworld.tasks.MetaWorldTask`'s ``target_relevant``).
"""

from __future__ import annotations

from transmask_gym.scenes.registry import SceneSpec

__all__ = ["METAWORLD_SCENES"]

_SCENE_CLASS = "transmask_gym.scenes.metaworld.scene:MetaWorldScene"
_ENTRY_POINT = "transmask_gym.scenes.factory:make_scene_instance"

METAWORLD_SCENES: tuple[SceneSpec, ...] = tuple(
    SceneSpec(
        id=f"TransMask/metaworld-{task.removesuffix('-v3')}-v0",
        entry_point=_ENTRY_POINT,
        simulator="metaworld",
        task=task,
        max_episode_steps=500,
        kwargs={"scene_class": _SCENE_CLASS, "task": task},
    )
    for task in ("pick-place-v3", "push-v3", "dial-turn-v3", "reach-v3")
)
