"""Learning curves: success rate against environment steps, one line per split.

- :func:`plot_learning_curve`: one run's curve to a PNG.
- :func:`plot_learning_curves`: several runs (e.g. seeds of a method), mean and min-max band.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from transmask_gym.masking.plotting import write_figure_atomically

__all__ = ["plot_learning_curve", "plot_learning_curves"]


def plot_learning_curve(curve: Sequence[Mapping[str, Any]], path: str | Path, title: str) -> Path:
    """Draws ``success_rate`` vs ``steps`` per ``split`` of one run's curve rows."""
    return plot_learning_curves({"": [curve]}, path, title=title)


def plot_learning_curves(
    runs: Mapping[str, Sequence[Sequence[Mapping[str, Any]]]],
    path: str | Path,
    title: str,
) -> Path:
    """Draws one line per (label, split): the mean over a label's runs, with a min-max band.

    Args:
        runs: Label to its curves (one per seed; each a list of rows). Rows have
            ``steps``, ``split`` and ``success_rate``; seeds must share evaluation steps.
        path: Output PNG (written atomically).
        title: Figure title.
    """
    figure = Figure(figsize=(6.0, 3.6), layout="constrained")
    axes = figure.add_subplot()
    styles = {"id": "-", "ood": "--"}
    for index, (label, curves) in enumerate(runs.items()):
        seeds = list(curves)
        colour = f"C{index}"
        splits = sorted({row["split"] for curve in seeds for row in curve})
        for split in splits:
            per_seed = [
                {
                    int(row["steps"]): float(row["success_rate"])
                    for row in curve
                    if row["split"] == split
                }
                for curve in seeds
            ]
            steps = sorted(set.intersection(*(set(values) for values in per_seed)))
            values = np.array([[values[s] for s in steps] for values in per_seed])
            name = f"{label} {split}".strip() + (f" (n={len(seeds)})" if len(seeds) > 1 else "")
            axes.plot(steps, values.mean(axis=0), styles.get(split, ":"), color=colour, label=name)
            if len(seeds) > 1:
                axes.fill_between(
                    steps, values.min(axis=0), values.max(axis=0), color=colour, alpha=0.15
                )
    axes.set_xlabel("environment steps")
    axes.set_ylabel("success rate")
    axes.set_ylim(-0.02, 1.02)
    axes.set_title(title)
    axes.legend(fontsize=8)
    return write_figure_atomically(figure, path)
