"""How a sweep file's sections map onto the configs the CLI is generated from.

- :class:`SweepSpecError`: a bad sweep file; the message starts with the bad key's path.
- :func:`check_keys`, :func:`check_int`, :func:`check_str`, :func:`check_list`,
  :func:`name_in`: the checks of the file's structure (mapping keys, ints, names, lists).
- :func:`scene_keywords_of`: ``scene_kwargs`` -> scene keywords, checked against the scene
  constructors (:func:`~transmask_gym.scenes.keywords.check_scene_keywords`).
- :func:`experiment_fields_of`: ``settings.experiment`` -> further
  :class:`~transmask_gym.training.experiment.ExperimentConfig` fields.
- :func:`rl_fields_of` / :func:`eval_fields_of`: ``rl`` settings -> :class:`~transmask_gym.rl.RLConfig`
  / :class:`~transmask_gym.training.EvalConfig` fields.

A sweep file holds no schema of its own: the keys each section accepts are the fields of these
dataclasses (less the ones the grid or another key of the file sets), the scene keywords are
whatever the scene classes take, and the values are checked by building the configs (see
:func:`~transmask_gym.sweep.spec.parse_sweep`), so a sweep accepts and refuses exactly what
``transmask-gym train`` / ``rl`` do.

Example:
    >>> scene_keywords_of({"distractors": 2}, "settings.scene_kwargs",
    ...                   ["TransMask/metaworld-pick-place-v0"])
    {'distractors': 2}
    >>> experiment_fields_of({"epochs": 3}, "settings.experiment")
    Traceback (most recent call last):
    ...
    transmask_gym.sweep.schema.SweepSpecError: settings.experiment.epochs: set by settings.epochs, not here.
"""  # noqa: E501

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any, TypeVar

from transmask_gym.data.scene_config import SceneConfig
from transmask_gym.rl.config import RLConfig
from transmask_gym.scenes.keywords import check_scene_keywords
from transmask_gym.training.evaluate import EvalConfig
from transmask_gym.training.experiment import ExperimentConfig

__all__ = [
    "SweepSpecError",
    "check_int",
    "check_keys",
    "check_list",
    "check_str",
    "eval_fields_of",
    "experiment_fields_of",
    "name_in",
    "rl_fields_of",
    "scene_keywords_of",
]

_T = TypeVar("_T")

# ExperimentConfig fields that another key of the sweep file sets, and which key that is.
_EXPERIMENT_SET_BY = {
    "scene": "grid.scenes",
    "method": "grid.methods",
    "head": "grid.heads",
    "n_demos": "grid.n_demos",
    "seed": "grid.seeds",
    "epochs": "settings.epochs",
    "n_rollouts": "settings.n_rollouts",
    "splits": "settings.splits",
    "method_kwargs": "settings.method_kwargs.<method>",
    **{
        f.name: "settings.scene_kwargs"
        for f in dataclasses.fields(SceneConfig)
        if f.name != "scene"
    },
}
# Scene keywords set per cell by the runner, never by the file.
_SCENE_SET_BY = {"split": "settings.splits (each evaluation split in turn)"}
# RLConfig fields set by the rl section itself (its grid, seeds, a method's warm start).
_RL_SET_BY = {
    "algorithm": "rl.algorithms",
    "rl_seed": "rl.seeds",
    "warm_start": "a method's warm_start",
}
# EvalConfig fields the sweep's own settings set (the same rollouts and splits as the BC cells).
_EVAL_SET_BY = {
    "n_rollouts": "settings.n_rollouts",
    "splits": "settings.splits",
    "progress": "the sweep (off inside cells)",
}


class SweepSpecError(ValueError):
    """A sweep file that does not validate; the message starts with the bad key's path."""


def _type_name(value: Any) -> str:
    return type(value).__name__


def check_keys(data: Any, path: str, required: Iterable[str], optional: Iterable[str]) -> None:
    """Checks that ``data`` is a mapping with every key of ``required`` and no unknown key.

    Raises:
        SweepSpecError: ``<path>: unknown key 'x'; allowed keys: [...]`` (or a missing key, or
            not a mapping).
    """
    if not isinstance(data, Mapping):
        raise SweepSpecError(f"{path}: expected a mapping, actual type: {_type_name(data)}.")
    required = list(required)
    allowed = sorted({*required, *optional})
    for key in data:
        if key not in allowed:
            raise SweepSpecError(f"{path}: unknown key {key!r}; allowed keys: {allowed}.")
    for key in required:
        if key not in data:
            raise SweepSpecError(f"{path}: missing key {key!r}; required keys: {sorted(required)}.")


