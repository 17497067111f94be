"""The report's figures: success bars like the paper's result figures, and importance heat-maps.

- :func:`plot_success_bars`: per task, methods side by side, one row per split and one column per
  head; bars are the mean over seeds with the standard deviation as error bars; a last group
  ``mean`` is the average over tasks (Table 1's protocol).
- :func:`plot_importance_heatmap`: one scene's mask importance per state group (objects as
  columns, methods as rows, mean over seeds), relevant groups marked.

Figures use :class:`matplotlib.figure.Figure` (no pyplot state) and are written with the
extractor's :func:`~transmask_gym.masking.plotting.write_figure_atomically`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from transmask_gym.masking.plotting import write_figure_atomically
from transmask_gym.sweep.stats import seed_means

__all__ = ["plot_importance_heatmap", "plot_success_bars"]

_MEAN_GROUP = "mean"


def _bar_stats(frame: pd.DataFrame, methods: Sequence[str], tasks: Sequence[str]) -> np.ndarray:
    """``(2, methods, tasks + 1)``: mean and std over seeds; the last column averages tasks."""
    values = np.full((2, len(methods), len(tasks) + 1), np.nan)
    for i, method in enumerate(methods):
        rows = frame[frame["method"] == method]
        for j, task in enumerate(tasks):
            rates = rows.loc[rows["task"] == task, "success_rate"]
            if len(rates):
                values[0, i, j] = rates.mean()
                values[1, i, j] = rates.std(ddof=1) if len(rates) > 1 else 0.0
        per_seed = seed_means(rows, ["method"])["success_rate"]
        if len(per_seed):
            values[0, i, -1] = per_seed.mean()
            values[1, i, -1] = per_seed.std(ddof=1) if len(per_seed) > 1 else 0.0
    return values


def plot_success_bars(
    frame: pd.DataFrame,
    path: str | Path,
    *,
    methods: Sequence[str],
    heads: Sequence[str],
    splits: Sequence[str],
    title: str,
) -> Path:
    """Grouped bar chart of success rates.

    Args:
        frame: Success rows (one state type and demo count) with ``task``, ``method``, ``head``,
            ``split``, ``seed`` and ``success_rate``.
        path: Output PNG (written atomically).
        methods: Methods in legend order.
        heads: Heads, one column each.
        splits: Splits, one row each.
        title: Figure title.

    Returns:
        The path written.
    """
    tasks = list(dict.fromkeys(frame["task"]))
    groups = [*tasks, _MEAN_GROUP]
    width = 0.8 / max(1, len(methods))
    figure = Figure(
        figsize=(max(6.0, 1.3 * len(groups) * len(heads)), 3.0 * len(splits)), layout="constrained"
    )
    axes = figure.subplots(len(splits), len(heads), squeeze=False, sharey=True)
    colors = [f"C{i}" for i in range(len(methods))]
    for row, split in enumerate(splits):
        for col, head in enumerate(heads):
            axis = axes[row][col]
            subset = frame[(frame["split"] == split) & (frame["head"] == head)]
            stats = _bar_stats(subset, methods, tasks)
            positions = np.arange(len(groups))
            for i, method in enumerate(methods):
                offsets = positions + (i - (len(methods) - 1) / 2) * width
                axis.bar(
                    offsets,
                    np.nan_to_num(stats[0, i]),
                    width,
                    yerr=np.nan_to_num(stats[1, i]),
                    capsize=2,
                    color=colors[i],
                    label=method,
                )
            axis.set_xticks(positions)
            axis.set_xticklabels(groups, rotation=20, ha="right", fontsize=8)
            axis.set_ylim(0.0, 1.05)
            axis.set_title(f"{head.upper()} — {split.upper()}", fontsize=10)
            if col == 0:
                axis.set_ylabel("success rate")
    axes[0][-1].legend(fontsize=8, loc="upper right")
    figure.suptitle(title)
    return write_figure_atomically(figure, path)


def plot_importance_heatmap(frame: pd.DataFrame, path: str | Path, *, title: str) -> Path:
    """Heat-map of the mask's importance per state group (mean over seeds).

    Args:
        frame: :func:`~transmask_gym.sweep.results.importance_frame` rows of one scene, head,
            state type and demo count.
        path: Output PNG (written atomically).
        title: Figure title.

    Returns:
        The path written.

    Raises:
        ValueError: When ``frame`` has no rows.
    """
    if frame.empty:
        raise ValueError("plot_importance_heatmap needs at least one importance row.")
    table = frame.pivot_table(index="method", columns="group", values="importance", aggfunc="mean")
    groups = list(frame.sort_values("order")["group"].drop_duplicates())
    methods = list(dict.fromkeys(frame["method"]))
    table = table.loc[methods, groups]
    relevance = frame.drop_duplicates("group").set_index("group")["relevant"]
    figure = Figure(
        figsize=(max(6.0, 0.7 * len(groups) + 2.5), 1.6 + 0.6 * len(methods)), layout="constrained"
    )
    axis = figure.subplots()
    image = axis.imshow(table.to_numpy(), cmap="viridis", vmin=0.0, vmax=1.0, aspect="auto")
    figure.colorbar(image, ax=axis, fraction=0.04, label="importance (mean over seeds)")
    axis.set_yticks(range(len(methods)))
    axis.set_yticklabels(methods)
    axis.set_xticks(range(len(groups)))
    axis.set_xticklabels(groups, rotation=45, ha="right", fontsize=8)
    for tick, group in zip(axis.get_xticklabels(), groups, strict=True):
        flag = relevance.get(group)
        if flag is not None and not pd.isna(flag):
            tick.set_color("tab:green" if bool(flag) else "tab:red")
    for (i, j), value in np.ndenumerate(table.to_numpy()):
        axis.text(j, i, f"{value:.2f}", ha="center", va="center", fontsize=7, color="white")
    subtitle = "\ngroup labels: green relevant, red irrelevant" if relevance.notna().any() else ""
    axis.set_title(f"{title}{subtitle}", fontsize=9)
    return write_figure_atomically(figure, path)
