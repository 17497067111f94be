"""A sweep directory's results as tables (pandas), for the report.

- :class:`SweepResults`: the spec, every cell's status, and the finished cells' results.
- :func:`load_results`: reads a results store (``store.json`` and ``cells/*.json``) or a sweep
  directory (``sweep.json`` and ``cells/*/result.json``).
- :func:`success_frame`: one row per finished cell x split (success rate, AUROC, wall time, ...).
- :func:`identical_splits`: the splits not evaluated because they repeat another by construction.
- :func:`importance_frame`: one row per finished cell x state group (the mask's importance).
- :func:`task_name`: ``"TransMask/metaworld-pick-place-v0"`` -> ``"metaworld-pick-place"``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from transmask_gym.sweep.cells import CELLS_DIR, RESULT_FILE, Cell, CellState, CellStatus, read_json
from transmask_gym.sweep.rl_cells import RLCell
from transmask_gym.sweep.runner import SPEC_FILE, plan_sweep
from transmask_gym.sweep.spec import SweepSpec, SweepSpecError, parse_sweep
from transmask_gym.sweep.store import is_store, read_store_spec, record_path

__all__ = [
    "SweepResults",
    "identical_splits",
    "importance_frame",
    "load_results",
    "success_frame",
    "task_name",
]

CELL_COLUMNS = ("cell_id", "scene", "task", "method", "head", "state_type", "n_demos", "seed")


def task_name(scene: str) -> str:
    """A short task label for tables and plots.

    Example:
        >>> task_name("TransMask/robosuite-lift-v0")
        'robosuite-lift'
    """
    name = scene.split("/")[-1]
    head, sep, version = name.rpartition("-v")
    return head if sep and version.isdigit() else name


@dataclass(frozen=True)
class SweepResults:
    """What a sweep directory holds.

    Attributes:
        directory: The sweep directory.
        spec: The sweep it ran (from ``sweep.json``).
        statuses: Every cell of the grid (BC, then RL) and its state.
        results: Cell id to the parsed ``result.json`` of each finished cell (BC and RL).
    """

    directory: Path
    spec: SweepSpec
    statuses: tuple[CellStatus, ...]
    results: Mapping[str, Mapping[str, Any]]

    @property
    def done(self) -> list[Cell]:
        """The finished BC cells, in grid order."""
        return [
            s.cell for s in self.statuses if s.state is CellState.DONE and isinstance(s.cell, Cell)
        ]

    @property
    def rl_done(self) -> list[RLCell]:
        """The finished RL cells, in grid order."""
        return [
            s.cell
            for s in self.statuses
            if s.state is CellState.DONE and isinstance(s.cell, RLCell)
        ]


def load_results(directory: str | Path) -> SweepResults:
    """Reads a results store or a sweep directory written by :func:`~.runner.run_sweep`.

    In a store (``store.json``, see :mod:`~transmask_gym.sweep.store`) a cell counts as done
    only when its record is current; stale records are listed as stale and left out of every
    table.

    Args:
        directory: A results store (``--store`` of ``transmask-gym sweep``, e.g.
            ``benchmarks/results/<sweep>``) or a sweep directory (its ``--out``).

    Returns:
        The spec, statuses and results.

    Raises:
        FileNotFoundError: When ``directory`` is neither.
        SweepSpecError: When its sweep does not validate.
    """
    directory = Path(directory)
    store = is_store(directory)
    spec_path = directory / SPEC_FILE
    if not store and not spec_path.exists():
        raise FileNotFoundError(
            f"{directory} is neither a results store nor a sweep directory: {SPEC_FILE} is "
            f"missing. Run `transmask-gym sweep FILE --out {directory}` first."
        )
    try:
        data = read_store_spec(directory) if store else read_json(spec_path)
        spec = parse_sweep(data, source=str(directory if store else spec_path))
    except ValueError as error:
        raise SweepSpecError(str(error)) from error
    statuses = tuple(plan_sweep(spec, directory, directory if store else None))

    def path(cell_id: str) -> Path:
        return (
            record_path(directory, cell_id)
            if store
            else directory / CELLS_DIR / cell_id / RESULT_FILE
        )

    results = {
        s.cell.cell_id: read_json(path(s.cell.cell_id))
        for s in statuses
        if s.state is CellState.DONE
    }
    return SweepResults(directory=directory, spec=spec, statuses=statuses, results=results)


def _cell_row(cell: Cell) -> dict[str, Any]:
    return {
        "cell_id": cell.cell_id,
        "scene": cell.scene,
        "task": task_name(cell.scene),
        "method": cell.method,
        "head": cell.head,
        "state_type": cell.state_type,
        "n_demos": cell.n_demos,
        "seed": cell.seed,
    }


def _scalars(prefix: str, data: Any) -> dict[str, Any]:
    """Flattens the scalar entries of a mapping into ``prefix.key`` columns."""
    if not isinstance(data, Mapping):
        return {}
    return {
        f"{prefix}.{key}": value
        for key, value in data.items()
        if isinstance(value, (int, float, bool, str)) or value is None
    }


def success_frame(results: SweepResults) -> pd.DataFrame:
    """One row per finished cell and split.

    Columns: the cell's axes (:data:`CELL_COLUMNS`), ``split``, ``success_rate``, ``successes``,
    ``episodes``, ``auroc``, ``table_mix`` (``"wood+marble"`` when the demonstrations were
    collected on a mix of tables, else ``None``), ``wall_time_s``, the final training's
    ``train.*`` figures (``train.lr`` and ``train.epochs`` are the validation search's choice
    where the sweep runs one), the scalar ``collapse.*`` diagnostics and the ``informative.*``
    scores (AUROC over the elements that vary in the demos, group AUROC).
    """
    rows = []
    for cell in results.done:
        result = results.results[cell.cell_id]
        for split in cell.splits:
            scores = result["splits"][split]
            if scores.get("same_as"):
                continue  # not evaluated: see identical_splits
            rows.append(
                {
                    **_cell_row(cell),
                    "split": split,
                    "success_rate": float(scores["success_rate"]),
                    "successes": int(scores["successes"]),
                    "episodes": int(scores["episodes"]),
                    "auroc": result.get("auroc"),
                    "table_mix": _table_mix(result),
                    "wall_time_s": float(result["wall_time_s"]),
                    **_scalars("train", result.get("train")),
                    **_scalars("collapse", result.get("collapse")),
                    **_scalars("informative", result.get("informative")),
                }
            )
    columns = [*CELL_COLUMNS, "split", "success_rate", "successes", "episodes"]
    return pd.DataFrame(rows, columns=None if rows else columns)


def identical_splits(results: SweepResults) -> dict[tuple[str, str], str]:
    """``(state_type, split)`` to the split it repeats by construction, over the finished cells.

    Such splits are not evaluated (``ood-texture`` on the privileged state is ``id``); the report
    prints "same as id by construction" in their column.
    """
    found: dict[tuple[str, str], str] = {}
    for cell in results.done:
        for split, scores in results.results[cell.cell_id]["splits"].items():
            if isinstance(scores, Mapping) and scores.get("same_as"):
                found[(cell.state_type, str(split))] = str(scores["same_as"])
    return found


def _table_mix(result: Mapping[str, Any]) -> str | None:
    """``"wood+marble"`` for a cell trained on a table mix, else ``None``."""
    tables = (result.get("demos") or {}).get("table_mix")
    return "+".join(str(t) for t in tables) if tables else None


def importance_frame(results: SweepResults) -> pd.DataFrame:
    """One row per finished cell with a mask and per state group: ``group``, ``importance``.

    Cells without a read-out (``importance`` null, e.g. plain BC) give no rows. ``relevant`` is
    the group's ground truth and ``order`` its position in the state when the result carries its
    state layout; else ``relevant`` is missing and ``order`` follows the file.
    """
    rows = []
    for cell in results.done:
        result = results.results[cell.cell_id]
        importance = result.get("importance")
        if not isinstance(importance, Mapping):
            continue
        relevance = _relevance(result)
        # Result files sort their keys; the layout keeps the state's order of the groups.
        position = {name: i for i, name in enumerate(relevance)}
        for fallback, (group, value) in enumerate(importance.items()):
            rows.append(
                {
                    **_cell_row(cell),
                    "group": group,
                    "order": position.get(group, len(position) + fallback),
                    "importance": float(value),
                    "relevant": relevance.get(group),
                }
            )
    columns = [*CELL_COLUMNS, "group", "order", "importance", "relevant"]
    return pd.DataFrame(rows, columns=columns)


def _relevance(result: Mapping[str, Any]) -> dict[str, bool]:
    """Group name to relevance, from a ``state_layout`` (``StateLayout.to_dict``) in the result."""
    for key in ("state_layout", "layout"):
        layout = result.get(key)
        if isinstance(layout, Mapping) and isinstance(layout.get("groups"), list):
            return {
                str(g["name"]): bool(g["relevant"])
                for g in layout["groups"]
                if isinstance(g, Mapping) and "name" in g and "relevant" in g
            }
    return {}
