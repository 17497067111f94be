"""The sweep file: a YAML grid and its shared settings, validated into frozen dataclasses.

- :class:`SweepSpecError`: a bad sweep file; the message names the key path and what is allowed.
- :class:`GridSpec`: the axes of the grid (scenes x states x methods x heads x demo counts x
  seeds; ``states`` is optional).
- :class:`SettingsSpec`: what every cell shares (epochs, rollouts, splits, scene keywords, ...).
- :class:`RLSpec` / :class:`WarmStartRef`: the optional ``rl`` section (RL cells: method x
  algorithm x seed on the grid's scenes, optionally warm-started from a BC cell).
- :class:`SweepSpec`: a whole sweep file.
- :func:`parse_sweep`: a mapping (parsed YAML) -> :class:`SweepSpec`.
- :func:`load_sweep`: a YAML file -> :class:`SweepSpec`, with ``--set key.path=value`` overrides.
- :func:`apply_overrides`: applies ``key.path=value`` strings to a parsed mapping.

A sweep file looks like this (every key of ``settings`` but ``epochs`` and ``n_rollouts`` may be
left out)::

    name: tiny
    grid:
      scenes: [TransMask/metaworld-pick-place-v0]
      methods: [bc, transmask]
      heads: [mlp]
      n_demos: [2]
      seeds: [0]
      states: [privileged, boxes]   # optional: observation modes; else scene_kwargs.obs_mode
    settings:
      epochs: 1
      n_rollouts: 2
      splits: [id, ood]
      scene_kwargs: {distractors: 4, obs_mode: privileged}
      scene_overrides:
        TransMask/robosuite-lift-v0: {distractors: 2}
      experiment: {}          # further ExperimentConfig fields, e.g. batch_size
      method_kwargs:          # per method of the grid, its options (see `train --help`)
        transmask: {}
    rl:                       # optional: RL cells on the same scenes, splits and rollouts
      algorithms: [sac]
      seeds: [0]
      methods:                # name -> RLConfig fields of this method
        flatten: {extractor: flatten}
        transmask: {extractor: transmask}
        transmask-bc: {extractor: transmask, mask: frozen, warm_start: {method: transmask}}
      settings: {total_steps: 8000, eval_every: 2000}   # RLConfig fields every RL cell shares
      evaluation: {n_envs: 2}                           # EvalConfig fields (eval_seed, n_envs)

A ``warm_start`` is a BC run directory (a string) or a BC cell of this sweep: ``{method: M}``
plus, where the grid has several, ``head``, ``n_demos`` and ``seed`` (default: the RL cell's own
seed); the cell of the same scene and state is meant.

Names are checked against the real registries (scenes, methods, heads), so a typo fails before
anything runs.

Example:
    >>> spec = parse_sweep({
    ...     "grid": {"scenes": ["TransMask/metaworld-pick-place-v0"], "methods": ["bc"],
    ...              "heads": ["mlp"], "n_demos": [2], "seeds": [0, 1]},
    ...     "settings": {"epochs": 1, "n_rollouts": 2}})
    >>> spec.grid.seeds, spec.settings.splits
    ((0, 1), ('id', 'ood'))
    >>> parse_sweep({"grid": {}, "settings": {}, "extra": 1})  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    transmask_gym.sweep.spec.SweepSpecError: <sweep>: unknown key 'extra'; allowed keys: [...].
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, TypeVar

import yaml

__all__ = [
    "GridSpec",
    "RLSpec",
    "SettingsSpec",
    "SweepSpec",
    "SweepSpecError",
    "WarmStartRef",
    "apply_overrides",
    "load_sweep",
    "parse_sweep",
]

_T = TypeVar("_T")

# Keywords a sweep may pass to a scene; ``split`` is set by the runner per evaluation split.
_RESERVED_SCENE_KWARGS = ("split",)


class SweepSpecError(ValueError):
    """A sweep file that does not validate; the message starts with the bad key's path."""


