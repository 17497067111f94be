"""The resumable sweep runner: which cells to run, running one, and fanning them out.

- :class:`CellOutcome`: what running one cell gave (ok or the error, wall time).
- :class:`SweepSummary`: counts of a sweep invocation (skipped, ran, failed, left).
- :func:`plan_sweep`: the status of every cell of a sweep directory (BC cells, then RL cells).
- :func:`execute_cell`: runs one cell (BC through ``run_experiment``, RL through ``train_rl``)
  into its directory; a failure writes ``error.json`` (with the traceback) instead of raising.
- :func:`prepare_demos`: collects (or loads) a cell's demonstrations.
- :func:`run_sweep`: the whole sweep: plan, collect shared demonstrations once, run the cells that
  are not done on a backend (``"local"`` processes or ``"ray"``), with a progress display; the
  BC cells first, then the RL cells (which may warm-start from them).
- :data:`BACKENDS`, :data:`SPEC_FILE`.

Resuming is a property of the files: ``run_experiment`` writes ``result.json`` atomically, so a
cell is either done (a valid result whose config matches) or not; running the same command again
skips what is done and re-runs failed, corrupt and unfinished cells. Killing a sweep loses only
the cells that were running.
"""

from __future__ import annotations

import os
import time
import traceback
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from transmask_gym.atomic import atomic_write_json
from transmask_gym.progress import bars_enabled
from transmask_gym.sweep.cells import (
    CELLS_DIR,
    ERROR_FILE,
    RESULT_FILE,
    Cell,
    CellState,
    CellStatus,
    SweepCell,
    cell_status,
    expand_cells,
    read_json,
    validate_result,
)
from transmask_gym.sweep.rl_cells import expand_rl_cells
from transmask_gym.sweep.spec import SweepSpec

__all__ = [
    "BACKENDS",
    "SPEC_FILE",
    "CellOutcome",
    "SweepSummary",
    "clear_stale",
    "execute_cell",
    "first_cell_per_demo_set",
    "plan_sweep",
    "prepare_demos",
    "record_failure",
    "run_sweep",
]

BACKENDS = ("local", "ray")
SPEC_FILE = "sweep.json"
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


@dataclass
class SweepSummary:
    """Counts of one sweep invocation.

    Attributes:
        total: Cells in the grid.
        skipped: Cells already done before this invocation.
        outcomes: One outcome per cell run now.
        not_run: Cells left for a later invocation (``max_cells``, or an interruption).
    """

    total: int
    skipped: int
    outcomes: list[CellOutcome] = field(default_factory=list)
    not_run: int = 0

    @property
    def succeeded(self) -> int:
        """Cells that ran and finished now."""
        return sum(outcome.ok for outcome in self.outcomes)

    @property
    def failed(self) -> int:
        """Cells that ran and failed now."""
        return sum(not outcome.ok for outcome in self.outcomes)

    def describe(self) -> str:
        """One line for the terminal."""
        return (
            f"{self.total} cells: {self.skipped} already done, {self.succeeded} finished now, "
            f"{self.failed} failed, {self.not_run} not run"
        )


def plan_sweep(spec: SweepSpec, out_dir: Path) -> list[CellStatus]:
    """The status of every cell of ``spec`` in the sweep directory ``out_dir``."""
    cells_dir = Path(out_dir) / CELLS_DIR
    cells: list[SweepCell] = [*expand_cells(spec), *expand_rl_cells(spec)]
    return [cell_status(cell, cells_dir) for cell in cells]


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


def execute_cell(cell: SweepCell, cells_dir: str | Path) -> CellOutcome:
    """Runs one cell into ``cells_dir/<cell_id>``; never raises for a failing experiment.

    A corrupt ``result.json`` is renamed to ``result.json.corrupt`` first and an old
    ``error.json`` removed. On success ``cell.run`` has written ``result.json``
    atomically; on failure ``error.json`` holds the cell, the error and its traceback.

    Args:
        cell: The cell.
        cells_dir: The sweep's ``cells`` directory.

    Returns:
        The outcome.
    """
    directory = clear_stale(cell, Path(cells_dir))
    result_path = directory / RESULT_FILE
    start = time.perf_counter()
    try:
        cell.run(directory)
        validate_result(cell, read_json(result_path))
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


def _limit_threads(threads: int) -> None:
    """Worker initialiser: at most ``threads`` torch / BLAS threads in this process."""
    for name in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ[name] = str(threads)
    import torch

    torch.set_num_threads(threads)


def prepare_demos(cell: Cell) -> str:
    """Collects (or loads from the cache) the training demonstrations of ``cell``.

    Returns:
        The cell's demonstration cache key.
    """
    from transmask_gym.data.cache import load_or_collect

    load_or_collect(cell.experiment_config().collect_config())
    return cell.demo_key


