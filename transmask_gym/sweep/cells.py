"""Cells of a sweep: the grid's expansion, their directories and their on-disk state.

- :class:`Cell`: one experiment of the grid (scene, method, head, demo count, seed + settings).
- :class:`SweepCell`: what the runner needs of any cell (a BC :class:`Cell` or an
  :class:`~transmask_gym.sweep.rl_cells.RLCell`).
- :func:`scene_config_fields`: scene keywords -> the scene config's own fields and the extras.
- :func:`cell_name`: a cell's directory name.
- :class:`CellState` / :class:`CellStatus`: done, stale, failed, corrupt or pending, and why.
- :func:`cell_status`: reads a cell's directory and says which.
- :func:`read_json`: reads a JSON file with an error naming it.
- :data:`RESULT_FILE`, :data:`ERROR_FILE`, :data:`CELLS_DIR`.

A sweep directory holds ``cells/<cell_id>/result.json`` per finished cell. The id is CleanRL-style,
``scene__method__head__n{N}__seed{S}``, with ``__<obs_mode>`` appended for a state other than
the privileged one (so a grid with a ``states`` axis has one directory per state); a sweep's cells
come from :func:`~transmask_gym.sweep.spec.expand_cells`. A cell is done
only when its ``result.json`` parses, has every key of the result contract and its ``config``
matches the cell; anything else (a partial or hand-edited file, a result from other settings)
makes it run again.

Example:
    >>> cell = Cell(scene="TransMask/metaworld-pick-place-v0", method="bc", head="mlp",
    ...             n_demos=2, seed=0, epochs=1, n_rollouts=2)
    >>> cell.cell_id
    'metaworld-pick-place-v0__bc__mlp__n2__seed0'
"""

from __future__ import annotations

import dataclasses
import enum
import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar, Protocol

from transmask_gym.data.cache import cache_key
from transmask_gym.data.scene_config import SceneConfig
from transmask_gym.training.experiment import ExperimentConfig, run_experiment

__all__ = [
    "CELLS_DIR",
    "ERROR_FILE",
    "RESULT_FILE",
    "Cell",
    "CellState",
    "CellStatus",
    "SweepCell",
    "cell_name",
    "cell_status",
    "read_json",
    "scene_config_fields",
    "validate_result",
]

CELLS_DIR = "cells"
RESULT_FILE = "result.json"
ERROR_FILE = "error.json"
_SCENE_PREFIX = "TransMask/"
_SPLIT_KEYS = ("success_rate", "successes", "episodes")
_RESULT_KEYS = ("config", "splits", "wall_time_s")
_NOT_IDENTITY = ("cache_dir", "progress", "vec_env", "expert_ceiling", "store_images")


def _config_defaults() -> dict[str, Any]:
    """The experiment config's field defaults, as plain JSON data."""
    defaults: dict[str, Any] = {}
    for spec in dataclasses.fields(ExperimentConfig):
        if spec.default is not dataclasses.MISSING:
            defaults[spec.name] = _plain(spec.default)
        elif spec.default_factory is not dataclasses.MISSING:
            defaults[spec.name] = _plain(spec.default_factory())
    return defaults


def _plain(value: Any) -> Any:
    """JSON round trip: tuples become lists, keys strings; what a result file would hold."""
    return json.loads(json.dumps(value, sort_keys=True))


class SweepCell(Protocol):
    """What the runner, the status and the result checks need of a cell of any kind.

    ``phase``: cells of a lower phase run first (BC cells 0, RL cells 1, which may warm-start
    from them); ``demo_key``: the demonstration set to collect before, or ``None``; ``inputs``:
    ids of the cells whose directories this one reads (they must be done first).
    """

    phase: ClassVar[int]

    @property
    def inputs(self) -> tuple[str, ...]: ...  # noqa: D102

    @property
    def cell_id(self) -> str: ...  # noqa: D102

    @property
    def splits(self) -> tuple[str, ...]: ...  # noqa: D102

    @property
    def demo_key(self) -> str | None: ...  # noqa: D102

    def config_fields(self) -> dict[str, Any]: ...  # noqa: D102

    def to_dict(self) -> dict[str, Any]: ...  # noqa: D102

    def run(self, directory: Path) -> None: ...  # noqa: D102


