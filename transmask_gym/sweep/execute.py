"""Running one cell: its directory made ready, the cell run, its record or its error written.

- :class:`CellOutcome`: what running one cell gave (ok or the error, wall time).
- :func:`execute_cell`: runs one cell (BC through ``run_experiment``, RL through ``train_rl``)
  into its directory, with its compact record (``record.json``); a failure writes
  ``error.json`` (with the traceback) instead of raising.
- :func:`clear_stale`: before a cell (re-)runs, sets a corrupt result aside.
- :func:`record_failure`: writes a cell's ``error.json``.
- :func:`prepare_demos` / :func:`first_cell_per_demo_set`: collects a cell's demonstrations, once
  per demonstration set.
- :data:`RECORD_FILE`.

Every backend (the local one in :mod:`~transmask_gym.sweep.runner`, Ray in
:mod:`~transmask_gym.sweep.ray_backend`) runs cells through these functions.
"""

from __future__ import annotations

import os
import time
import traceback
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from transmask_gym.atomic import atomic_write_json, atomic_write_text
from transmask_gym.data.cache import load_or_collect
from transmask_gym.sweep.cells import (
    ERROR_FILE,
    RESULT_FILE,
    Cell,
    CellState,
    SweepCell,
    cell_status,
    read_json,
    validate_result,
)
from transmask_gym.sweep.store import compact_json, make_record

__all__ = [
    "RECORD_FILE",
    "CellOutcome",
    "clear_stale",
    "execute_cell",
    "first_cell_per_demo_set",
    "prepare_demos",
    "record_failure",
]

RECORD_FILE = "record.json"
_CORRUPT_SUFFIX = ".corrupt"


@dataclass(frozen=True)
class CellOutcome:
    """What running one cell gave.

    Attributes:
        cell_id: The cell's id.
        ok: Whether a valid ``result.json`` was written.
        wall_time_s: Seconds the cell took (including loading or collecting its demonstrations).
        error: The exception's one-line summary when not ok.
    """

    cell_id: str
    ok: bool
    wall_time_s: float
    error: str = ""


def _set_aside(path: Path) -> None:
    """Renames a corrupt result so that it is neither trusted nor lost."""
    if path.exists():
        os.replace(path, path.with_name(path.name + _CORRUPT_SUFFIX))


def clear_stale(cell: SweepCell, cells_dir: Path) -> Path:
    """Before a cell (re-)runs: sets a corrupt ``result.json`` aside and drops an old error.

    Returns:
        The cell's directory (created).
    """
    directory = cells_dir / cell.cell_id
    directory.mkdir(parents=True, exist_ok=True)
    if cell_status(cell, cells_dir).state is CellState.CORRUPT:
        _set_aside(directory / RESULT_FILE)
    (directory / ERROR_FILE).unlink(missing_ok=True)
    return directory


def record_failure(
    cell: SweepCell, cells_dir: Path, error: str, trace: str = "", wall_time_s: float = 0.0
) -> CellOutcome:
    """Writes ``cells_dir/<cell_id>/error.json`` (atomically) and returns the failed outcome."""
    atomic_write_json(
        cells_dir / cell.cell_id / ERROR_FILE,
        {
            "cell": cell.to_dict(),
            "error": error,
            "traceback": trace,
            "wall_time_s": wall_time_s,
            "finished": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        },
    )
    return CellOutcome(cell.cell_id, False, wall_time_s, error)


def execute_cell(cell: SweepCell, cells_dir: str | Path, sweep_version: int = 1) -> CellOutcome:
    """Runs one cell into ``cells_dir/<cell_id>``; never raises for a failing experiment.

    A corrupt ``result.json`` is renamed to ``result.json.corrupt`` first and an old
    ``error.json`` removed. On success ``cell.run`` has written ``result.json``
    atomically and ``record.json`` holds its compact record (made in this process, so that its
    code fingerprints name the modules that ran the cell); on failure ``error.json`` holds the
    cell, the error and its traceback.

    Args:
        cell: The cell.
        cells_dir: The sweep's ``cells`` directory.
        sweep_version: The sweep file's declared ``version``, written into the record.

    Returns:
        The outcome.
    """
    directory = clear_stale(cell, Path(cells_dir))
    result_path = directory / RESULT_FILE
    start = time.perf_counter()
    try:
        cell.run(directory)
        result = read_json(result_path)
        validate_result(cell, result)
        record = make_record(cell, result, sweep_version=sweep_version)
        atomic_write_text(directory / RECORD_FILE, compact_json(record))
    except Exception as error:
        _set_aside(result_path)
        return record_failure(
            cell,
            Path(cells_dir),
            f"{type(error).__name__}: {error}",
            traceback.format_exc(),
            time.perf_counter() - start,
        )
    return CellOutcome(cell.cell_id, True, time.perf_counter() - start)


def prepare_demos(cell: Cell) -> str:
    """Collects (or loads from the cache) the training demonstrations of ``cell``.

    Returns:
        The cell's demonstration cache key.
    """
    load_or_collect(cell.experiment_config().collect_config())
    return cell.demo_key


def first_cell_per_demo_set(cells: Sequence[SweepCell]) -> dict[str, Cell]:
    """One BC cell per distinct demonstration set (cache key), to collect each set once."""
    first: dict[str, Cell] = {}
    for cell in cells:
        if isinstance(cell, Cell):
            first.setdefault(cell.demo_key, cell)
    return first
