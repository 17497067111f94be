"""The ``sweep`` and ``report`` subcommands of ``transmask-gym``: their options and what they run.

- :class:`SweepArgs` / :func:`run_sweep_args`: ``transmask-gym sweep FILE --out DIR``.
- :class:`ReportArgs` / :func:`run_report_args`: ``transmask-gym report DIR``.

The options are generated from the dataclasses by :mod:`transmask_gym.cli` like every other
subcommand's. Errors a user can fix (a bad sweep file, a missing directory, no Ray) are raised as
``ValueError`` / ``FileNotFoundError``, which the command prints as one line with status 2;
failed cells give status 1 (their tracebacks are in ``cells/<cell_id>/error.json``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from transmask_gym.sweep.report import write_report
from transmask_gym.sweep.runner import run_sweep
from transmask_gym.sweep.spec import load_sweep

__all__ = [
    "ReportArgs",
    "SweepArgs",
    "parse_duration",
    "run_report_args",
    "run_sweep_args",
]


@dataclass
class SweepArgs:
    """Options of ``transmask-gym sweep``.

    Attributes:
        file: The YAML sweep file.
        out: The sweep directory (default ``results/<sweep name>``): policies, results, logs.
        store: The tracked results store (default ``benchmarks/results/<sweep name>``;
            ``none``: none, the sweep directory alone says what is done).
        budget: Start no cell after this long (``2h``, ``90m``, ``600s``); whole (task, seed)
            subjects run first.
        workers: Cells run at once by the local backend (1: in this process).
        backend: ``local`` or ``ray``.
        address: Ray cluster address for ``ray.init(address=...)``.
        set: ``KEY.PATH=VALUE`` overrides of the sweep file.
        max_cells: Run at most this many cells now.
        progress: Show the progress bar across cells.
        report: Write the report when the sweep ends.
        replace_grid: Make the store's grid this run's even where it drops cells.
    """

    file: str = field(
        default="",
        metadata={"help": "The YAML sweep file (see benchmarks/sweeps/).", "positional": True},
    )
    out: str | None = field(
        default=None,
        metadata={"help": "The sweep directory: cells/, sweep.json, report/ (results/<name>)."},
    )
    store: str | None = field(
        default=None,
        metadata={
            "help": "The results store that says what is done and keeps each finished cell's "
            "record (benchmarks/results/<name>; none: no store)."
        },
    )
    budget: str | None = field(
        default=None,
        metadata={"help": "Start no cell after this long, e.g. 2h, 90m, 600s (running cells end)."},
    )
    workers: int = field(default=1, metadata={"help": "Cells run at once by the local backend."})
    backend: str = field(default="local", metadata={"help": "Where cells run: local or ray."})
    address: str | None = field(
        default=None,
        metadata={"help": "Ray cluster address, e.g. auto or ray://host:10001 (a local Ray)."},
    )
    set: tuple[str, ...] = field(
        default=(),
        metadata={
            "help": "Overrides of the sweep file, YAML values: --set settings.epochs=20 "
            "'grid.seeds=[0]'."
        },
    )
    max_cells: int | None = field(
        default=None, metadata={"help": "Run at most this many cells now (the rest stay pending)."}
    )
    progress: bool = field(default=True, metadata={"help": "Show the progress bar across cells."})
    report: bool = field(default=False, metadata={"help": "Write the report when the sweep ends."})
    replace_grid: bool = field(
        default=False,
        metadata={
            "help": "Make the store's grid this run's even where it drops cells (their records "
            "stay, outside the tables); by default a narrower run keeps the wider grid."
        },
    )


@dataclass
class ReportArgs:
    """Options of ``transmask-gym report``.

    Attributes:
        directory: A results store or a sweep directory.
        out: Where to write the report (default ``DIR/report``).
    """

    directory: str = field(
        default="",
        metadata={
            "help": "A results store (benchmarks/results/<name>) or a sweep directory (--out).",
            "positional": True,
        },
    )
    out: str | None = field(default=None, metadata={"help": "Where to write (DIR/report)."})


def run_sweep_args(args: SweepArgs) -> int:
    """Runs the sweep; returns 0, or 1 when a cell failed.

    Raises:
        ValueError: For a bad sweep file or option, or a Ray backend without Ray installed.
    """
    spec = load_sweep(args.file, args.set)
    out = args.out if args.out is not None else f"results/{spec.name}"
    store = args.store if args.store is not None else f"benchmarks/results/{spec.name}"
    try:
        summary = run_sweep(
            spec,
            out,
            store=None if store.lower() == "none" else store,
            budget_s=None if args.budget is None else parse_duration(args.budget),
            workers=args.workers,
            backend=args.backend,
            address=args.address,
            max_cells=args.max_cells,
            progress=args.progress,
            replace_grid=args.replace_grid,
        )
    except ImportError as error:
        raise ValueError(str(error)) from error
    print(f"{summary.describe()} -> {out}" + ("" if store.lower() == "none" else f", {store}"))
    if args.report:
        run_report_args(ReportArgs(directory=out if store.lower() == "none" else store))
    return 1 if summary.failed else 0


def parse_duration(text: str) -> float:
    """Seconds in a duration such as ``2h``, ``90m``, ``45s``, ``1.5h`` or ``600``.

    Raises:
        ValueError: For anything else, with the accepted forms.

    Example:
        >>> parse_duration("2h"), parse_duration("90m"), parse_duration("600")
        (7200.0, 5400.0, 600.0)
    """
    units = {"h": 3600.0, "m": 60.0, "s": 1.0}
    value = text.strip().lower()
    scale = units.get(value[-1:], None) if value else None
    number = value[:-1] if scale is not None else value
    try:
        seconds = float(number) * (scale or 1.0)
    except ValueError:
        seconds = -1.0
    if not seconds > 0:
        raise ValueError(
            f"--budget {text!r}: expected a positive duration such as 2h, 90m, 600s or 600."
        )
    return seconds


def run_report_args(args: ReportArgs) -> int:
    """Writes the report of a sweep directory; returns 0.

    Raises:
        FileNotFoundError: When the directory holds no sweep.
        ValueError: When no cell has finished.
    """
    files = write_report(args.directory, args.out)
    print(f"report -> {files.markdown} ({files.csv.name} and {len(files.figures)} figures)")
    return 0
