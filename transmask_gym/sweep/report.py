"""The paper-style report of a sweep directory: CSV, Markdown tables, ANOVA and figures.

- :class:`ReportFiles`: the paths a report wrote.
- :func:`table1_markdown`: the paper's Table 1 shape: method rows, ``<state type> <HEAD> ID/OOD``
  columns, mean ± std over seeds of the per-seed task average, with a 95 % t-interval.
- :func:`per_task_markdown`: the same numbers for each task (what the paper's figures show).
- :func:`anova_markdown`: repeated-measures ANOVA across methods per split (F, p).
- :func:`write_report`: writes ``cells.csv``, ``report.md`` and the PNGs into ``DIR/report/``;
  its per-factor table (:mod:`~transmask_gym.sweep.factors`) and power table
  (:mod:`~transmask_gym.sweep.power`) cover any list of splits; RL cells add ``rl_curves.csv``,
  their tables and learning curves (:mod:`~transmask_gym.sweep.rl_report`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from transmask_gym.atomic import atomic_write_text
from transmask_gym.sweep.cells import CellState
from transmask_gym.sweep.factors import expert_frame, factor_markdown
from transmask_gym.sweep.markdown import markdown_table as _markdown_table
from transmask_gym.sweep.plots import plot_importance_heatmap, plot_success_bars
from transmask_gym.sweep.power import power_markdown
from transmask_gym.sweep.results import (
    SweepResults,
    identical_splits,
    importance_frame,
    load_results,
    success_frame,
)
from transmask_gym.sweep.rl_report import rl_curve_frame, rl_report_sections
from transmask_gym.sweep.stats import (
    Summary,
    common_subjects,
    repeated_measures_anova,
    seed_means,
    summarize,
)
from transmask_gym.sweep.tuning import search_grid, training_budget_sentence, tuning_markdown

__all__ = [
    "REPORT_DIR",
    "ReportFiles",
    "anova_markdown",
    "per_task_markdown",
    "table1_markdown",
    "write_report",
]

REPORT_DIR = "report"
_VARIANT = ["state_type", "head", "n_demos"]


@dataclass
class ReportFiles:
    """What :func:`write_report` wrote.

    Attributes:
        csv: One row per finished cell x split.
        markdown: The report.
        figures: The PNGs (success bars, importance heat-maps).
    """

    csv: Path
    markdown: Path
    figures: list[Path] = field(default_factory=list)


def _label(state_type: str, head: str, split: str) -> str:
    return f"{state_type} {head.upper()} {split.upper()}"


def _ordered(values: pd.Series, order: Sequence[object]) -> list[object]:
    present = set(values)
    return [value for value in order if value in present]


def _select(rows: pd.DataFrame, where: Mapping[str, object]) -> pd.DataFrame:
    keep = pd.Series(True, index=rows.index)
    for column, value in where.items():
        keep &= rows[column] == value
    return rows[keep]


def _summary_table(
    frame: pd.DataFrame,
    methods: Sequence[str],
    columns: Sequence[tuple[str, Mapping[str, object]]],
    summarize_rows: Callable[[pd.DataFrame], Summary],
    text_columns: Mapping[str, str] | None = None,
) -> str:
    """Method rows; one column per (label, column values its rows have); best mean in bold.

    ``text_columns``: further columns (label to the text every row shows there), e.g. a split
    that is "same as id by construction".

    A method whose cells trained on a mix of tables is labelled ``"<method> (trained on both
    tables: wood+marble)"``.
    """
    marks = _table_mix_marks(frame)
    cells: dict[tuple[str, str], Summary | None] = {}
    for label, where in columns:
        for method in methods:
            rows = _select(frame, {"method": method, **where})
            cells[(method, label)] = summarize_rows(rows) if len(rows) else None
    best = {}
    for label, _ in columns:
        means = [s.mean for m in methods if (s := cells[(m, label)]) is not None]
        # Nothing is best when every method has the same mean.
        best[label] = max(means) if len(set(means)) > 1 else math.nan
    body = []
    for method in methods:
        row = [method + marks.get(method, "")]
        for label, _ in columns:
            summary = cells[(method, label)]
            if summary is None:
                row.append("–")
                continue
            text = summary.format(bounds=(0.0, 1.0))
            if summary.mean == best[label]:
                mean_text = f"{summary.mean:.2f}"
                text = text.replace(mean_text, f"**{mean_text}**", 1)
            row.append(text)
        row += list((text_columns or {}).values())
        body.append(row)
    header = ["method", *(label for label, _ in columns), *(text_columns or {})]
    return _markdown_table(header, body)


def _table_mix_marks(frame: pd.DataFrame) -> dict[str, str]:
    """Method to its row-label suffix when its demonstrations came from a mix of tables."""
    if "table_mix" not in frame:
        return {}
    marks = {}
    for method, rows in frame.groupby("method", sort=False):
        mixes = sorted({str(m) for m in rows["table_mix"] if isinstance(m, str) and m})
        if mixes:
            marks[str(method)] = f" (trained on both tables: {', '.join(mixes)})"
    return marks


def _over_seeds(rows: pd.DataFrame) -> Summary:
    """Per seed, average the tasks; then mean ± std and t-interval over the seeds."""
    return summarize(seed_means(rows, ["method"])["success_rate"].to_numpy())


def table1_markdown(
    frame: pd.DataFrame,
    methods: Sequence[str],
    heads: Sequence[str],
    identical: Mapping[tuple[str, str], str] | None = None,
) -> str:
    """The paper's Table 1 for one demo count: success averaged over the tasks.

    Args:
        frame: Success rows of one demo count.
        methods: Row order.
        heads: Column order of the heads.
        identical: ``(state_type, split)`` to the split it repeats by construction (not
            evaluated; its column says so).

    Returns:
        A Markdown table; cells read ``mean ± std [95 % CI]`` over seeds.
    """
    columns: list[tuple[str, Mapping[str, object]]] = []
    for state_type in dict.fromkeys(frame["state_type"]):
        for head in _ordered(frame["head"], heads):
            for split in dict.fromkeys(frame["split"]):
                where = {"state_type": state_type, "head": head, "split": split}
                columns.append((_label(state_type, str(head), split), where))
    text = {
        _label(state, str(head), split): f"same as {twin} by construction"
        for (state, split), twin in (identical or {}).items()
        if state in set(frame["state_type"])
        for head in _ordered(frame["head"], heads)
    }
    return _summary_table(frame, methods, columns, _over_seeds, text)


def per_task_markdown(frame: pd.DataFrame, methods: Sequence[str]) -> str:
    """Per task and split (one state type, head and demo count): mean ± std over seeds."""
    columns: list[tuple[str, Mapping[str, object]]] = []
    for task in dict.fromkeys(frame["task"]):
        for split in dict.fromkeys(frame["split"]):
            columns.append((f"{task} {split.upper()}", {"task": task, "split": split}))
    return _summary_table(
        frame, methods, columns, lambda rows: summarize(rows["success_rate"].to_numpy())
    )


def anova_markdown(frame: pd.DataFrame, methods: Sequence[str]) -> str:
    """Repeated-measures ANOVA across methods for every state type, head, demo count and split."""
    rows = []
    for (state_type, head, n_demos), variant in frame.groupby(_VARIANT, sort=False):
        for split, subset in variant.groupby("split", sort=False):
            subset = subset[subset["method"].isin(methods)]
            result = repeated_measures_anova(subset)
            rows.append(
                [
                    _label(str(state_type), str(head), str(split)),
                    str(n_demos),
                    ", ".join(result.methods),
                    str(result.n_subjects),
                    result.format(),
                ]
            )
    header = ["columns", "demos", "methods", "subjects (task, seed)", "AnovaRM: success ~ method"]
    return _markdown_table(header, rows)


def _status_markdown(results: SweepResults) -> str:
    counts = {state: 0 for state in CellState}
    for status in results.statuses:
        counts[status.state] += 1
    line = ", ".join(f"{counts[state]} {state.value}" for state in CellState)
    problems = [s for s in results.statuses if s.state is not CellState.DONE]
    text = f"Cells: {len(results.statuses)} in the grid: {line}."
    if problems:
        rows = [[s.cell.cell_id, s.state.value, s.reason.replace("|", "/")] for s in problems]
        text += "\n\n" + _markdown_table(["cell", "state", "reason"], rows)
    return text


def _wall_time_markdown(frame: pd.DataFrame) -> str:
    cells = frame.drop_duplicates("cell_id")
    rows = [[row.cell_id, f"{row.wall_time_s:.1f}"] for row in cells.itertuples()]
    total = cells["wall_time_s"].sum()
    summary = (
        f"Wall time per cell: mean {cells['wall_time_s'].mean():.1f} s, min "
        f"{cells['wall_time_s'].min():.1f} s, max {cells['wall_time_s'].max():.1f} s; "
        f"{total:.0f} s summed over {len(cells)} cells."
    )
    return summary + "\n\n" + _markdown_table(["cell", "wall time (s)"], rows)


def _auroc_markdown(
    frame: pd.DataFrame, methods: Sequence[str], column: str = "auroc"
) -> str | None:
    cells = frame.drop_duplicates("cell_id")
    if column not in cells or cells[column].notna().sum() == 0:
        return None
    cells = cells[cells[column].notna()]
    columns = [(str(task), {"task": task}) for task in dict.fromkeys(cells["task"])]
    table = _summary_table(
        cells.assign(success_rate=cells[column].astype(float)),
        [m for m in methods if m in set(cells["method"])],
        columns,
        lambda rows: summarize(rows["success_rate"].to_numpy()),
    )
    return table


def _informative_sections(frame: pd.DataFrame, methods: Sequence[str]) -> list[str]:
    """AUROC over the elements that vary in the demonstrations, and over whole groups."""
    element = _auroc_markdown(frame, methods, "informative.auroc")
    group = _auroc_markdown(frame, methods, "informative.group_auroc")
    if element is None and group is None:
        return []
    cells = frame.drop_duplicates("cell_id")
    left_out = cells.dropna(subset=["informative.n_constant"]).groupby("task")[
        "informative.n_constant"
    ]
    counts = ", ".join(
        f"{task}: {int(low)}" + ("" if low == high else f"–{int(high)}")
        for task, (low, high) in left_out.agg(["min", "max"]).iterrows()
    )
    sections = [
        "## Mask read-out over the informative elements",
        "Elements whose standard deviation over the training demonstrations is at most "
        f"{cells['informative.tol'].dropna().iloc[0]:g} carry no signal for the mask and are "
        f"left out of this AUROC (the layout stays the ground truth). Left out per task: {counts}.",
    ]
    if element is not None:
        sections += ["Element AUROC over the informative elements:", element]
    if group is not None:
        sections += ["Group AUROC (mean importance of each group's informative elements):", group]
    return sections


def _left_out_sentence(left_out: Sequence[str]) -> str:
    """The averages' caveat when some (task, seed) pairs lack a method (a sweep not finished)."""
    if not left_out:
        return ""
    return (
        "Averages are over the (task, seed) pairs that every method has; left out: "
        + "; ".join(left_out)
        + "."
    )