def first_cell_per_demo_set(cells: Sequence[SweepCell]) -> dict[str, Cell]:
    """One BC cell per distinct demonstration set (cache key), to collect each set once."""
    first: dict[str, Cell] = {}
    for cell in cells:
        if isinstance(cell, Cell):
            first.setdefault(cell.demo_key, cell)
    return first


def _run_local(cells: Sequence[SweepCell], cells_dir: Path, workers: int) -> Iterator[CellOutcome]:
    """Runs cells in this process (``workers == 1``) or in a spawn process pool.

    With a pool, each distinct demonstration set is first collected once (the sets in parallel):
    the cache writes a set atomically, but two processes collecting the same set at once would
    race on its directory. Cells whose set could not be collected fail with that error.
    """
    if workers == 1:
        for cell in cells:
            yield execute_cell(cell, cells_dir)
        return
    import concurrent.futures as futures
    import multiprocessing

    threads = max(1, (os.cpu_count() or 1) // workers)
    pool = futures.ProcessPoolExecutor(
        max_workers=workers,
        mp_context=multiprocessing.get_context("spawn"),
        initializer=_limit_threads,
        initargs=(threads,),
    )
    try:
        first = first_cell_per_demo_set(cells)
        collecting = {pool.submit(prepare_demos, cell): key for key, cell in first.items()}
        broken: dict[str, str] = {}
        for collected in futures.as_completed(collecting):
            try:
                collected.result()
            except Exception as error:
                broken[collecting[collected]] = f"collecting its demonstrations failed: {error!r}"
        runnable = []
        for cell in cells:
            if cell.demo_key in broken:
                yield record_failure(cell, cells_dir, broken[cell.demo_key])
            else:
                runnable.append(cell)
        pending = {pool.submit(execute_cell, cell, cells_dir): cell for cell in runnable}
        for future in futures.as_completed(pending):
            cell = pending[future]
            try:
                yield future.result()
            except futures.process.BrokenProcessPool as error:
                yield record_failure(cell, cells_dir, f"the worker process died: {error}")
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def run_sweep(
    spec: SweepSpec,
    out_dir: str | Path,
    *,
    workers: int = 1,
    backend: str = "local",
    address: str | None = None,
    ray_options: Mapping[str, Any] | None = None,
    max_cells: int | None = None,
    progress: bool = True,
    on_outcome: Callable[[CellOutcome], None] | None = None,
) -> SweepSummary:
    """Runs every cell of ``spec`` that is not done yet.

    Args:
        spec: The validated sweep.
        out_dir: The sweep directory (``sweep.json`` and ``cells/<cell_id>/`` go there).
        workers: Cells run at the same time by the local backend (1 = in this process).
        backend: ``"local"`` or ``"ray"``.
        address: Ray cluster address for ``ray.init(address=...)`` (``None``: start a local Ray).
        ray_options: Further ``ray.init`` keywords (e.g. ``{"num_cpus": 1}``).
        max_cells: Run at most this many cells now (the rest stay pending).
        progress: Show a progress bar across cells.
        on_outcome: Called with each outcome as soon as its cell ends.

    Returns:
        The summary of this invocation.

    Raises:
        ValueError: For an unknown backend or a non-positive ``workers`` / ``max_cells``.
    """
    if backend not in BACKENDS:
        raise ValueError(f"Unknown backend {backend!r}; choose one of {list(BACKENDS)}.")
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}.")
    if max_cells is not None and max_cells < 1:
        raise ValueError(f"max_cells must be >= 1 (or None for all), got {max_cells}.")
    out_dir = Path(out_dir)
    cells_dir = out_dir / CELLS_DIR
    cells_dir.mkdir(parents=True, exist_ok=True)
    atomic_write_json(out_dir / SPEC_FILE, spec.to_dict())
    statuses = plan_sweep(spec, out_dir)
    todo = [status.cell for status in statuses if status.state is not CellState.DONE]
    summary = SweepSummary(total=len(statuses), skipped=len(statuses) - len(todo))
    if max_cells is not None:
        todo = todo[:max_cells]
    summary.not_run = summary.total - summary.skipped - len(todo)
    if not todo:
        return summary

    def run_phases() -> Iterator[CellOutcome]:
        # BC cells (phase 0) before RL cells (phase 1), which may warm-start from them.
        for phase in sorted({cell.phase for cell in todo}):
            cells = [cell for cell in todo if cell.phase == phase]
            if backend == "ray":
                from transmask_gym.sweep.ray_backend import run_ray

                yield from run_ray(cells, cells_dir, address=address, init_options=ray_options)
            else:
                yield from _run_local(cells, cells_dir, workers)

    outcomes = run_phases()
    from transmask_gym.sweep.progress import cell_progress

    with cell_progress(len(todo), enabled=bars_enabled(progress)) as advance:
        try:
            for outcome in outcomes:
                summary.outcomes.append(outcome)
                advance(outcome)
                if on_outcome is not None:
                    on_outcome(outcome)
        finally:
            summary.not_run += len(todo) - len(summary.outcomes)
    return summary
