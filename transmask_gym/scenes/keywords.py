"""Which keywords a scene accepts: the scene constructors are the schema.

- :func:`scene_keywords`: every keyword ``gymnasium.make(scene_id, ...)`` accepts for a scene.
- :func:`check_scene_keywords`: raises a ``ValueError`` naming the first keyword a scene does not
  take and listing the ones it does; the values that need no simulator to check (``obs_mode``,
  ``distractors``) are checked too.

A scene accepts its class's constructor keywords (less the ones its id fixes, such as the task),
the split options of :func:`~transmask_gym.scenes.options.resolve_scene_options`, the visual
state's keywords (:data:`~transmask_gym.scenes.factory.VISUAL_KEYWORDS`) and gymnasium's
``max_episode_steps``. Every config that carries scene keywords (the experiment config of
``train`` and of a sweep cell, a sweep file's ``scene_kwargs``) is checked here, so a keyword
is accepted or refused in the same way everywhere.

Example:
    >>> "distractor_range" in scene_keywords("TransMask/metaworld-pick-place-v0")
    True
    >>> check_scene_keywords("TransMask/metaworld-pick-place-v0", {"hard_reset": True})
    ... # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: unknown scene keyword 'hard_reset' for TransMask/metaworld-pick-place-v0; ...
"""

from __future__ import annotations

import functools
import importlib
import inspect
from collections.abc import Mapping
from typing import Any

from transmask_gym.scenes.factory import VISUAL_KEYWORDS
from transmask_gym.scenes.options import check_distractors, check_obs_mode, resolve_scene_options
from transmask_gym.scenes.registry import scene_specs

__all__ = ["check_scene_keywords", "scene_keywords"]

_KEYWORD_KINDS = (inspect.Parameter.KEYWORD_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)


def _shared_keywords() -> frozenset[str]:
    """The keywords every scene takes: the split options, the visual ones and the time limit."""
    params = inspect.signature(resolve_scene_options).parameters.values()
    shared = {p.name for p in params if p.kind is inspect.Parameter.KEYWORD_ONLY}
    return frozenset({*shared, *VISUAL_KEYWORDS, "max_episode_steps"})


@functools.cache
def scene_keywords(scene: str) -> tuple[str, ...]:
    """Every keyword ``gymnasium.make(scene, ...)`` accepts, sorted.

    Args:
        scene: A TransMask scene id (see :func:`~transmask_gym.scenes.scene_specs`).

    Returns:
        The keyword names (``split``, ``distractors``, ``obs_mode``, ``table``, ...).

    Raises:
        ValueError: For an unknown scene id; the message lists the known ones.
    """
    specs = scene_specs()
    if scene not in specs:
        raise ValueError(f"Unknown scene {scene!r}; known scenes: {sorted(specs)}.")
    spec = specs[scene]
    # The factory's entry point builds ``kwargs["scene_class"]``; its constructor is the schema.
    module, _, name = str(spec.kwargs.get("scene_class", spec.entry_point)).partition(":")
    init = getattr(importlib.import_module(module), name).__init__
    own = {
        p.name
        for p in inspect.signature(init).parameters.values()
        if p.kind in _KEYWORD_KINDS and p.name != "self" and p.name not in spec.kwargs
    }
    return tuple(sorted(own | _shared_keywords()))


def check_scene_keywords(scene: str, keywords: Mapping[str, Any]) -> None:
    """Checks that ``scene`` accepts every keyword, and the values of ``obs_mode``, ``distractors``.

    Args:
        scene: A TransMask scene id.
        keywords: Scene keywords, as ``gymnasium.make`` would get them.

    Raises:
        ValueError: For an unknown scene id, ``unknown scene keyword 'x' for <scene>; allowed:
            [...]``, an unknown observation mode or a distractor count out of range.
        TypeError: For a distractor count that is not an int.
    """
    allowed = scene_keywords(scene)
    for keyword in keywords:
        if keyword not in allowed:
            raise ValueError(
                f"unknown scene keyword {keyword!r} for {scene}; allowed: {list(allowed)}."
            )
    if "obs_mode" in keywords:
        check_obs_mode(keywords["obs_mode"])
    if "distractors" in keywords:
        check_distractors(keywords["distractors"])
