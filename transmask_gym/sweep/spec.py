"""The sweep file: a YAML grid of cells and its shared settings, and its expansion into cells.

- :class:`SweepSpecError`: a bad sweep file; the message names the key path and what is allowed
  (from :mod:`~transmask_gym.sweep.schema`, which maps the sections onto the CLI's configs).
- :class:`GridSpec`: the axes of the grid (scenes x states x methods x heads x demo counts x
  seeds; ``states`` is optional; :mod:`~transmask_gym.sweep.grid`).
- :class:`SettingsSpec`: what every cell shares (epochs, rollouts, splits, scene keywords, ...).
- :class:`RLSpec` / :class:`WarmStartRef`: the optional ``rl`` section (RL cells: method x
  algorithm x seed on the grid's scenes, optionally warm-started from a BC cell;
  :mod:`~transmask_gym.sweep.rl_spec`).
- :class:`SweepSpec`: a whole sweep file.
- :func:`parse_sweep`: a mapping (parsed YAML) -> :class:`SweepSpec`.
- :func:`load_sweep`: a YAML file -> :class:`SweepSpec`, with ``--set key.path=value`` overrides.
- :func:`apply_overrides`: applies ``key.path=value`` strings to a parsed mapping.
- :func:`expand_cells` / :func:`expand_rl_cells` / :func:`expand_all`: a spec -> its BC cells,
  its RL cells, or both (BC first), in a fixed order.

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
      method_overrides:       # per method, its own training budget (epochs, experiment fields)
        bc: {epochs: 100, lr: 0.001}
    rl:                       # optional: RL cells on the same scenes, splits and rollouts
      algorithms: [sac]
      seeds: [0]
      methods:                # name -> RLConfig fields of this method
        flatten: {extractor: flatten}
        transmask: {extractor: transmask}
        transmask-bc: {extractor: transmask, mask: frozen, warm_start: {method: transmask}}
      settings: {total_steps: 8000, eval_every: 2000}   # RLConfig fields every RL cell shares
      evaluation: {n_envs: 2}                           # EvalConfig fields (eval_seed, n_envs)

A ``warm_start`` is a BC run directory (a string) or a BC cell of this sweep (see
:mod:`~transmask_gym.sweep.rl_spec`). Names are checked against the real registries (scenes,
methods, heads), so a typo fails before anything runs. The settings hold no schema of their
own: ``scene_kwargs`` takes whatever the scenes' constructors take, ``experiment`` the fields of
:class:`~transmask_gym.training.experiment.ExperimentConfig`, ``method_kwargs`` each method's
options, ``rl`` the :class:`~transmask_gym.rl.RLConfig` and
:class:`~transmask_gym.training.EvalConfig` fields; every distinct cell's config is built once
while parsing, so a bad value fails with that config's own error.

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
    transmask_gym.sweep.schema.SweepSpecError: <sweep>: unknown key 'extra'; allowed keys: [...].
"""

from __future__ import annotations

import copy
import itertools
import json
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import yaml

from transmask_gym.scenes.keywords import VISUAL_KEYWORDS
from transmask_gym.scenes.options import FACTOR_SPLITS, VISUAL_OBS_MODES
from transmask_gym.sweep.cells import Cell, SweepCell
from transmask_gym.sweep.grid import GridSpec, parse_grid
from transmask_gym.sweep.rl_cells import RLCell
from transmask_gym.sweep.rl_spec import RLSpec, WarmStartRef, parse_rl
from transmask_gym.sweep.schema import (
    SweepSpecError,
    check_int,
    check_keys,
    check_list,
    check_str,
    experiment_fields_of,
    name_in,
    scene_keywords_of,
)
from transmask_gym.training.methods import METHODS