@dataclass(frozen=True)
class GridSpec:
    """The axes of the grid; every combination is one cell.

    Attributes:
        scenes: Gymnasium ids of TransMask scenes.
        methods: Method names of the methods registry (``"bc"``, ``"transmask"``, ...).
        heads: Policy head names (``"mlp"``, ...).
        n_demos: Numbers of training demonstrations.
        seeds: Random seeds (one per repetition).
        states: Observation modes (``privileged``, ``boxes``, ``visual``, ...) as an axis; empty:
            the one of ``settings.scene_kwargs`` (``obs_mode``, default ``privileged``).
    """

    scenes: tuple[str, ...]
    methods: tuple[str, ...]
    heads: tuple[str, ...]
    n_demos: tuple[int, ...]
    seeds: tuple[int, ...]
    states: tuple[str, ...] = ()


@dataclass(frozen=True)
class SettingsSpec:
    """What every cell of the sweep shares.

    Attributes:
        epochs: Training epochs per cell.
        n_rollouts: Evaluation rollouts per split.
        splits: Evaluation splits, e.g. ``("id", "ood")``.
        scene_kwargs: Scene keywords for every scene (``distractors``, ``obs_mode``, ...).
        scene_overrides: Per scene id, keywords that replace those of ``scene_kwargs``.
        experiment: Further :class:`~transmask_gym.training.experiment.ExperimentConfig` fields
            shared by every cell (e.g. a batch size or a cache directory).
        method_kwargs: Per method of the grid, its options (``ExperimentConfig.method_kwargs``
            of that method's cells; a method left out gets its defaults).
    """

    epochs: int
    n_rollouts: int
    splits: tuple[str, ...] = ("id", "ood")
    scene_kwargs: Mapping[str, Any] = field(default_factory=dict)
    scene_overrides: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    experiment: Mapping[str, Any] = field(default_factory=dict)
    method_kwargs: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)

    def kwargs_for(self, scene: str) -> dict[str, Any]:
        """The scene keywords of one scene: the shared ones updated by its override."""
        return {**self.scene_kwargs, **self.scene_overrides.get(scene, {})}


@dataclass(frozen=True)
class WarmStartRef:
    """A BC cell of the same sweep (same scene and state) whose mask an RL method starts from.

    Attributes:
        method: The BC cell's method (a masked one).
        head: Its head.
        n_demos: Its demo count.
        seed: Its seed; ``None``: the RL cell's own seed.
    """

    method: str
    head: str
    n_demos: int
    seed: int | None = None