def _factor_sections(results: SweepResults, frame: pd.DataFrame, methods: list[str]) -> list[str]:
    """The per-factor table per variant and the power table (the comparisons' resolution)."""
    splits = list(results.spec.settings.splits)
    expert = expert_frame(results)
    sections = [
        "## Per factor: success per split and its change against ID",
        "Each entry: mean ± std over seeds of the per-seed task average; off ID, (Δ: the same of "
        "split − ID per task and seed). The expert row is the scripted expert on the same "
        "episodes: the ceiling.",
    ]
    for (state_type, head, n_demos), variant in frame.groupby(_VARIANT, sort=False):
        compared, left_out = common_subjects(variant, methods)
        sections.append(f"### {state_type} state, {str(head).upper()} head, {n_demos} demos")
        if left_out:
            sections.append(_left_out_sentence(left_out))
        sections.append(factor_markdown(compared, expert, methods, splits))
    sections += [
        "## Power: the smallest difference each comparison could detect",
        "Each method against the first one, per split. MDD at p < 0.05 (two-sided) with power "
        "0.8: the two-proportion z-test over all episodes (optimistic: ignores seed-to-seed "
        "variance) and the paired t-test over (task, seed) subjects (the design's own test; uses "
        "the observed sd of the paired differences).",
        power_markdown(frame, methods),
    ]
    return sections