__all__ = [
    "GridSpec",
    "RLSpec",
    "SettingsSpec",
    "SweepSpec",
    "SweepSpecError",
    "WarmStartRef",
    "apply_overrides",
    "expand_all",
    "expand_cells",
    "expand_rl_cells",
    "load_sweep",
    "parse_sweep",
]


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
        method_overrides: Per method, ``epochs`` and ``experiment`` fields that replace the
            shared ones in that method's cells: the budget a method was given on the dev tasks
            (e.g. ``{"bc": {"lr": 1e-3, "epochs": 100}}``).
    """

    epochs: int
    n_rollouts: int
    splits: tuple[str, ...] = ("id", "ood")
    scene_kwargs: Mapping[str, Any] = field(default_factory=dict)
    scene_overrides: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    experiment: Mapping[str, Any] = field(default_factory=dict)
    method_kwargs: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    method_overrides: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)

    def kwargs_for(self, scene: str) -> dict[str, Any]:
        """The scene keywords of one scene: the shared ones updated by its override."""
        return {**self.scene_kwargs, **self.scene_overrides.get(scene, {})}

    def epochs_for(self, method: str) -> int:
        """The training epochs of one method's cells: its override's, else the shared ones."""
        return int(self.method_overrides.get(method, {}).get("epochs", self.epochs))

    def experiment_for(self, method: str) -> dict[str, Any]:
        """The ``experiment`` fields of one method's cells: the shared ones and its override's."""
        override = self.method_overrides.get(method, {})
        return {**self.experiment, **{k: v for k, v in override.items() if k != "epochs"}}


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
        settings = plain(asdict(self.settings))
        if not settings["method_overrides"]:
            del settings["method_overrides"]  # optional: stores written before it stay equal
        data = {"name": self.name, "grid": grid, "settings": settings}
        if self.rl is not None:
            data["rl"] = plain(self.rl.to_dict())
        if self.version != 1:
            data["version"] = self.version
        return data


# --------------------------------------------------------------------------- parsing


def _parse_settings(
    data: Any, path: str, scenes: Sequence[str], methods: Sequence[str] = ()
) -> SettingsSpec:
    optional = (
        "splits",
        "scene_kwargs",
        "scene_overrides",
        "experiment",
        "method_kwargs",
        "method_overrides",
    )
    check_keys(data, path, ("epochs", "n_rollouts"), optional)
    splits: tuple[str, ...] = ("id", "ood")
    if "splits" in data:
        splits = check_list(
            data["splits"], f"{path}.splits", name_in(lambda: FACTOR_SPLITS, "split")
        )
    scene_kwargs = scene_keywords_of(data.get("scene_kwargs", {}), f"{path}.scene_kwargs", scenes)
    overrides_data = data.get("scene_overrides", {})
    check_keys(overrides_data, f"{path}.scene_overrides", (), scenes)
    overrides = {
        scene: scene_keywords_of(kwargs, f"{path}.scene_overrides.{scene}", (scene,))
        for scene, kwargs in overrides_data.items()
    }
    return SettingsSpec(
        epochs=check_int(data["epochs"], f"{path}.epochs", 0),
        n_rollouts=check_int(data["n_rollouts"], f"{path}.n_rollouts", 1),
        splits=splits,
        scene_kwargs=scene_kwargs,
        scene_overrides=overrides,
        experiment=experiment_fields_of(data.get("experiment", {}), f"{path}.experiment"),
        method_kwargs=_method_kwargs(
            data.get("method_kwargs", {}), f"{path}.method_kwargs", methods
        ),
        method_overrides=_method_overrides(
            data.get("method_overrides", {}), f"{path}.method_overrides", methods
        ),
    )


def _method_overrides(data: Any, path: str, methods: Sequence[str]) -> dict[str, dict[str, Any]]:
    """``settings.method_overrides``: per method, ``epochs`` and ``experiment`` fields.

    Keys must be methods of the registry; like ``method_kwargs``, an override of a method the
    grid does not run is kept but unused.
    """
    out = {}
    for method, override in _per_method(data, path, methods, "epochs and experiment fields"):
        where = f"{path}.{method}"
        fields = {key: value for key, value in override.items() if key != "epochs"}
        out[method] = experiment_fields_of(fields, where)
        if "epochs" in override:
            out[method]["epochs"] = check_int(override["epochs"], f"{where}.epochs", 0)
    return out


def _method_kwargs(data: Any, path: str, methods: Sequence[str]) -> dict[str, dict[str, Any]]:
    """``settings.method_kwargs``: per method, a mapping of its options.

    Keys must be methods of the registry (a typo fails); options of a method that the grid does
    not run are kept but unused, so narrowing ``grid.methods`` (e.g. with ``--set``) keeps the
    file valid. The options themselves are the method's options dataclass, checked when the
    cells' configs are built.
    """
    return {
        method: dict(options) for method, options in _per_method(data, path, methods, "options")
    }


def _per_method(
    data: Any, path: str, methods: Sequence[str], what: str
) -> list[tuple[str, Mapping[str, Any]]]:
    """The entries of a section keyed by method: each key a method, each value a mapping.

    Raises:
        SweepSpecError: For a key that is no method, or a value that is no mapping (``what``
            says what it should map).
    """
    check_keys(data, path, (), sorted(set(METHODS) | set(methods)))
    for method, value in data.items():
        if not isinstance(value, Mapping):
            raise SweepSpecError(
                f"{path}.{method}: expected a mapping of {what}, actual type: "
                f"{type(value).__name__}."
            )
    return [(str(method), value) for method, value in data.items()]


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
    check_keys(data, source, ("grid", "settings"), ("name", "rl", "version"))
    grid = parse_grid(data["grid"], "grid")
    settings = _parse_settings(data["settings"], "settings", grid.scenes, grid.methods)
    rl = parse_rl(data["rl"], "rl", grid) if data.get("rl") is not None else None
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
    name = check_str(
        data.get("name", Path(source).stem if source != "<sweep>" else "sweep"), "name"
    )
    version = data.get("version", 1)
    if isinstance(version, bool) or not isinstance(version, int) or version < 1:
        raise SweepSpecError(f"version: expected an integer >= 1, got {version!r}.")
    spec = SweepSpec(name=name, grid=grid, settings=settings, rl=rl, version=version)
    _check_configs(spec)
    return spec


def _check_configs(spec: SweepSpec) -> None:
    """Builds the config of each distinct scene, state and method: bad values fail before a run.

    The values of ``settings`` (and ``rl``) are checked by the configs themselves
    (:class:`~transmask_gym.training.experiment.ExperimentConfig`, the method's and head's
    options, :class:`~transmask_gym.rl.RLConfig`, :class:`~transmask_gym.training.EvalConfig`),
    so a sweep refuses what ``train`` and ``rl`` refuse, with the same message.
    """
    checked: set[tuple[str, str, str]] = set()
    for cell in expand_cells(spec):
        key = (cell.scene, str(cell.scene_kwargs.get("obs_mode")), cell.method)
        if key in checked:
            continue
        checked.add(key)
        try:
            cell.experiment_config()
        except (TypeError, ValueError) as error:
            raise SweepSpecError(
                f"settings (for {cell.scene}, method {cell.method}): {error}"
            ) from error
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


# --------------------------------------------------------------------------- expansion


def _plain(value: Any) -> Any:
    """JSON round trip: tuples become lists, keys strings."""
    return json.loads(json.dumps(value, sort_keys=True))


def _with_state(kwargs: Mapping[str, Any], state: str | None) -> dict[str, Any]:
    """Scene keywords for one entry of the grid's ``states`` axis (``None``: no axis).

    The visual keywords (``image_size``, ...) shared by the sweep go only to visual states.
    """
    if state is None:
        return dict(kwargs)
    out = dict(kwargs) | {"obs_mode": state}
    if state not in VISUAL_OBS_MODES:
        out = {key: value for key, value in out.items() if key not in VISUAL_KEYWORDS}
    return out


def expand_cells(spec: SweepSpec) -> list[Cell]:
    """Every BC cell of the grid, scene-major then state, method, head, demo count and seed.

    Args:
        spec: The validated sweep.

    Returns:
        The cells; the order (and so the ids) depends only on the spec.
    """
    grid, settings = spec.grid, spec.settings
    return [
        Cell(
            scene=scene,
            method=method,
            head=head,
            n_demos=n_demos,
            seed=seed,
            epochs=settings.epochs_for(method),
            n_rollouts=settings.n_rollouts,
            splits=settings.splits,
            scene_kwargs=_with_state(settings.kwargs_for(scene), state),
            experiment=settings.experiment_for(method),
            method_kwargs=dict(settings.method_kwargs.get(method, {})),
        )
        for scene in grid.scenes
        for state in grid.states or (None,)
        for method in grid.methods
        for head in grid.heads
        for n_demos in grid.n_demos
        for seed in grid.seeds
    ]


def _warm_cell(
    cells: Sequence[Cell],
    warm: WarmStartRef,
    scene: str,
    scene_kwargs: Mapping[str, Any],
    seed: int,
) -> Cell:
    """The BC cell of ``cells`` that ``warm`` names, for an RL cell of ``scene`` and ``seed``."""
    bc_seed = seed if warm.seed is None else warm.seed
    for cell in cells:
        if (cell.scene, cell.method, cell.head, cell.n_demos, cell.seed) == (
            scene,
            warm.method,
            warm.head,
            warm.n_demos,
            bc_seed,
        ) and _plain(dict(cell.scene_kwargs)) == _plain(dict(scene_kwargs)):
            return cell
    raise ValueError(f"no BC cell of the sweep matches the warm start {warm} (seed {bc_seed})")


def expand_rl_cells(spec: SweepSpec) -> list[RLCell]:
    """Every RL cell: scene-major, then state, method (file order), algorithm and seed.

    Args:
        spec: The validated sweep.

    Returns:
        The RL cells (none when the sweep has no ``rl`` section); the order depends only on the
        spec.
    """
    rl = spec.rl
    if rl is None:
        return []
    grid, settings = spec.grid, spec.settings
    bc_cells = expand_cells(spec)
    cells = []
    for scene, state in itertools.product(grid.scenes, grid.states or (None,)):
        scene_kwargs = _with_state(settings.kwargs_for(scene), state)
        for (method, fields), algorithm, seed in itertools.product(
            rl.methods.items(), rl.algorithms, rl.seeds
        ):
            warm = rl.warm_starts.get(method)
            bc = (
                _warm_cell(bc_cells, warm, scene, scene_kwargs, seed)
                if isinstance(warm, WarmStartRef)
                else None
            )
            cells.append(
                RLCell(
                    scene=scene,
                    method=method,
                    algorithm=algorithm,
                    seed=seed,
                    n_rollouts=settings.n_rollouts,
                    splits=settings.splits,
                    scene_kwargs=scene_kwargs,
                    rl={**dict(rl.settings), **dict(fields)},
                    evaluation=dict(rl.evaluation),
                    warm_cell=None if bc is None else bc.cell_id,
                    warm_dir=warm if isinstance(warm, str) else None,
                    warm_config={} if bc is None else bc.config_fields(),
                )
            )
    return cells


def expand_all(spec: SweepSpec) -> list[SweepCell]:
    """Every cell of the sweep: the BC cells, then the RL cells (which may read them)."""
    return [*expand_cells(spec), *expand_rl_cells(spec)]


# --------------------------------------------------------------------------- files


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
            raise SweepSpecError(f"{path}: expected a mapping, actual type: {type(data).__name__}.")
        data = apply_overrides(data, overrides)
    try:
        return parse_sweep(data, source=str(path))
    except SweepSpecError as error:
        if str(error).startswith(str(path)):
            raise
        raise SweepSpecError(f"{path}: {error}") from None