def scene_config_fields(scene_kwargs: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """Splits scene keywords into the scene config's own fields and its ``scene_kwargs``.

    Example:
        >>> scene_config_fields({"distractors": 2, "table": "marble"})
        ({'distractors': 2}, {'table': 'marble'})
    """
    extras = dict(scene_kwargs)
    scene_fields = {f.name for f in dataclasses.fields(SceneConfig)} - {"scene", "scene_kwargs"}
    own = {name: extras.pop(name) for name in sorted(scene_fields) if name in extras}
    return own, extras


def cell_name(scene: str, body: str, scene_kwargs: Mapping[str, Any]) -> str:
    """``<scene>__<body>``, plus ``__<state>`` off the privileged state: a cell's directory name.

    Example:
        >>> cell_name("TransMask/metaworld-push-v0", "bc__mlp", {"obs_mode": "boxes"})
        'metaworld-push-v0__bc__mlp__boxes'
    """
    slug = scene.removeprefix(_SCENE_PREFIX).replace("/", "-")
    name = f"{slug}__{body}"
    state = str(scene_kwargs.get("obs_mode", "privileged"))
    return name if state == "privileged" else f"{name}__{state}"


@dataclass(frozen=True)
class Cell:
    """One experiment of a sweep.

    Attributes:
        scene: Gymnasium id of the scene.
        method: Method name.
        head: Policy head name.
        n_demos: Number of training demonstrations.
        seed: Random seed.
        epochs: Training epochs.
        n_rollouts: Evaluation rollouts per split.
        splits: Evaluation splits.
        scene_kwargs: Scene keywords (without ``split``).
        experiment: Further experiment-config fields shared by the sweep.
        method_kwargs: The method's options (``settings.method_kwargs.<method>``).
    """

    scene: str
    method: str
    head: str
    n_demos: int
    seed: int
    epochs: int
    n_rollouts: int
    splits: tuple[str, ...] = ("id", "ood")
    scene_kwargs: Mapping[str, Any] = field(default_factory=dict)
    experiment: Mapping[str, Any] = field(default_factory=dict)
    method_kwargs: Mapping[str, Any] = field(default_factory=dict)
    phase: ClassVar[int] = 0

    @property
    def cell_id(self) -> str:
        """``scene__method__head__n{N}__seed{S}``, safe as a directory name."""
        return cell_name(
            self.scene,
            f"{self.method}__{self.head}__n{self.n_demos}__seed{self.seed}",
            self.scene_kwargs,
        )

    def experiment_config(self) -> ExperimentConfig:
        """The :class:`~transmask_gym.training.experiment.ExperimentConfig` this cell runs.

        The scene keywords that the scene config has as fields (``distractors``, ``obs_mode``,
        ``lookalike``) become those fields; the others go into its ``scene_kwargs``. Progress
        bars inside a cell are off unless the sweep's ``experiment`` settings turn them on.

        Raises:
            ValueError: When the settings do not make a valid config.
        """
        own, extras = scene_config_fields(self.scene_kwargs)
        try:
            return ExperimentConfig(
                scene=self.scene,
                scene_kwargs=extras,
                method=self.method,
                head=self.head,
                n_demos=self.n_demos,
                seed=self.seed,
                epochs=self.epochs,
                n_rollouts=self.n_rollouts,
                splits=tuple(self.splits),
                method_kwargs=dict(self.method_kwargs),
                **own,
                **{"progress": False, **dict(self.experiment)},
            )
        except TypeError as error:
            raise ValueError(f"the cell's settings do not fit ExperimentConfig: {error}") from error

    @property
    def state_type(self) -> str:
        """The state the policy sees: the scene's ``obs_mode`` (``"privileged"`` by default)."""
        return str(self.experiment_config().obs_mode)

    @property
    def demo_key(self) -> str:
        """The demonstration cache's key for this cell's training demonstrations."""
        return cache_key(self.experiment_config().collect_config())

    @property
    def inputs(self) -> tuple[str, ...]:
        """A BC cell reads no other cell."""
        return ()

    def run(self, directory: Path) -> None:
        """Runs the experiment into ``directory`` (``result.json`` written atomically)."""
        run_experiment(self.experiment_config(), directory)

    def config_fields(self) -> dict[str, Any]:
        """What a finished ``result.json``'s ``config`` must match: the experiment config.

        Plain JSON data, less the fields that do not change the result (cache location,
        progress bars, kind of vector env).
        """
        config = _plain(dataclasses.asdict(self.experiment_config()))
        return {key: value for key, value in config.items() if key not in _NOT_IDENTITY}

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready description (for error files)."""
        fields = {
            "scene": self.scene,
            "method": self.method,
            "head": self.head,
            "n_demos": self.n_demos,
            "seed": self.seed,
            "epochs": self.epochs,
            "n_rollouts": self.n_rollouts,
            "splits": list(self.splits),
            "scene_kwargs": dict(self.scene_kwargs),
            "experiment": dict(self.experiment),
            "method_kwargs": dict(self.method_kwargs),
        }
        return {"cell_id": self.cell_id, **_plain(fields)}


class CellState(str, enum.Enum):
    """Where a cell stands on disk."""

    DONE = "done"
    STALE = "stale"
    FAILED = "failed"
    CORRUPT = "corrupt"
    PENDING = "pending"


@dataclass(frozen=True)
class CellStatus:
    """A cell's state and, for anything but done, why.

    Attributes:
        cell: The cell.
        state: Its state.
        reason: A sentence for the user (empty when done).
    """

    cell: SweepCell
    state: CellState
    reason: str = ""


def read_json(path: Path) -> Any:
    """Reads a JSON file; raises ``ValueError`` naming the file when it does not parse."""
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as error:
        raise ValueError(f"{path} is not valid JSON ({error}).") from error


def validate_result(cell: SweepCell, result: Any) -> None:
    """Checks a result mapping against the result contract and the cell.

    Args:
        cell: The cell the result should belong to.
        result: The parsed ``result.json``.

    Raises:
        ValueError: Saying what is missing or which config field does not match.
    """
    if not isinstance(result, Mapping):
        raise ValueError(f"the result is a {type(result).__name__}, expected a JSON object")
    missing = [key for key in _RESULT_KEYS if key not in result]
    if missing:
        raise ValueError(f"the result lacks the keys {missing}")
    splits = result["splits"]
    if not isinstance(splits, Mapping):
        raise ValueError("the result's 'splits' is not a JSON object")
    for split in cell.splits:
        if not isinstance(splits.get(split), Mapping):
            raise ValueError(f"the result has no split {split!r}")
        absent = [key for key in _SPLIT_KEYS if key not in splits[split]]
        if absent:
            raise ValueError(f"the result's split {split!r} lacks {absent}")
    config = result["config"]
    if not isinstance(config, Mapping):
        raise ValueError("the result's 'config' is not a JSON object")
    defaults = _config_defaults()
    for key, expected in cell.config_fields().items():
        # A field added after the result was written counts as its default there.
        actual = _plain(config[key]) if key in config else defaults.get(key)
        if actual != expected:
            raise ValueError(
                f"its config has {key}={actual!r}, but the cell asks for {expected!r} (the sweep "
                "changed since it ran)"
            )


def cell_status(cell: SweepCell, cells_dir: Path) -> CellStatus:
    """Reads ``cells_dir/<cell_id>`` and classifies the cell.

    Args:
        cell: The cell.
        cells_dir: The sweep's ``cells`` directory.

    Returns:
        ``DONE`` for a valid, matching ``result.json``; ``CORRUPT`` for a result file that does
        not parse, lacks keys or belongs to other settings; ``FAILED`` when only an
        ``error.json`` is there; ``PENDING`` otherwise.
    """
    directory = cells_dir / cell.cell_id
    result_path = directory / RESULT_FILE
    if result_path.exists():
        try:
            validate_result(cell, read_json(result_path))
        except ValueError as error:
            return CellStatus(cell, CellState.CORRUPT, f"{result_path}: {error}")
        return CellStatus(cell, CellState.DONE)
    error_path = directory / ERROR_FILE
    if error_path.exists():
        try:
            message = str(read_json(error_path).get("error", "unknown error"))
        except (ValueError, AttributeError):
            message = "unreadable error file"
        return CellStatus(cell, CellState.FAILED, message)
    return CellStatus(cell, CellState.PENDING, "not run yet")
