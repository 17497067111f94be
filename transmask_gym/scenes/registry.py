"""The scene registry: gymnasium ids of every TransMask scene, registered on import.

- :class:`~transmask_gym.scenes.spec.SceneSpec`: one scene (defined in ``spec.py``, which the
  catalogues import, so that they and this registry do not import each other).
- :func:`scene_specs`: every known scene, by id.
- :func:`register_scenes`: registers them with gymnasium (idempotent; imports no simulator).
- :func:`make_scene`: ``gymnasium.make`` with an error that lists the known ids.

Each simulator lists its scenes in its own ``catalog.py``, which imports nothing heavy, so that
``import transmask_gym`` stays fast and works without the simulators being used.
"""

from __future__ import annotations

from typing import Any

import gymnasium

from transmask_gym.scenes.metaworld.catalog import (
    METAWORLD_SCENES,
    METAWORLD_TASK_SCENES,
    unknown_scene_hint,
)
from transmask_gym.scenes.robosuite.catalog import ROBOSUITE_SCENES
from transmask_gym.scenes.spec import SceneSpec

__all__ = ["SceneSpec", "make_scene", "register_scenes", "scene_specs"]


def scene_specs() -> dict[str, SceneSpec]:
    """Every known scene, by gymnasium id."""
    return {
        spec.id: spec for spec in (*METAWORLD_SCENES, *METAWORLD_TASK_SCENES, *ROBOSUITE_SCENES)
    }


def register_scenes() -> None:
    """Registers every scene with gymnasium; calling it again changes nothing."""
    for spec in scene_specs().values():
        if spec.id in gymnasium.registry:
            continue
        gymnasium.register(
            id=spec.id,
            entry_point=spec.entry_point,
            max_episode_steps=spec.max_episode_steps,
            kwargs=dict(spec.kwargs),
            disable_env_checker=True,
        )


def make_scene(scene_id: str, **kwargs: Any) -> gymnasium.Env:
    """Makes a registered scene; an unknown id lists the known ones.

    Args:
        scene_id: A TransMask gymnasium id.
        **kwargs: Scene keywords (``split``, ``distractors``, ``table``, ...).

    Returns:
        The environment, wrapped by gymnasium's time limit.

    Raises:
        ValueError: For an unknown id; the message lists the known ones (and, for a Meta-World
            id, says why its task is not covered).
    """
    specs = scene_specs()
    if scene_id not in specs:
        raise ValueError(
            f"Unknown scene {scene_id!r}; known scenes: {sorted(specs)}."
            f"{unknown_scene_hint(scene_id)}"
        )
    register_scenes()
    return gymnasium.make(scene_id, **kwargs)
