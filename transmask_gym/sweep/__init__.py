"""Benchmark sweeps: a YAML grid -> cells -> a resumable runner (local or Ray) -> the report.

- :func:`load_sweep` / :class:`SweepSpec` / :class:`SweepSpecError` (:mod:`.spec`).
- :class:`Cell` / :func:`expand_cells` / :func:`cell_status` (:mod:`.cells`).
- :func:`run_sweep` / :class:`SweepSummary` (:mod:`.runner`; the Ray backend in
  :mod:`.ray_backend`).
- :func:`write_report` (:mod:`.report`; tables from :mod:`.results`, statistics from
  :mod:`.stats`, figures from :mod:`.plots`).
- :func:`sweep_main` / :func:`report_main`: the ``sweep`` and ``report`` subcommands
  (:mod:`.commands`).
"""

from transmask_gym.sweep.cells import Cell, CellState, CellStatus, cell_status, expand_cells
from transmask_gym.sweep.commands import report_main, sweep_main
from transmask_gym.sweep.report import ReportFiles, write_report
from transmask_gym.sweep.runner import SweepSummary, run_sweep
from transmask_gym.sweep.spec import SweepSpec, SweepSpecError, load_sweep

__all__ = [
    "Cell",
    "CellState",
    "CellStatus",
    "ReportFiles",
    "SweepSpec",
    "SweepSpecError",
    "SweepSummary",
    "cell_status",
    "expand_cells",
    "load_sweep",
    "report_main",
    "run_sweep",
    "sweep_main",
    "write_report",
]
