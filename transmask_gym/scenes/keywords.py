"""Which keywords a scene accepts: the scene constructors are the schema.

- :func:`scene_keywords`: every keyword ``gymnasium.make(scene_id, ...)`` accepts for a scene.
- :func:`check_scene_keywords`: raises a ``ValueError`` naming the first keyword a scene does not
  take and listing the ones it does; the values that need no simulator to check (``obs_mode``,
  ``distractors``) are checked too.
- :func:`check_class_keywords`: the same check by scene class, made by the scenes' gymnasium
  entry point (:func:`~transmask_gym.scenes.factory.make_scene_instance`) before it builds one.
- :data:`VISUAL_KEYWORDS`: the keywords that configure the visual state.

A scene accepts its class's constructor keywords (less the ones its id fixes, such as the task),
the visual state's keywords and gymnasium's ``max_episode_steps``. Every config that carries
scene keywords (the experiment config of a sweep cell, a sweep file's ``scene_kwargs``) is checked
here before anything runs, and every scene built is checked again by its entry point, so a keyword
is accepted or refused in the same way everywhere, with a ``ValueError`` (never the constructor's
``TypeError``).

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
from collections.abc import Iterable, Mapping
from typing import Any

from transmask_gym.scenes.options import check_distractors, check_obs_mode
from transmask_gym.scenes.registry import scene_specs

__all__ = [
    "VISUAL_KEYWORDS",
    "check_class_keywords",
    "check_scene_keywords",
    "constructor_keywords",
    "scene_keywords",
]

VISUAL_KEYWORDS = (
    "image_size",
    "image_dim",
    "image_weights",
    "box_source",
    "feature_seed",
    "env_camera",
    "ego_camera",
    "shadows",
    "reflections",
    "antialias",
    "device",
    "encoder_threads",
)
"""Scene keywords that only the visual modes take (fields of ``VisualConfig``)."""

_KEYWORD_KINDS = (inspect.Parameter.KEYWORD_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)


@functools.cache
def constructor_keywords(scene_class: type) -> frozenset[str]:
    """The keyword parameters of a scene class's ``__init__`` (``self`` left out)."""
    params = inspect.signature(scene_class).parameters.values()
    return frozenset(p.name for p in params if p.kind in _KEYWORD_KINDS and p.name != "self")


def _allowed(scene_class: type, fixed: Iterable[str] = ()) -> set[str]:
    """The class's keywords less ``fixed``, plus the visual state's and ``obs_mode``."""
    own = constructor_keywords(scene_class) - set(fixed)
    return {*own, *VISUAL_KEYWORDS, "obs_mode"}


def _refuse_unknown(keywords: Mapping[str, Any], allowed: set[str], where: str) -> None:
    for keyword in keywords:
        if keyword not in allowed:
            raise ValueError(
                f"unknown scene keyword {keyword!r} for {where}; allowed: {sorted(allowed)}."
            )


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
    scene_class = getattr(importlib.import_module(module), name)
    return tuple(sorted(_allowed(scene_class, spec.kwargs) | {"max_episode_steps"}))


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
    _refuse_unknown(keywords, set(scene_keywords(scene)), scene)
    if "obs_mode" in keywords:
        check_obs_mode(keywords["obs_mode"])
    if "distractors" in keywords:
        check_distractors(keywords["distractors"])


def check_class_keywords(scene_class: type, keywords: Mapping[str, Any]) -> None:
    """Checks that ``scene_class`` (with the visual wrapper) takes every keyword of ``keywords``.

    Raises:
        ValueError: ``unknown scene keyword 'x' for <class>; allowed: [...]``.
    """
    _refuse_unknown(keywords, _allowed(scene_class), scene_class.__name__)
