"""The resumable sweep runner: which cells to run, and fanning them out to a backend.

- :class:`SweepSummary`: counts of a sweep invocation (skipped, ran, failed, left).
- :func:`plan_sweep`: the status of every cell of a sweep (BC cells, then RL cells), read from
  the results store when there is one, else from the sweep directory.
- :func:`subject_order`: the cells to run, whole (task, seed) subjects first.
- :func:`run_sweep`: the whole sweep: plan, run the cells that are not done on a backend
  (``"local"`` processes or ``"ray"``), each claimed first, within a time budget, with a
  progress display; the BC cells first, then the RL cells (which may warm-start from them).
- :data:`BACKENDS`, :data:`SPEC_FILE`.

One cell runs through :func:`~transmask_gym.sweep.execute.execute_cell` on either backend.
Resuming is a property of the files: ``run_experiment`` writes ``result.json`` atomically and a
finished cell's record is copied into the store (:mod:`~transmask_gym.sweep.store`) atomically,
so a cell is either done (a valid, current record whose config matches) or not; running the same
command again skips what is done and re-runs failed, corrupt, stale and unfinished cells. A cell
is claimed before it runs (:mod:`~transmask_gym.sweep.claims`), so two sweeps on one store (two
processes, or two machines sharing the folder) never run the same cell. Killing a sweep loses
only the cells that were running.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from transmask_gym.atomic import atomic_write_json, atomic_write_text
from transmask_gym.progress import bars_enabled
from transmask_gym.sweep.cells import CELLS_DIR, Cell, CellState, CellStatus, SweepCell, cell_status
from transmask_gym.sweep.claims import DEFAULT_STALE_AFTER_S, Claim, Heartbeat, try_claim
from transmask_gym.sweep.execute import (
    RECORD_FILE,
    CellOutcome,
    execute_cell,
    prepare_demos,
    record_failure,
)
from transmask_gym.sweep.progress import cell_progress
from transmask_gym.sweep.ray_backend import run_ray
from transmask_gym.sweep.spec import SweepSpec, expand_all
from transmask_gym.sweep.store import CLAIMS_DIR, init_store, record_path, record_status

__all__ = [
    "BACKENDS",
    "SPEC_FILE",
    "SweepSummary",
    "plan_sweep",
    "run_sweep",
    "subject_order",
]

BACKENDS = ("local", "ray")
SPEC_FILE = "sweep.json"


@dataclass
class SweepSummary:
    """Counts of one sweep invocation.

    Attributes:
        total: Cells in the grid.
        skipped: Cells already done before this invocation.
        outcomes: One outcome per cell run now.
        not_run: Cells left for a later invocation (``max_cells``, the budget, an interruption,
            or held by another process).
        claimed_elsewhere: Cells skipped because another live process had claimed them.
        out_of_time: Whether the budget ran out before every cell had started.
    """

    total: int
    skipped: int
    outcomes: list[CellOutcome] = field(default_factory=list)
    not_run: int = 0
    claimed_elsewhere: int = 0
    out_of_time: bool = False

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
        line = (
            f"{self.total} cells: {self.skipped} already done, {self.succeeded} finished now, "
            f"{self.failed} failed, {self.not_run} not run"
        )
        if self.claimed_elsewhere:
            line += f" ({self.claimed_elsewhere} running elsewhere)"
        if self.out_of_time:
            line += " (the budget ran out)"
        return line


def plan_sweep(spec: SweepSpec, out_dir: Path, store: Path | None = None) -> list[CellStatus]:
    """The status of every cell of ``spec``.

    Args:
        spec: The sweep.
        out_dir: The sweep directory (``cells/<cell_id>/``).
        store: The results store; when given, a cell is done only when the store holds its
            current record (a failure is still read from ``out_dir``).
    """
    cells_dir = Path(out_dir) / CELLS_DIR
    cells = expand_all(spec)
    if store is None:
        return [cell_status(cell, cells_dir) for cell in cells]
    statuses = []
    for cell in cells:
        status = record_status(cell, store, spec.version)
        if status.state is CellState.PENDING:
            local = cell_status(cell, cells_dir)
            if local.state is CellState.FAILED:
                status = local
        statuses.append(status)
    return statuses


def subject_order(cells: Sequence[SweepCell]) -> list[SweepCell]:
    """The cells in the order a budgeted sweep runs them: whole (task, seed) subjects first.

    A subject is a scene and seed (every method, head, demo count and state of it); subjects
    with the fewest cells left come first (ties: lower seed, then grid order), and within a
    subject the grid's order is kept. So a sweep stopped by its budget leaves complete
    comparisons across methods rather than one method on every task.

    Args:
        cells: The cells left to run, in grid order.
    """

    def subject(cell: SweepCell) -> tuple[str, int]:
        return (str(getattr(cell, "scene", "")), int(getattr(cell, "seed", 0)))

    left: dict[tuple[str, int], int] = {}
    first: dict[tuple[str, int], int] = {}
    for index, cell in enumerate(cells):
        left[subject(cell)] = left.get(subject(cell), 0) + 1
        first.setdefault(subject(cell), index)
    position = {id(cell): index for index, cell in enumerate(cells)}
    return sorted(
        cells,
        key=lambda c: (left[subject(c)], subject(c)[1], first[subject(c)], position[id(c)]),
    )


def _limit_threads(threads: int) -> None:
    """Worker initialiser: at most ``threads`` torch / BLAS threads in this process."""
    for name in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ[name] = str(threads)
    import torch

    torch.set_num_threads(threads)


class _Dispatcher:
    """Hands out the cells to run: in order, each claimed first, while the budget lasts.

    A cell is skipped when its record appeared in the meantime (another process finished it) or
    when another live process holds its claim; no cell starts once the deadline has passed.
    """

    def __init__(
        self,
        cells: Sequence[SweepCell],
        claims_dir: Path,
        heartbeat: Heartbeat,
        *,
        deadline: float | None,
        is_done: Callable[[SweepCell], bool],
        stale_after_s: float,
    ) -> None:
        self._queue = list(cells)
        self._claims_dir = claims_dir
        self._heartbeat = heartbeat
        self._deadline = deadline
        self._is_done = is_done
        self._stale_after_s = stale_after_s
        self._held: dict[str, Claim] = {}
        self.claimed_elsewhere = 0
        self.done_elsewhere = 0
        self.out_of_time = False

    def next(self) -> SweepCell | None:
        """The next cell this process may run (claimed), or ``None`` when there is none."""
        while self._queue:
            if self._deadline is not None and time.monotonic() >= self._deadline:
                self.out_of_time = True
                return None
            cell = self._queue.pop(0)
            if self._is_done(cell):
                self.done_elsewhere += 1
                continue
            claim = try_claim(self._claims_dir, cell.cell_id, stale_after_s=self._stale_after_s)
            if claim is None:
                self.claimed_elsewhere += 1
                continue
            self._heartbeat.hold(claim)
            self._held[cell.cell_id] = claim
            return cell
        return None

    def finished(self, cell: SweepCell) -> None:
        """Releases the claim of a cell that has ended."""
        claim = self._held.pop(cell.cell_id, None)
        if claim is not None:
            self._heartbeat.drop(claim)


def _run_local(
    dispatcher: _Dispatcher, cells_dir: Path, workers: int, sweep_version: int
) -> Iterator[CellOutcome]:
    """Runs the dispatcher's cells in this process (``workers == 1``) or in a spawn pool.

    With a pool at most ``workers`` cells are in flight, and each distinct demonstration set is
    collected once, before the first of its cells starts: the cache writes a set atomically, but
    two processes collecting the same set at once would race on its directory. Cells whose set
    could not be collected fail with that error.
    """
    if workers == 1:
        while (cell := dispatcher.next()) is not None:
            try:
                yield execute_cell(cell, cells_dir, sweep_version)
            finally:
                dispatcher.finished(cell)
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
    prepared: dict[str, str] = {}  # demo key -> "" when collected, else the error
    pending: dict[futures.Future[CellOutcome], SweepCell] = {}
    try:
        while True:
            while len(pending) < workers and (cell := dispatcher.next()) is not None:
                key = cell.demo_key
                if key is not None and key not in prepared and isinstance(cell, Cell):
                    try:
                        pool.submit(prepare_demos, cell).result()
                        prepared[key] = ""
                    except Exception as error:
                        prepared[key] = f"collecting its demonstrations failed: {error!r}"
                if key is not None and prepared.get(key):
                    dispatcher.finished(cell)
                    yield record_failure(cell, cells_dir, prepared[key])
                    continue
                pending[pool.submit(execute_cell, cell, cells_dir, sweep_version)] = cell
            if not pending:
                return
            ended, _ = futures.wait(pending, return_when=futures.FIRST_COMPLETED)
            for future in ended:
                cell = pending.pop(future)
                dispatcher.finished(cell)
                try:
                    yield future.result()
                except futures.process.BrokenProcessPool as error:
                    yield record_failure(cell, cells_dir, f"the worker process died: {error}")
    finally:
        for cell in pending.values():
            dispatcher.finished(cell)
        pool.shutdown(wait=True, cancel_futures=True)


def _run_ray_dispatched(
    dispatcher: _Dispatcher,
    cells_dir: Path,
    sweep_version: int,
    address: str | None,
    ray_options: Mapping[str, Any] | None,
) -> Iterator[CellOutcome]:
    """Claims every cell it can (within the budget), then runs them on Ray."""
    claimed = []
    while (cell := dispatcher.next()) is not None:
        claimed.append(cell)
    by_id = {cell.cell_id: cell for cell in claimed}
    try:
        for outcome in run_ray(
            claimed,
            cells_dir,
            address=address,
            init_options=ray_options,
            sweep_version=sweep_version,
        ):
            dispatcher.finished(by_id.pop(outcome.cell_id))
            yield outcome
    finally:
        for cell in by_id.values():
            dispatcher.finished(cell)


def _adopt_records(spec: SweepSpec, cells_dir: Path, store: Path) -> None:
    """Copies the current records of cells finished in ``cells_dir`` that the store lacks.

    They come from a sweep run before the store existed, or one whose copy was interrupted.
    """
    cells = expand_all(spec)
    for cell in cells:
        local = cells_dir / cell.cell_id / RECORD_FILE
        if not local.is_file() or record_path(store, cell.cell_id).exists():
            continue
        if record_status(cell, store, spec.version, path=local).state is CellState.DONE:
            _copy_record(cells_dir, store, cell.cell_id)


def _copy_record(cells_dir: Path, store: Path, cell_id: str) -> None:
    """Copies a finished cell's ``record.json`` into the store (atomically)."""
    record = (cells_dir / cell_id / RECORD_FILE).read_text()
    atomic_write_text(record_path(store, cell_id), record)


