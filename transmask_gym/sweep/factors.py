"""The per-factor table: each method's success per split, its change against ID, the ceiling.

- :func:`expert_frame`: one row per (scene, seed, split) with the scripted expert's success, from
  the cells' ``expert`` entries.
- :func:`factor_markdown`: method rows and an ``expert (ceiling)`` row; one column per split;
  each entry ``mean ± std`` over seeds of the per-seed task average and, off ID, the change
  against ID (per seed and task ``split − id``, then averaged the same way).

Example:
    >>> import pandas as pd
    >>> rows = [{"task": "t", "seed": s, "method": "bc", "split": sp, "success_rate": r}
    ...         for s in (0, 1) for sp, r in (("id", 1.0), ("ood-target", 0.5 + 0.1 * s))]
    >>> print(factor_markdown(pd.DataFrame(rows), pd.DataFrame(), ["bc"], ["id", "ood-target"]))
    | method | ID | OOD-TARGET |
    |---|---|---|
    | bc | 1.00 ± 0.00 | 0.55 ± 0.07 (Δ −0.45 ± 0.07) |
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import pandas as pd

from transmask_gym.sweep.markdown import markdown_table
from transmask_gym.sweep.results import SweepResults, task_name
from transmask_gym.sweep.stats import summarize

__all__ = ["EXPERT_ROW", "expert_frame", "factor_markdown"]

EXPERT_ROW = "expert (ceiling)"


def expert_frame(results: SweepResults) -> pd.DataFrame:
    """The expert's success per scene, seed and split (cells that measured it; deduplicated).

    Columns: ``task``, ``seed``, ``split``, ``success_rate``, ``episodes``.
    """
    rows: dict[tuple[str, int, str], dict[str, object]] = {}
    for cell in results.done:
        expert = results.results[cell.cell_id].get("expert")
        if not isinstance(expert, Mapping):
            continue
        for split, scores in expert.items():
            if isinstance(scores, Mapping) and "success_rate" in scores:
                rows[(cell.scene, cell.seed, str(split))] = {
                    "task": task_name(cell.scene),
                    "seed": cell.seed,
                    "split": str(split),
                    "success_rate": float(scores["success_rate"]),
                    "episodes": int(scores.get("episodes", 0)),
                }
    return pd.DataFrame(
        list(rows.values()), columns=["task", "seed", "split", "success_rate", "episodes"]
    )


def _per_seed(rows: pd.DataFrame) -> pd.Series:
    """Success per seed, averaged over the tasks."""
    return rows.groupby("seed")["success_rate"].mean()


def _entry(rows: pd.DataFrame, id_rows: pd.DataFrame | None) -> str:
    if rows.empty:
        return "–"
    summary = summarize(_per_seed(rows).to_numpy())
    text = _mean_std(summary.mean, summary.std)
    if id_rows is None or id_rows.empty:
        return text
    both = rows.merge(id_rows, on=["task", "seed"], suffixes=("", "_id"))
    if both.empty:
        return text
    delta = both.assign(success_rate=both["success_rate"] - both["success_rate_id"])
    change = summarize(_per_seed(delta).to_numpy())
    return f"{text} (Δ {_mean_std(change.mean, change.std, signed=True)})"


def _mean_std(mean: float, std: float, signed: bool = False) -> str:
    number = f"{mean:+.2f}".replace("-", "−") if signed else f"{mean:.2f}"
    return number if math.isnan(std) else f"{number} ± {std:.2f}"


def factor_markdown(
    frame: pd.DataFrame,
    expert: pd.DataFrame,
    methods: Sequence[str],
    splits: Sequence[str],
) -> str:
    """Method rows (and the expert's), one column per split, with the change against ``id``.

    Args:
        frame: Success rows of one state type, head and demo count (``task``, ``seed``,
            ``method``, ``split``, ``success_rate``).
        expert: :func:`expert_frame` rows (may be empty: no ceiling row).
        methods: Row order.
        splits: Column order; the change is taken against ``"id"`` when it is among them.

    Returns:
        A Markdown table.
    """
    columns = ["task", "seed", "success_rate"]
    body = []
    tables: list[tuple[str, pd.DataFrame]] = [
        (method, frame[frame["method"] == method]) for method in methods
    ]
    if not expert.empty:
        tasks, seeds = set(frame["task"]), set(frame["seed"])
        tables.append((EXPERT_ROW, expert[expert["task"].isin(tasks) & expert["seed"].isin(seeds)]))
    for name, rows in tables:
        id_rows = rows[rows["split"] == "id"][columns] if "id" in splits else None
        row = [name]
        for split in splits:
            here = rows[rows["split"] == split][columns]
            row.append(_entry(here, None if split == "id" else id_rows))
        body.append(row)
    return markdown_table(["method", *(split.upper() for split in splits)], body)
