"""Which scene, with which keywords: the part every stage's config shares.

- :class:`SceneConfig`: scene id plus scene keywords (distractors, observation mode, extras).
- :func:`make_scene_env`: makes the scene for one split, with a clear error for unknown ids.
- :class:`StopOnSuccess`: ends an episode at the first step whose ``info["success"]`` is true.

Example:
    >>> config = SceneConfig(scene="TransMask/metaworld-pick-place-v0", distractors=2)
    >>> config.keywords("ood")
    {'split': 'ood', 'distractors': 2, 'obs_mode': 'privileged', 'lookalike': False}
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any

import gymnasium

from transmask_gym.scenes import make_scene

__all__ = ["DEFAULT_SCENE", "SceneConfig", "StopOnSuccess", "make_scene_env"]

DEFAULT_SCENE = "TransMask/metaworld-pick-place-v0"


@dataclass
class SceneConfig:
    """The scene and its keywords.

    Attributes:
        scene: Gymnasium id of a TransMask scene (see ``transmask_gym.scene_specs()``).
        distractors: Number of distractor objects in the scene.
        obs_mode: Observation mode of the scene: ``privileged`` (flat state with a layout),
            ``boxes`` or ``visual`` (the visual state; options such as ``image_size`` go in
            ``scene_kwargs``).
        lookalike: Distractors share the target's shape and colour.
        scene_kwargs: Extra scene keywords as a JSON object, e.g. ``{"table": "marble"}``.
    """

    scene: str = field(default=DEFAULT_SCENE, metadata={"help": "Gymnasium id of the scene."})
    distractors: int = field(default=4, metadata={"help": "Number of distractor objects."})
    obs_mode: str = field(
        default="privileged",
        metadata={
            "help": "Observation mode: privileged (flat state with a layout), boxes or visual "
            "(image options in scene_kwargs, e.g. '{\"image_size\": 84}')."
        },
    )
    lookalike: bool = field(
        default=False, metadata={"help": "Distractors share the target's shape and colour."}
    )
    scene_kwargs: dict[str, Any] = field(
        default_factory=dict,
        metadata={"help": 'Extra scene keywords as a JSON object, e.g. \'{"table": "marble"}\'.'},
    )

    def __post_init__(self) -> None:
        if isinstance(self.scene_kwargs, str):
            self.scene_kwargs = _parse_json_object(self.scene_kwargs, "scene_kwargs")
        reserved = {"split", "distractors", "obs_mode", "lookalike"} & set(self.scene_kwargs)
        if reserved:
            raise ValueError(
                f"scene_kwargs must not set {sorted(reserved)}: use the options of the same name."
            )

    def keywords(self, split: str) -> dict[str, Any]:
        """The ``gymnasium.make`` keywords of this scene for ``split``."""
        return {
            "split": split,
            "distractors": int(self.distractors),
            "obs_mode": self.obs_mode,
            "lookalike": bool(self.lookalike),
            **self.scene_kwargs,
        }


def _parse_json_object(text: str, name: str) -> dict[str, Any]:
    try:
        value = json.loads(text)
    except json.JSONDecodeError as error:
        raise ValueError(
            f'{name} must be a JSON object, e.g. \'{{"table": "marble"}}\': {error}'
        ) from error
    if not isinstance(value, dict):
        raise ValueError(f"{name} must be a JSON object, got {text!r}.")
    return value


class StopOnSuccess(gymnasium.Wrapper):
    """Ends an episode (``terminated=True``) at the first step with ``info["success"]``.

    Collection and evaluation both count an episode as a success when the task succeeds at any
    step; ending it there saves the remaining steps and treats every method alike.
    """

    def step(self, action: Any) -> tuple[Any, Any, bool, bool, dict[str, Any]]:
        """Steps the environment; sets ``terminated`` once the task has succeeded."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        if bool(info.get("success", False)):
            terminated = True
        return obs, reward, terminated, truncated, info


def make_scene_env(config: SceneConfig, split: str) -> gymnasium.Env:
    """Makes ``config``'s scene for ``split``, wrapped in :class:`StopOnSuccess`.

    Raises:
        ValueError: For an unknown scene id (the message lists the known ones) or bad keywords.
    """
    return StopOnSuccess(make_scene(config.scene, **config.keywords(split)))
