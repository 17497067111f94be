"""The progress display across the cells of a sweep (rich).

- :func:`cell_progress`: a context manager yielding ``advance(outcome)``, which moves a bar on by
  one cell and logs the cell's result line.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator

from transmask_gym.sweep.execute import CellOutcome

__all__ = ["cell_progress"]


@contextlib.contextmanager
def cell_progress(total: int, *, enabled: bool = True) -> Iterator[Callable[[CellOutcome], None]]:
    """Shows a bar over ``total`` cells with counts of finished and failed ones.

    Args:
        total: Cells to run in this invocation.
        enabled: ``False`` prints a plain line per cell instead of the bar (for logs).

    Yields:
        ``advance(outcome)``: call once per finished cell.
    """
    counts = {"ok": 0, "failed": 0}
    if not enabled:

        def line(outcome: CellOutcome) -> None:
            counts["ok" if outcome.ok else "failed"] += 1
            done = counts["ok"] + counts["failed"]
            state = f"done ({outcome.wall_time_s:.1f} s)" if outcome.ok else "FAILED"
            print(
                f"[{done}/{total}] {outcome.cell_id}: {state} {outcome.error}".rstrip(), flush=True
            )

        yield line
        return

    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    columns = (
        TextColumn("[bold]sweep"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[status]}"),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
    )
    with Progress(*columns) as bar:
        task = bar.add_task("cells", total=total, status="")

        def advance(outcome: CellOutcome) -> None:
            counts["ok" if outcome.ok else "failed"] += 1
            if outcome.ok:
                bar.console.log(f"[green]done[/] {outcome.cell_id} ({outcome.wall_time_s:.1f} s)")
            else:
                bar.console.log(f"[red]failed[/] {outcome.cell_id}: {outcome.error}")
            status = f"ok {counts['ok']} failed {counts['failed']}"
            bar.update(task, advance=1, status=status)

        yield advance
