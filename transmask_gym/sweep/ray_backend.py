"""The Ray backend: one remote task per cell, on a local Ray or a cluster (``ray.init(address)``).

- :func:`run_ray`: runs cells as Ray tasks and yields their outcomes as they finish.

Ray is an optional dependency (``pip install "transmask-gym[ray]"``). A task runs its cell in a
temporary directory on whichever node it lands and returns the cell's files; the driver writes
them into the sweep directory, ``result.json`` last and each one atomically. So the nodes need no
shared file system, and a killed driver loses only the cells still in flight. Each distinct
demonstration set is collected by one task before the cells start (a node's cache is then warm;
without a shared file system another node collects the set again for itself). A cell that reads
other cells' directories (``cell.inputs``: an RL cell's warm-start BC cell) gets their files
shipped with it, written into its temporary sweep directory before it runs.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

from transmask_gym.atomic import atomic_path
from transmask_gym.sweep.cells import RESULT_FILE, SweepCell
from transmask_gym.sweep.execute import (
    CellOutcome,
    clear_stale,
    execute_cell,
    first_cell_per_demo_set,
    prepare_demos,
    record_failure,
)

__all__ = ["run_ray"]


def _import_ray() -> Any:
    # Ray >= 2.43 re-creates a driver started by `uv run` on its workers by running `uv run` in
    # a copy of the working directory, which builds a fresh environment without Ray's extra
    # (workers then die with "No module named 'ray'"). Workers use this interpreter instead;
    # set RAY_ENABLE_UV_RUN_RUNTIME_ENV=1 to opt back in. Ray reads the variable when it is first
    # imported, so a program that imports Ray itself must set it before.
    os.environ.setdefault("RAY_ENABLE_UV_RUN_RUNTIME_ENV", "0")
    try:
        import ray
    except ImportError as error:
        raise ImportError(
            'The Ray backend needs Ray; install it with `pip install "transmask-gym[ray]"` (or '
            "`uv sync --extra ray`), or use the local backend."
        ) from error
    return ray


def _cell_files(directory: Path) -> dict[str, bytes]:
    return {
        str(path.relative_to(directory)): path.read_bytes()
        for path in sorted(directory.rglob("*"))
        if path.is_file()
    }


def _run_cell_task(
    cell: SweepCell,
    inputs: Mapping[str, Mapping[str, bytes]] | None = None,
    sweep_version: int = 1,
) -> tuple[CellOutcome, dict[str, bytes]]:
    """Runs on a Ray worker: the cell in a temporary directory, then its files as bytes.

    ``inputs``: cell id to the files of a cell this one reads, written next to it first.
    """
    with tempfile.TemporaryDirectory(prefix="transmask-sweep-") as scratch:
        for cell_id, files in (inputs or {}).items():
            for name, data in files.items():
                target = Path(scratch) / cell_id / name
                target.parent.mkdir(parents=True, exist_ok=True)
                target.write_bytes(data)
        outcome = execute_cell(cell, scratch, sweep_version)
        files = _cell_files(Path(scratch) / cell.cell_id)
    return outcome, files


def _store(files: Mapping[str, bytes], directory: Path) -> None:
    """Writes a cell's files atomically, ``result.json`` last (it marks the cell done)."""
    for name in sorted(files, key=lambda name: name == RESULT_FILE):
        with atomic_path(directory / name) as temporary:
            temporary.write_bytes(files[name])


def run_ray(
    cells: Sequence[SweepCell],
    cells_dir: Path,
    *,
    address: str | None = None,
    init_options: Mapping[str, Any] | None = None,
    num_cpus_per_cell: float = 1.0,
    sweep_version: int = 1,
) -> Iterator[CellOutcome]:
    """Runs cells as Ray tasks; yields each outcome when its task ends.

    Uses the Ray instance this process already started, or starts one with
    ``ray.init(address=address)`` (``None``: a new local instance; ``"auto"`` or
    ``"ray://host:10001"``: a cluster) and shuts it down at the end.

    Args:
        cells: The cells to run.
        cells_dir: The sweep's ``cells`` directory on the driver.
        address: The Ray cluster address.
        init_options: Further ``ray.init`` keywords (e.g. ``num_cpus=1`` for a small local Ray).
        num_cpus_per_cell: CPUs Ray reserves per task (torch uses as many threads).
        sweep_version: The sweep file's declared ``version``, written into each record.

    Yields:
        One outcome per cell, in the order they finish.

    Raises:
        ImportError: When Ray is not installed, with the install command.
    """
    ray = _import_ray()
    started_here = not ray.is_initialized()
    if started_here:
        ray.init(address=address, **dict(init_options or {}))
    collect = ray.remote(num_cpus=num_cpus_per_cell, max_retries=0)(prepare_demos)
    task = ray.remote(num_cpus=num_cpus_per_cell, max_retries=0)(_run_cell_task)
    in_flight: dict[Any, SweepCell] = {}
    try:
        # Each demonstration set once first: two tasks collecting one set on one node would race
        # on its cache directory. A set that fails fails its cells.
        first = first_cell_per_demo_set(cells)
        collecting = {collect.remote(cell): key for key, cell in first.items()}
        broken: dict[str, str] = {}
        for ref, key in collecting.items():
            try:
                ray.get(ref)
            except ray.exceptions.RayError as error:
                broken[key] = f"collecting its demonstrations failed: {error}"
        for cell in cells:
            if cell.demo_key in broken:
                yield record_failure(cell, cells_dir, broken[cell.demo_key])
            else:
                inputs = {i: _cell_files(cells_dir / i) for i in cell.inputs}
                in_flight[task.remote(cell, inputs, sweep_version)] = cell
        while in_flight:
            ready, _ = ray.wait(list(in_flight), num_returns=1)
            cell = in_flight.pop(ready[0])
            try:
                outcome, files = ray.get(ready[0])
            except ray.exceptions.RayError as error:
                yield record_failure(cell, cells_dir, f"the Ray task failed: {error}")
                continue
            _store(files, clear_stale(cell, cells_dir))
            yield outcome
    finally:
        for ref in in_flight:
            ray.cancel(ref, force=True)
        if started_here:
            ray.shutdown()
