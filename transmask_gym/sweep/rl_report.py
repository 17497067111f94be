"""The RL part of a sweep report: success vs environment steps of each RL method.

- :func:`rl_curve_frame`: one row per finished RL cell x evaluation x split.
- :func:`rl_report_sections`: the Markdown sections (final success and AUROC; success at every
  evaluation step) and one learning-curve PNG per task, state and algorithm.

Every number is over the seeds of a method: mean ± sample std (``n`` seeds). The curves are
:func:`~transmask_gym.rl.plot_learning_curves` (mean over seeds, min-max band).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from transmask_gym.rl.curves import plot_learning_curves
from transmask_gym.sweep.markdown import markdown_table
from transmask_gym.sweep.results import SweepResults, task_name

__all__ = ["rl_curve_frame", "rl_report_sections"]

_GROUP = ["task", "state_type", "algorithm"]


def rl_curve_frame(results: SweepResults) -> pd.DataFrame:
    """One row per finished RL cell, evaluation and split.

    Columns: ``cell_id``, ``scene``, ``task``, ``state_type``, ``method``, ``algorithm``,
    ``seed``, ``steps``, ``split``, ``success_rate``, ``auroc`` (of the actor's mask; ``None``
    for flatten) and ``wall_time_s``.
    """
    rows = []
    for cell in results.rl_done:
        result = results.results[cell.cell_id]
        for point in result.get("curve", []):
            rows.append(
                {
                    "cell_id": cell.cell_id,
                    "scene": cell.scene,
                    "task": task_name(cell.scene),
                    "state_type": cell.state_type,
                    "method": cell.method,
                    "algorithm": cell.algorithm,
                    "seed": cell.seed,
                    "steps": int(point["steps"]),
                    "split": str(point["split"]),
                    "success_rate": float(point["success_rate"]),
                    "auroc": result.get("auroc"),
                    "wall_time_s": float(result["wall_time_s"]),
                }
            )
    columns = [
        "cell_id",
        "scene",
        "task",
        "state_type",
        "method",
        "algorithm",
        "seed",
        "steps",
        "split",
        "success_rate",
        "auroc",
        "wall_time_s",
    ]
    return pd.DataFrame(rows, columns=columns)


def _mean_sd(values: Sequence[float] | np.ndarray) -> str:
    """``"0.40 ± 0.10 (n=3)"``; one value: ``"0.40 (n=1)"``; none: ``"–"``.

    Example:
        >>> _mean_sd([0.4, 0.25, 0.55])
        '0.40 ± 0.15 (n=3)'
    """
    array = np.asarray([v for v in values if v is not None and np.isfinite(v)], dtype=float)
    if array.size == 0:
        return "–"
    if array.size == 1:
        return f"{array[0]:.2f} (n=1)"
    return f"{array.mean():.2f} ± {array.std(ddof=1):.2f} (n={array.size})"


def _final_table(group: pd.DataFrame, methods: Sequence[str], splits: Sequence[str]) -> str:
    last = group[group["steps"] == group.groupby("cell_id")["steps"].transform("max")]
    body = []
    for method in methods:
        rows = last[last["method"] == method]
        if rows.empty:
            continue
        cells = rows.drop_duplicates("cell_id")
        body.append(
            [
                method,
                str(int(rows["steps"].max())),
                *(_mean_sd(rows[rows["split"] == split]["success_rate"]) for split in splits),
                _mean_sd([float(a) for a in cells["auroc"] if a is not None]),
                f"{cells['wall_time_s'].mean():.0f}",
            ]
        )
    header = ["method", "steps", *(f"{s.upper()} success" for s in splits), "mask AUROC", "s/run"]
    return markdown_table(header, body)


def _curve_table(group: pd.DataFrame, methods: Sequence[str], splits: Sequence[str]) -> str:
    steps = sorted(set(group["steps"]))
    body = []
    for method in methods:
        for split in splits:
            rows = group[(group["method"] == method) & (group["split"] == split)]
            if rows.empty:
                continue
            by_step = rows.groupby("steps")["success_rate"]
            values = {int(step): _mean_sd(list(v)) for step, v in by_step}
            body.append([method, split.upper(), *(values.get(s, "–") for s in steps)])
    return markdown_table(["method", "split", *(str(s) for s in steps)], body)


def rl_report_sections(results: SweepResults, out_dir: Path) -> tuple[list[str], list[Path]]:
    """The report's RL sections and learning-curve figures (nothing without finished RL cells).

    Args:
        results: The sweep's results.
        out_dir: Where the PNGs go.

    Returns:
        Markdown sections and the PNGs written.
    """
    frame = rl_curve_frame(results)
    if frame.empty or results.spec.rl is None:
        return [], []
    methods = [m for m in results.spec.rl.methods if m in set(frame["method"])]
    splits = list(results.spec.settings.splits)
    sections = [
        "## RL: success rate vs environment steps",
        f"{results.spec.settings.n_rollouts} rollouts per split at every evaluation; each entry: "
        "mean ± sample std over seeds (n seeds). Mask AUROC: the actor's mask importance against "
        "the relevant elements (TransMask methods).",
    ]
    figures = []
    for (task, state_type, algorithm), group in frame.groupby(_GROUP, sort=False):
        title = f"{task}, {state_type} state, {str(algorithm).upper()}"
        sections += [
            f"### {title}",
            "At the last evaluation:",
            _final_table(group, methods, splits),
            "At every evaluation (environment steps):",
            _curve_table(group, methods, splits),
        ]
        runs = {
            method: [
                list(results.results[cell_id]["curve"])
                for cell_id in dict.fromkeys(group[group["method"] == method]["cell_id"])
            ]
            for method in methods
            if method in set(group["method"])
        }
        path = out_dir / f"rl_curves__{task}__{state_type}__{algorithm}.png"
        figures.append(plot_learning_curves(runs, path, title=f"{results.spec.name}: {title}"))
    return sections, figures