@dataclass(frozen=True)
class RLSpec:
    """The ``rl`` section: RL cells, one per scene x state x method x algorithm x seed.

    Attributes:
        algorithms: SB3 algorithm names (``sac``, ``td3``, ``ppo``).
        seeds: RL seeds.
        methods: Method name to its :class:`~transmask_gym.rl.RLConfig` fields (``extractor``,
            ``mask``, ...; without ``warm_start``).
        warm_starts: Method name to its warm start: a :class:`WarmStartRef` or a run directory.
        settings: :class:`~transmask_gym.rl.RLConfig` fields every RL cell shares.
        evaluation: :class:`~transmask_gym.training.EvalConfig` fields (``eval_seed``,
            ``n_envs``, ``vec_env``); rollouts and splits are the sweep's.
    """

    algorithms: tuple[str, ...]
    seeds: tuple[int, ...]
    methods: Mapping[str, Mapping[str, Any]]
    warm_starts: Mapping[str, WarmStartRef | str] = field(default_factory=dict)
    settings: Mapping[str, Any] = field(default_factory=dict)
    evaluation: Mapping[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """The ``rl`` section as :func:`parse_sweep` reads it."""
        methods = {}
        for name, fields in self.methods.items():
            methods[name] = dict(fields)
            warm = self.warm_starts.get(name)
            if isinstance(warm, WarmStartRef):
                methods[name]["warm_start"] = {
                    k: v for k, v in asdict(warm).items() if v is not None
                }
            elif warm is not None:
                methods[name]["warm_start"] = warm
        return {
            "algorithms": list(self.algorithms),
            "seeds": list(self.seeds),
            "methods": methods,
            "settings": dict(self.settings),
            "evaluation": dict(self.evaluation),
        }


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep file.

    Attributes:
        name: A short name for the sweep (used in report titles).
        grid: The axes of the grid.
        settings: What every cell shares.
        rl: The RL cells, if the file has an ``rl`` section.
        version: The sweep's declared benchmark version (``version:``, default 1): raise it when
            a change alters what the sweep's cells measure; their stored records then read as
            stale (see :mod:`~transmask_gym.sweep.store`).
    """

    name: str
    grid: GridSpec
    settings: SettingsSpec
    rl: RLSpec | None = None
    version: int = 1

    def to_dict(self) -> dict[str, Any]:
        """A YAML/JSON-ready mapping that :func:`parse_sweep` reads back into an equal spec."""

        def plain(value: Any) -> Any:
            if isinstance(value, Mapping):
                return {str(k): plain(v) for k, v in value.items()}
            if isinstance(value, (list, tuple)):
                return [plain(v) for v in value]
            return value

        grid = plain(asdict(self.grid))
        if not grid["states"]:
            del grid["states"]  # an optional axis: an empty list would not parse back
        data = {
            "name": self.name,
            "grid": grid,
            "settings": plain(asdict(self.settings)),
        }
        if self.rl is not None:
            data["rl"] = plain(self.rl.to_dict())
        if self.version != 1:
            data["version"] = self.version
        return data


# --------------------------------------------------------------------------- registries


def _known_scenes() -> list[str]:
    from transmask_gym.scenes import scene_specs

    return sorted(scene_specs())


def _known_methods() -> list[str]:
    from transmask_gym.training.methods import METHODS

    return list(METHODS)


def _known_splits() -> list[str]:
    from transmask_gym.scenes.options import FACTOR_SPLITS

    return list(FACTOR_SPLITS)


def _known_heads() -> list[str]:
    from transmask_gym.policies import HEADS

    return sorted(HEADS)


@functools.cache
def _constructor_keywords(scene: str) -> frozenset[str]:
    """The keywords a scene's class takes (its ``__init__``), less the ones its id fixes."""
    import importlib

    from transmask_gym.scenes import scene_specs

    spec = scene_specs()[scene]
    # The factory's entry point builds ``kwargs["scene_class"]``; its constructor is the schema.
    module, _, name = str(spec.kwargs.get("scene_class", spec.entry_point)).partition(":")
    init = getattr(importlib.import_module(module), name).__init__
    kinds = (inspect.Parameter.KEYWORD_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)
    return frozenset(
        p.name
        for p in inspect.signature(init).parameters.values()
        if p.kind in kinds and p.name != "self" and p.name not in spec.kwargs
    )


def _allowed_scene_kwargs(scenes: Sequence[str] = ()) -> list[str]:
    """Scene keywords every scene of ``scenes`` accepts: its constructor's, plus the shared ones.

    The shared ones are :func:`~transmask_gym.scenes.options.resolve_scene_options`' keywords,
    the visual states' keywords and ``max_episode_steps`` (gymnasium's time limit). The scene
    classes are the schema, so whatever ``gymnasium.make`` accepts for a scene is accepted here.
    """
    from transmask_gym.scenes.factory import VISUAL_KEYWORDS
    from transmask_gym.scenes.options import resolve_scene_options

    params = inspect.signature(resolve_scene_options).parameters.values()
    shared = {p.name for p in params if p.kind is inspect.Parameter.KEYWORD_ONLY}
    shared |= {*VISUAL_KEYWORDS, "max_episode_steps"}
    own = [_constructor_keywords(scene) for scene in scenes]
    common = frozenset.intersection(*own) if own else frozenset()
    return sorted((shared | common) - set(_RESERVED_SCENE_KWARGS))


def _known_states() -> list[str]:
    from transmask_gym.scenes.options import OBS_MODES

    return list(OBS_MODES)


def _known_algorithms() -> list[str]:
    from transmask_gym.rl.algorithms import ALGORITHMS

    return sorted(ALGORITHMS)


def _rl_fields() -> list[str]:
    from transmask_gym.rl.config import RLConfig

    return sorted(f.name for f in dataclasses.fields(RLConfig))


def _experiment_fields() -> list[str]:
    from transmask_gym.training.experiment import ExperimentConfig

    return sorted(f.name for f in dataclasses.fields(ExperimentConfig))


# --------------------------------------------------------------------------- checkers


def _type_name(value: Any) -> str:
    return type(value).__name__


def _check_keys(data: Any, path: str, required: Iterable[str], optional: Iterable[str]) -> None:
    if not isinstance(data, Mapping):
        raise SweepSpecError(f"{path}: expected a mapping, actual type: {_type_name(data)}.")
    allowed = sorted({*required, *optional})
    for key in data:
        if key not in allowed:
            raise SweepSpecError(f"{path}: unknown key {key!r}; allowed keys: {allowed}.")
    for key in required:
        if key not in data:
            raise SweepSpecError(f"{path}: missing key {key!r}; required keys: {sorted(required)}.")


def _int(value: Any, path: str, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise SweepSpecError(f"{path}: expected an int, actual type: {_type_name(value)}.")
    if value < minimum:
        raise SweepSpecError(f"{path}: must be >= {minimum}, got {value}.")
    return value


def _str(value: Any, path: str) -> str:
    if not isinstance(value, str) or not value:
        raise SweepSpecError(
            f"{path}: expected a non-empty string, actual value: {value!r} ({_type_name(value)})."
        )
    return value


def _list(
    value: Any, path: str, item: Callable[[Any, str], _T], *, unique: bool = True
) -> tuple[_T, ...]:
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


def _name_in(known: Callable[[], list[str]], what: str) -> Callable[[Any, str], str]:
    def check(value: Any, path: str) -> str:
        name = _str(value, path)
        names = known()
        if name not in names:
            raise SweepSpecError(f"{path}: unknown {what} {name!r}; known: {names}.")
        return name

    return check


def _scene_kwargs(value: Any, path: str, scenes: Sequence[str]) -> dict[str, Any]:
    from transmask_gym.scenes.options import OBS_MODES

    allowed = _allowed_scene_kwargs(scenes)
    _check_keys(value, path, (), allowed)
    kwargs = dict(value)
    if "obs_mode" in kwargs and kwargs["obs_mode"] not in OBS_MODES:
        raise SweepSpecError(
            f"{path}.obs_mode: unknown observation mode {kwargs['obs_mode']!r}; "
            f"known: {list(OBS_MODES)}."
        )
    if "distractors" in kwargs:
        _int(kwargs["distractors"], f"{path}.distractors", 0)
    return kwargs


def _parse_grid(data: Any, path: str) -> GridSpec:
    _check_keys(data, path, ("scenes", "methods", "heads", "n_demos", "seeds"), ("states",))
    states: tuple[str, ...] = ()
    if "states" in data:
        states = _list(data["states"], f"{path}.states", _name_in(_known_states, "state"))
    return GridSpec(
        scenes=_list(data["scenes"], f"{path}.scenes", _name_in(_known_scenes, "scene")),
        methods=_list(data["methods"], f"{path}.methods", _name_in(_known_methods, "method")),
        heads=_list(data["heads"], f"{path}.heads", _name_in(_known_heads, "head")),
        n_demos=_list(data["n_demos"], f"{path}.n_demos", lambda v, p: _int(v, p, 1)),
        seeds=_list(data["seeds"], f"{path}.seeds", lambda v, p: _int(v, p, 0)),
        states=states,
    )


def _parse_settings(
    data: Any, path: str, scenes: Sequence[str], methods: Sequence[str] = ()
) -> SettingsSpec:
    optional = ("splits", "scene_kwargs", "scene_overrides", "experiment", "method_kwargs")
    _check_keys(data, path, ("epochs", "n_rollouts"), optional)
    splits: tuple[str, ...] = ("id", "ood")
    if "splits" in data:
        splits = _list(data["splits"], f"{path}.splits", _name_in(_known_splits, "split"))
    scene_kwargs = _scene_kwargs(data.get("scene_kwargs", {}), f"{path}.scene_kwargs", scenes)
    overrides_data = data.get("scene_overrides", {})
    _check_keys(overrides_data, f"{path}.scene_overrides", (), scenes)
    overrides = {
        scene: _scene_kwargs(kwargs, f"{path}.scene_overrides.{scene}", (scene,))
        for scene, kwargs in overrides_data.items()
    }
    experiment_data = data.get("experiment", {})
    if experiment_data:
        from transmask_gym.data.scene_config import SceneConfig

        # Set by the grid, the settings above, or (scene fields) through ``scene_kwargs``.
        reserved = {f.name for f in dataclasses.fields(SceneConfig)}
        reserved |= {"method", "head", "n_demos", "seed", "epochs", "n_rollouts", "splits"}
        reserved |= {"method_kwargs"}
        for key in experiment_data if isinstance(experiment_data, Mapping) else ():
            if key in reserved:
                where = (
                    "settings.method_kwargs.<method>"
                    if key == "method_kwargs"
                    else ("the grid, the settings or scene_kwargs")
                )
                raise SweepSpecError(f"{path}.experiment.{key}: set by {where}, not here.")
        allowed = [name for name in _experiment_fields() if name not in reserved]
        _check_keys(experiment_data, f"{path}.experiment", (), allowed)
    return SettingsSpec(
        epochs=_int(data["epochs"], f"{path}.epochs", 0),
        n_rollouts=_int(data["n_rollouts"], f"{path}.n_rollouts", 1),
        splits=splits,
        scene_kwargs=scene_kwargs,
        scene_overrides=overrides,
        experiment=dict(experiment_data),
        method_kwargs=_method_kwargs(
            data.get("method_kwargs", {}), f"{path}.method_kwargs", methods
        ),
    )


def _method_kwargs(data: Any, path: str, methods: Sequence[str]) -> dict[str, dict[str, Any]]:
    """``settings.method_kwargs``: per method, a mapping of its options.

    Keys must be methods of the registry (a typo fails); options of a method that the grid does
    not run are kept but unused, so narrowing ``grid.methods`` (e.g. with ``--set``) keeps the
    file valid.
    """
    from transmask_gym.training.methods import METHODS

    _check_keys(data, path, (), sorted(set(METHODS) | set(methods)))
    out = {}
    for method, options in data.items():
        if not isinstance(options, Mapping):
            raise SweepSpecError(
                f"{path}.{method}: expected a mapping of options, actual type: "
                f"{_type_name(options)}."
            )
        out[str(method)] = dict(options)
    return out


# Set by the RL cell itself (grid, seeds, the warm-start reference), never by the file.
_RL_RESERVED = ("algorithm", "rl_seed", "warm_start")
_RL_EVAL_FIELDS = ("eval_seed", "n_envs", "vec_env")


def _unique_rl_value(values: Sequence[Any], key: str, path: str) -> Any:
    if len(values) > 1:
        raise SweepSpecError(
            f"{path}.{key}: the grid has several ({list(values)}); say which BC cell to start from."
        )
    return values[0]


def _parse_warm_start(value: Any, path: str, grid: GridSpec, seeds: Sequence[int]) -> Any:
    """A run directory (string) or a :class:`WarmStartRef` to a masked BC cell of the grid."""
    if isinstance(value, str):
        return _str(value, path)
    _check_keys(value, path, ("method",), ("head", "n_demos", "seed"))
    from transmask_gym.training.methods import get_method

    method = _name_in(lambda: list(grid.methods), "BC method of grid.methods")(
        value["method"], f"{path}.method"
    )
    if not get_method(method).masked:
        raise SweepSpecError(
            f"{path}.method: {method!r} has no mask to start from; name a TransMask method."
        )
    head = value["head"] if "head" in value else _unique_rl_value(grid.heads, "head", path)
    _name_in(lambda: list(grid.heads), "head of grid.heads")(head, f"{path}.head")
    n_demos = (
        value["n_demos"] if "n_demos" in value else _unique_rl_value(grid.n_demos, "n_demos", path)
    )
    if n_demos not in grid.n_demos:
        raise SweepSpecError(f"{path}.n_demos: {n_demos!r} is not in grid.n_demos {grid.n_demos}.")
    seed = value.get("seed")
    if seed is None:
        missing = [s for s in seeds if s not in grid.seeds]
        if missing:
            raise SweepSpecError(
                f"{path}: RL seeds {missing} have no BC cell of the same seed (grid.seeds "
                f"{list(grid.seeds)}); set {path}.seed to the BC seed to start from."
            )
    elif _int(seed, f"{path}.seed", 0) not in grid.seeds:
        raise SweepSpecError(f"{path}.seed: {seed} is not in grid.seeds {list(grid.seeds)}.")
    return WarmStartRef(method=method, head=str(head), n_demos=int(n_demos), seed=seed)


def _rl_fields_of(value: Any, path: str) -> dict[str, Any]:
    allowed = [name for name in _rl_fields() if name not in _RL_RESERVED]
    for key in value if isinstance(value, Mapping) else ():
        if key in _RL_RESERVED:
            raise SweepSpecError(
                f"{path}.{key}: set by the rl section (algorithms, seeds, a method's warm_start), "
                "not here."
            )
    _check_keys(value, path, (), allowed)
    return dict(value)


def _parse_rl(data: Any, path: str, grid: GridSpec) -> RLSpec:
    import re

    _check_keys(data, path, ("algorithms", "seeds", "methods"), ("settings", "evaluation"))
    algorithms = _list(
        data["algorithms"], f"{path}.algorithms", _name_in(_known_algorithms, "algorithm")
    )
    seeds = _list(data["seeds"], f"{path}.seeds", lambda v, p: _int(v, p, 0))
    methods_data = data["methods"]
    if not isinstance(methods_data, Mapping) or not methods_data:
        raise SweepSpecError(
            f"{path}.methods: expected a non-empty mapping of method name to RLConfig fields, "
            "e.g. {flatten: {extractor: flatten}}."
        )
    methods: dict[str, dict[str, Any]] = {}
    warm_starts: dict[str, WarmStartRef | str] = {}
    for name, fields in methods_data.items():
        where = f"{path}.methods.{name}"
        if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.-]*", name):
            raise SweepSpecError(
                f"{where}: a method name must be letters, digits, '_', '.' or '-' (it names the "
                "cell's directory)."
            )
        fields = dict(fields or {})
        if "warm_start" in fields:
            warm_starts[name] = _parse_warm_start(
                fields.pop("warm_start"), f"{where}.warm_start", grid, seeds
            )
        methods[name] = _rl_fields_of(fields, where)
    settings = _rl_fields_of(data.get("settings", {}), f"{path}.settings")
    evaluation = data.get("evaluation", {})
    _check_keys(evaluation, f"{path}.evaluation", (), _RL_EVAL_FIELDS)
    return RLSpec(
        algorithms=algorithms,
        seeds=seeds,
        methods=methods,
        warm_starts=warm_starts,
        settings=settings,
        evaluation=dict(evaluation),
    )


def parse_sweep(data: Any, source: str = "<sweep>") -> SweepSpec:
    """Validates a parsed sweep file.

    Args:
        data: The mapping read from YAML.
        source: Where the data came from (the file name), used as the root of key paths.

    Returns:
        The validated spec.

    Raises:
        SweepSpecError: With the path of the first bad key (``grid.methods[1]: unknown method
            'vae'; known: [...]``) and what is allowed there.
    """
    _check_keys(data, source, ("grid", "settings"), ("name", "rl", "version"))
    grid = _parse_grid(data["grid"], "grid")
    settings = _parse_settings(data["settings"], "settings", grid.scenes, grid.methods)
    rl = _parse_rl(data["rl"], "rl", grid) if data.get("rl") is not None else None
    if grid.states:
        clashes = ["settings.scene_kwargs"] if "obs_mode" in settings.scene_kwargs else []
        clashes += [
            f"settings.scene_overrides.{scene}"
            for scene, kwargs in settings.scene_overrides.items()
            if "obs_mode" in kwargs
        ]
        if clashes:
            raise SweepSpecError(
                f"{clashes[0]}.obs_mode: grid.states sets the observation mode of every cell; "
                "remove obs_mode here or drop grid.states."
            )
    name = _str(data.get("name", Path(source).stem if source != "<sweep>" else "sweep"), "name")
    version = data.get("version", 1)
    if isinstance(version, bool) or not isinstance(version, int) or version < 1:
        raise SweepSpecError(f"version: expected an integer >= 1, got {version!r}.")
    spec = SweepSpec(name=name, grid=grid, settings=settings, rl=rl, version=version)
    _check_configs(spec)
    return spec


def _check_configs(spec: SweepSpec) -> None:
    """Builds one experiment config per scene and method: bad settings fail before any run."""
    from transmask_gym.sweep.cells import expand_cells

    checked: set[tuple[str, str]] = set()
    for cell in expand_cells(spec):
        if (cell.scene, cell.method) in checked:
            continue
        checked.add((cell.scene, cell.method))
        try:
            cell.experiment_config()
        except (TypeError, ValueError) as error:
            raise SweepSpecError(
                f"settings (for {cell.scene}, method {cell.method}): {error}"
            ) from error
    if spec.rl is None:
        return
    from transmask_gym.sweep.rl_cells import expand_rl_cells

    seen: set[str] = set()
    for rl_cell in expand_rl_cells(spec):
        if rl_cell.method in seen:
            continue
        seen.add(rl_cell.method)
        try:
            rl_cell.rl_config(warm_start="<checked>" if rl_cell.warm_start else None)
            rl_cell.eval_config()
        except (TypeError, ValueError) as error:
            raise SweepSpecError(f"rl.methods.{rl_cell.method}: {error}") from error


def apply_overrides(data: Mapping[str, Any], overrides: Sequence[str]) -> dict[str, Any]:
    """Applies ``key.path=value`` overrides (values parsed as YAML) to a sweep mapping.

    Args:
        data: The parsed sweep file (not modified).
        overrides: Strings such as ``"grid.seeds=[0]"`` or ``"settings.epochs=20"``.

    Returns:
        A new mapping with the overrides applied.

    Raises:
        SweepSpecError: For an override without ``=`` or whose path crosses a non-mapping.

    Example:
        >>> apply_overrides({"settings": {"epochs": 500}}, ["settings.epochs=20"])
        {'settings': {'epochs': 20}}
    """
    import copy

    result: dict[str, Any] = copy.deepcopy(dict(data))
    for override in overrides:
        key, sep, raw = override.partition("=")
        if not sep or not key:
            raise SweepSpecError(
                f"override {override!r}: expected KEY.PATH=VALUE, e.g. settings.epochs=20."
            )
        try:
            value = yaml.safe_load(raw)
        except yaml.YAMLError as error:
            raise SweepSpecError(
                f"override {override!r}: the value is not valid YAML: {error}"
            ) from error
        parts = key.split(".")
        node: Any = result
        for depth, part in enumerate(parts[:-1]):
            child = node.setdefault(part, {})
            if not isinstance(child, dict):
                where = ".".join(parts[: depth + 1])
                raise SweepSpecError(f"override {override!r}: {where} is not a mapping.")
            node = child
        node[parts[-1]] = value
    return result


def load_sweep(path: str | Path, overrides: Sequence[str] = ()) -> SweepSpec:
    """Reads and validates a YAML sweep file.

    Args:
        path: The YAML file.
        overrides: ``key.path=value`` strings applied before validation (see
            :func:`apply_overrides`), e.g. to run a paper sweep at a smaller size.

    Returns:
        The validated spec.

    Raises:
        SweepSpecError: When the file is missing, is not valid YAML, or does not validate.
    """
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as error:
        raise SweepSpecError(f"{path}: cannot read the sweep file: {error}") from error
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as error:
        raise SweepSpecError(f"{path}: not valid YAML: {error}") from error
    if overrides:
        if not isinstance(data, Mapping):
            raise SweepSpecError(f"{path}: expected a mapping, actual type: {_type_name(data)}.")
        data = apply_overrides(data, overrides)
    try:
        return parse_sweep(data, source=str(path))
    except SweepSpecError as error:
        if str(error).startswith(str(path)):
            raise
        raise SweepSpecError(f"{path}: {error}") from None
