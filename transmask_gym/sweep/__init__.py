"""Benchmark sweeps: a YAML grid -> cells -> a resumable runner (local or Ray) -> the report.

- :func:`load_sweep` / :class:`SweepSpec` / :class:`SweepSpecError` (:mod:`.spec`).
- :class:`Cell` / :func:`cell_status` (:mod:`.cells`); :func:`expand_cells` (:mod:`.spec`).
- :func:`run_sweep` / :class:`SweepSummary` (:mod:`.runner`; the Ray backend in
  :mod:`.ray_backend`).
- :func:`write_report` (:mod:`.report`; tables from :mod:`.results`, statistics from
  :mod:`.stats`, figures from :mod:`.plots`).
- :class:`SweepArgs` / :class:`ReportArgs`: the ``sweep`` and ``report`` subcommands' options
  (:mod:`.commands`; from Python: :func:`transmask_gym.cli.sweep_main` / ``report_main``).
"""

from transmask_gym.sweep.cells import Cell, CellState, CellStatus, cell_status
from transmask_gym.sweep.commands import ReportArgs, SweepArgs
from transmask_gym.sweep.report import ReportFiles, write_report
from transmask_gym.sweep.runner import SweepSummary, run_sweep
from transmask_gym.sweep.spec import SweepSpec, SweepSpecError, expand_cells, load_sweep

__all__ = [
    "Cell",
    "CellState",
    "CellStatus",
    "ReportArgs",
    "ReportFiles",
    "SweepArgs",
    "SweepSpec",
    "SweepSpecError",
    "SweepSummary",
    "cell_status",
    "expand_cells",
    "load_sweep",
    "run_sweep",
    "write_report",
]
