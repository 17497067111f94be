"""The gymnasium entry point of every scene: the scene class, wrapped for the visual modes.

- :func:`make_scene_instance`: builds a scene class by name; for ``obs_mode="visual"`` or
  ``"boxes"`` it builds the privileged scene and wraps it in
  :class:`~transmask_gym.observations.VisualObservation`.
- :data:`VISUAL_KEYWORDS`: the scene keywords that configure the visual state (defined in
  :mod:`~transmask_gym.scenes.keywords`).

Every catalogue registers this function with the scene class as a keyword, so
``gymnasium.make("TransMask/...", obs_mode="visual", image_size=64)`` works as any other scene
option does.
"""

from __future__ import annotations

import importlib
from typing import Any

import gymnasium

from transmask_gym.observations.wrapper import VisualConfig, VisualObservation
from transmask_gym.scenes.keywords import VISUAL_KEYWORDS, check_class_keywords
from transmask_gym.scenes.options import VISUAL_OBS_MODES

__all__ = ["VISUAL_KEYWORDS", "make_scene_instance"]


def make_scene_instance(
    *, scene_class: str, obs_mode: str = "privileged", **kwargs: Any
) -> gymnasium.Env[Any, Any]:
    """The scene ``scene_class`` (``"module:Class"``) with ``kwargs``, wrapped for visual modes.

    Raises:
        ValueError: For a keyword the scene does not take (listing those it does), visual
            keywords without a visual mode, and whatever the scene or
            :class:`~transmask_gym.observations.VisualConfig` reject.
    """
    module_name, _, class_name = scene_class.partition(":")
    cls = getattr(importlib.import_module(module_name), class_name)
    check_class_keywords(cls, kwargs)
    visual = {key: kwargs.pop(key) for key in VISUAL_KEYWORDS if key in kwargs}
    if obs_mode not in VISUAL_OBS_MODES:
        if visual:
            raise ValueError(
                f"{sorted(visual)} configure the visual state: use them with obs_mode in "
                f"{list(VISUAL_OBS_MODES)}, not obs_mode={obs_mode!r}."
            )
        env: gymnasium.Env[Any, Any] = cls(obs_mode=obs_mode, **kwargs)
        return env

    config = VisualConfig(mode=obs_mode, **visual)  # validate before the slow scene build
    scene = cls(obs_mode="privileged", **kwargs)
    try:
        return VisualObservation(scene, config)
    except Exception:
        scene.close()
        raise
