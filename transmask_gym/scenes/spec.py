"""What a scene catalogue lists: one registered scene as data.

- :class:`SceneSpec`: one scene id, its entry point and fixed keywords.

Each simulator's ``catalog.py`` builds its :class:`SceneSpec` list from this module, and
:mod:`transmask_gym.scenes.registry` collects the catalogues: imports flow one way.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

__all__ = ["SceneSpec"]


@dataclass(frozen=True)
class SceneSpec:
    """One registered scene.

    Attributes:
        id: The gymnasium id, e.g. ``"TransMask/metaworld-pick-place-v0"``.
        entry_point: ``"module:Class"`` of the environment, imported on ``make``.
        simulator: ``"metaworld"`` or ``"robosuite"``.
        task: The simulator's task name.
        max_episode_steps: Time limit applied by gymnasium.
        kwargs: Fixed constructor keywords (the task).
    """

    id: str
    entry_point: str
    simulator: str
    task: str
    max_episode_steps: int
    kwargs: dict[str, Any] = field(default_factory=dict)