def write_report(directory: str | Path, out: str | Path | None = None) -> ReportFiles:
    """Writes the report of a sweep directory.

    Args:
        directory: The sweep directory (``--out`` of ``transmask-gym sweep``).
        out: Where to write (default ``DIR/report``).

    Returns:
        The files written.

    Raises:
        FileNotFoundError: When ``directory`` is not a sweep directory.
        ValueError: When no cell of the sweep has finished yet.
    """
    results = load_results(directory)
    out_dir = Path(out) if out is not None else results.directory / REPORT_DIR
    out_dir.mkdir(parents=True, exist_ok=True)
    frame = success_frame(results)
    rl_sections, rl_figures = rl_report_sections(results, out_dir)
    if frame.empty and not rl_sections:
        raise ValueError(
            f"No cell of {results.directory} has finished yet; run the sweep first.\n"
            + _status_markdown(results)
        )
    spec = results.spec
    methods = [m for m in spec.grid.methods if m in set(frame["method"])]
    heads = list(spec.grid.heads)
    files = ReportFiles(csv=out_dir / "cells.csv", markdown=out_dir / "report.md")
    atomic_write_text(files.csv, frame.to_csv(index=False))
    if rl_sections:
        atomic_write_text(out_dir / "rl_curves.csv", rl_curve_frame(results).to_csv(index=False))
    if frame.empty:  # only RL cells have finished
        files.figures += rl_figures
        sections = [f"# Sweep report: {spec.name}", _status_markdown(results), *rl_sections]
        sections += ["## Figures", "\n".join(f"- ![{p.stem}]({p.name})" for p in files.figures)]
        atomic_write_text(files.markdown, "\n\n".join(sections) + "\n")
        return files

    settings = spec.settings
    rollouts = f"{settings.n_rollouts} rollouts per split"
    grid = search_grid(settings.experiment, settings.epochs)
    overrides = {m: settings.method_overrides[m] for m in methods if m in settings.method_overrides}
    budget = training_budget_sentence(grid, settings.epochs, overrides)
    sections = [
        f"# Sweep report: {spec.name}",
        _status_markdown(results),
    ]
    for n_demos, by_demos in frame.groupby("n_demos", sort=True):
        compared, left_out = common_subjects(by_demos, methods)
        tasks = ", ".join(dict.fromkeys(compared["task"]))
        seeds = sorted(set(compared["seed"]))
        sections += [
            f"## Table 1: success rate averaged over the tasks ({n_demos} demos)",
            f"Tasks: {tasks}. Seeds: {seeds}. Training: {budget}; {rollouts}. Each entry: "
            "mean ± std over seeds of the per-seed task average [95 % CI, t-distribution over "
            "seeds, clipped to [0, 1]]; the best mean per column in bold."
            + (" " + _left_out_sentence(left_out) if left_out else ""),
            table1_markdown(compared, methods, heads, identical_splits(results)),
        ]
        for state_type, by_state in by_demos.groupby("state_type", sort=False):
            path = out_dir / f"success__{state_type}__n{n_demos}.png"
            files.figures.append(
                plot_success_bars(
                    by_state,
                    path,
                    methods=methods,
                    heads=_ordered(by_state["head"], heads),  # type: ignore[arg-type]
                    splits=list(settings.splits),
                    title=f"{spec.name}: {state_type} state, {n_demos} demos",
                )
            )
    sections.append("## Per task (mean ± std over seeds [95 % CI])")
    for (state_type, head, n_demos), variant in frame.groupby(_VARIANT, sort=False):
        sections += [
            f"### {state_type} state, {str(head).upper()} head, {n_demos} demos",
            per_task_markdown(variant, methods),
        ]
    if grid is not None:
        sections += [
            "## Validation search: the lr and epochs each method's cells chose",
            f"Every method gets the same search ({budget}); the evaluation splits never steer "
            "it. Each cell's points and held-out errors are in its `result.json` (`tuning`).",
            tuning_markdown(frame, methods),
        ]
    sections += _factor_sections(results, frame, methods)
    sections += [
        "## Repeated-measures ANOVA across methods",
        "statsmodels `AnovaRM`, dependent variable: success rate; within factor: method; "
        "subjects: (task, seed) pairs that have every method.",
        anova_markdown(frame, methods),
    ]
    auroc = _auroc_markdown(frame, methods)
    if auroc is not None:
        sections += [
            "## Mask read-out: AUROC of the importance against the relevant elements",
            auroc,
        ]
    sections += _informative_sections(frame, methods)
    importance = importance_frame(results)
    for (task, state_type, head, n_demos), rows in importance.groupby(
        ["task", *_VARIANT], sort=False
    ):
        path = out_dir / f"importance__{task}__{state_type}__{head}__n{n_demos}.png"
        title = f"{task}: mask importance per group ({head.upper()}, {n_demos} demos)"
        files.figures.append(plot_importance_heatmap(rows, path, title=title))
    sections += rl_sections
    files.figures += rl_figures
    sections += ["## Wall time", _wall_time_markdown(frame)]
    sections += [
        "## Figures",
        "\n".join(f"- ![{p.stem}]({p.name})" for p in files.figures),
    ]
    atomic_write_text(files.markdown, "\n\n".join(sections) + "\n")
    return files