def check_int(value: Any, path: str, minimum: int) -> int:
    """``value`` when it is an int (not a bool) ``>= minimum``; else a :class:`SweepSpecError`."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise SweepSpecError(f"{path}: expected an int, actual type: {_type_name(value)}.")
    if value < minimum:
        raise SweepSpecError(f"{path}: must be >= {minimum}, got {value}.")
    return value


def check_str(value: Any, path: str) -> str:
    """``value`` when it is a non-empty string; else a :class:`SweepSpecError`."""
    if not isinstance(value, str) or not value:
        raise SweepSpecError(
            f"{path}: expected a non-empty string, actual value: {value!r} ({_type_name(value)})."
        )
    return value


def check_list(
    value: Any, path: str, item: Callable[[Any, str], _T], *, unique: bool = True
) -> tuple[_T, ...]:
    """A non-empty list whose items pass ``item(value, path)`` (each listed once), as a tuple."""
    if isinstance(value, (str, bytes)) or not isinstance(value, Sequence):
        raise SweepSpecError(f"{path}: expected a list, actual type: {_type_name(value)}.")
    if not value:
        raise SweepSpecError(f"{path}: must list at least one value.")
    items = tuple(item(v, f"{path}[{i}]") for i, v in enumerate(value))
    if unique:
        for i, v in enumerate(items):
            if v in items[:i]:
                raise SweepSpecError(f"{path}[{i}]: {v!r} is listed twice.")
    return items


def name_in(known: Callable[[], Sequence[str]], what: str) -> Callable[[Any, str], str]:
    """A check (for :func:`check_list`) that a value is one of the names ``known()`` lists."""

    def check(value: Any, path: str) -> str:
        name = check_str(value, path)
        names = list(known())
        if name not in names:
            raise SweepSpecError(f"{path}: unknown {what} {name!r}; known: {names}.")
        return name

    return check


def _refuse_set_elsewhere(data: Mapping[str, Any], path: str, set_by: Mapping[str, str]) -> None:
    for key in data:
        if key in set_by:
            raise SweepSpecError(f"{path}.{key}: set by {set_by[key]}, not here.")


def scene_keywords_of(value: Any, path: str, scenes: Sequence[str]) -> dict[str, Any]:
    """Scene keywords that every scene of ``scenes`` accepts (``settings.scene_kwargs``).

    Args:
        value: The mapping of the file.
        path: Its key path, for errors.
        scenes: The scenes the keywords go to.

    Returns:
        The keywords, as given.

    Raises:
        SweepSpecError: For a keyword a scene does not take (the message lists those it does),
            ``split``, an unknown ``obs_mode`` or a bad distractor count.
    """
    if not isinstance(value, Mapping):
        raise SweepSpecError(f"{path}: expected a mapping, actual type: {_type_name(value)}.")
    _refuse_set_elsewhere(value, path, _SCENE_SET_BY)
    for scene in scenes:
        try:
            check_scene_keywords(scene, value)
        except (TypeError, ValueError) as error:
            raise SweepSpecError(f"{path}: {error}") from error
    return dict(value)


def experiment_fields_of(value: Any, path: str) -> dict[str, Any]:
    """``settings.experiment``: :class:`ExperimentConfig` fields no other key of the file sets.

    Raises:
        SweepSpecError: For a field the grid or another setting sets (naming that key) or one
            that is no field (listing the allowed ones).
    """
    if isinstance(value, Mapping):
        _refuse_set_elsewhere(value, path, _EXPERIMENT_SET_BY)
    allowed = [f.name for f in dataclasses.fields(ExperimentConfig) if f.init]
    check_keys(value, path, (), [name for name in allowed if name not in _EXPERIMENT_SET_BY])
    return dict(value)


def rl_fields_of(value: Any, path: str) -> dict[str, Any]:
    """:class:`RLConfig` fields of an ``rl`` method or the ``rl.settings`` every RL cell shares.

    Raises:
        SweepSpecError: For a field the rl section sets itself or one that is no field.
    """
    if isinstance(value, Mapping):
        _refuse_set_elsewhere(value, path, _RL_SET_BY)
    allowed = [f.name for f in dataclasses.fields(RLConfig) if f.name not in _RL_SET_BY]
    check_keys(value, path, (), allowed)
    return dict(value)


def eval_fields_of(value: Any, path: str) -> dict[str, Any]:
    """``rl.evaluation``: :class:`EvalConfig` fields the sweep's settings do not set.

    Raises:
        SweepSpecError: For a key that is no such field (listing the allowed ones).
    """
    allowed = [f.name for f in dataclasses.fields(EvalConfig) if f.name not in _EVAL_SET_BY]
    check_keys(value, path, (), allowed)
    return dict(value)