def run_sweep(
    spec: SweepSpec,
    out_dir: str | Path,
    *,
    store: str | Path | None = None,
    workers: int = 1,
    backend: str = "local",
    address: str | None = None,
    ray_options: Mapping[str, Any] | None = None,
    max_cells: int | None = None,
    budget_s: float | None = None,
    stale_claim_s: float = DEFAULT_STALE_AFTER_S,
    progress: bool = True,
    on_outcome: Callable[[CellOutcome], None] | None = None,
    replace_grid: bool = False,
) -> SweepSummary:
    """Runs every cell of ``spec`` that is not done yet.

    Args:
        spec: The validated sweep.
        out_dir: The sweep directory (``sweep.json`` and ``cells/<cell_id>/`` with each cell's
            policy, result and record go there).
        store: The results store (e.g. ``benchmarks/results/<sweep>``): a cell is done when it
            holds the cell's current record, and each finished cell's record is copied there.
            ``None``: the sweep directory alone says what is done.
        workers: Cells run at the same time by the local backend (1 = in this process).
        backend: ``"local"`` or ``"ray"``.
        address: Ray cluster address for ``ray.init(address=...)`` (``None``: start a local Ray).
        ray_options: Further ``ray.init`` keywords (e.g. ``{"num_cpus": 1}``).
        max_cells: Run at most this many cells now (the rest stay pending).
        budget_s: Start no cell after this many seconds (running cells finish); cells then run
            whole (task, seed) subjects first (:func:`subject_order`).
        stale_claim_s: Another process's claim whose heartbeat is older than this is taken over.
        progress: Show a progress bar across cells.
        on_outcome: Called with each outcome as soon as its cell ends.
        replace_grid: Make the store's grid ``spec``'s even where it drops cells (see
            :func:`~transmask_gym.sweep.store.init_store`).

    Returns:
        The summary of this invocation.

    Raises:
        ValueError: For an unknown backend or a non-positive ``workers`` / ``max_cells`` /
            ``budget_s``.
    """
    if backend not in BACKENDS:
        raise ValueError(f"Unknown backend {backend!r}; choose one of {list(BACKENDS)}.")
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}.")
    if max_cells is not None and max_cells < 1:
        raise ValueError(f"max_cells must be >= 1 (or None for all), got {max_cells}.")
    if budget_s is not None and budget_s <= 0:
        raise ValueError(f"budget_s must be > 0 seconds (or None for no limit), got {budget_s}.")
    deadline = None if budget_s is None else time.monotonic() + budget_s
    out_dir = Path(out_dir)
    store = Path(store) if store is not None else None
    cells_dir = out_dir / CELLS_DIR
    cells_dir.mkdir(parents=True, exist_ok=True)
    atomic_write_json(out_dir / SPEC_FILE, spec.to_dict())
    if store is not None:
        init_store(store, spec, replace_grid=replace_grid)
        _adopt_records(spec, cells_dir, store)
    statuses = plan_sweep(spec, out_dir, store)
    todo = [status.cell for status in statuses if status.state is not CellState.DONE]
    summary = SweepSummary(total=len(statuses), skipped=len(statuses) - len(todo))
    if budget_s is not None:
        todo = subject_order(todo)
    if max_cells is not None:
        todo = todo[:max_cells]
    summary.not_run = summary.total - summary.skipped - len(todo)
    if not todo:
        return summary
    claims_dir = (store if store is not None else out_dir) / CLAIMS_DIR

    def is_done(cell: SweepCell) -> bool:
        if store is None:
            return cell_status(cell, cells_dir).state is CellState.DONE
        return record_status(cell, store, spec.version).state is CellState.DONE

    def run_phases(heartbeat: Heartbeat) -> Iterator[CellOutcome]:
        # BC cells (phase 0) before RL cells (phase 1), which may warm-start from them.
        for phase in sorted({cell.phase for cell in todo}):
            dispatcher = _Dispatcher(
                [cell for cell in todo if cell.phase == phase],
                claims_dir,
                heartbeat,
                deadline=deadline,
                is_done=is_done,
                stale_after_s=stale_claim_s,
            )
            if backend == "ray":
                yield from _run_ray_dispatched(
                    dispatcher, cells_dir, spec.version, address, ray_options
                )
            else:
                yield from _run_local(dispatcher, cells_dir, workers, spec.version)
            summary.claimed_elsewhere += dispatcher.claimed_elsewhere
            summary.skipped += dispatcher.done_elsewhere
            summary.out_of_time |= dispatcher.out_of_time

    with (
        Heartbeat(interval_s=min(30.0, stale_claim_s / 4)) as heartbeat,
        cell_progress(len(todo), enabled=bars_enabled(progress)) as advance,
    ):
        try:
            for outcome in run_phases(heartbeat):
                if outcome.ok and store is not None:
                    _copy_record(cells_dir, store, outcome.cell_id)
                summary.outcomes.append(outcome)
                advance(outcome)
                if on_outcome is not None:
                    on_outcome(outcome)
        finally:
            summary.not_run = summary.total - summary.skipped - len(summary.outcomes)
    return summary
