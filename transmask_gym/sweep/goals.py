"""The held-out goal of the benchmark, checked per task: the default mask against plain BC.

On every task the default is never more than :data:`BELOW_BC` below BC on any split, it
reaches :data:`GAIN` times BC's ``ood-distractors`` success wherever BC loses at least
:data:`CONFUSED_LOSS` there, and its element AUROC (over the elements that vary in the
demonstrations) is at least :data:`MIN_AUROC`.

- :func:`paired_split_means`: one task's mean success per split over the seeds both methods have.
- :func:`goal_rows`: one :class:`GoalRow` per task, from a
  :func:`~transmask_gym.sweep.results.success_frame` (means over the seeds both methods have).
- :func:`goal_markdown`: the rows as a table, with a sentence counting the tasks that meet each
  part.

Example:
    >>> import pandas as pd
    >>> frame = pd.DataFrame(
    ...     [
    ...         {"task": "t", "seed": 0, "method": m, "split": s, "success_rate": r,
    ...          "informative.auroc": a}
    ...         for m, a, rates in [("bc", None, (0.9, 0.4)), ("transmask", 0.95, (0.9, 0.8))]
    ...         for s, r in zip(("id", "ood-distractors"), rates)
    ...     ]
    ... )
    >>> row = goal_rows(frame)[0]
    >>> (row.worst_split, round(row.worst_delta, 2), round(row.gain, 2), row.met)
    ('id', 0.0, 2.0, True)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import pandas as pd

from transmask_gym.sweep.markdown import markdown_table

__all__ = [
    "BELOW_BC",
    "CONFUSED_LOSS",
    "GAIN",
    "MIN_AUROC",
    "GoalRow",
    "goal_markdown",
    "goal_rows",
    "paired_split_means",
]

BELOW_BC = 0.05
"""How far below BC the default may fall on a split."""
CONFUSED_LOSS = 0.2
"""BC's loss (``id`` - ``ood-distractors``) from which the gain is asked for."""
GAIN = 1.5
"""The factor over BC's ``ood-distractors`` success asked for where BC is confused."""
MIN_AUROC = 0.9
"""The element AUROC asked for on every task."""
_DISTRACTORS = "ood-distractors"


@dataclass(frozen=True)
class GoalRow:
    """The goal's parts on one task.

    Attributes:
        task: The task.
        seeds: Seeds that both methods have.
        worst_split: The split where the default is furthest below (or least above) BC.
        worst_delta: The default's success minus BC's there.
        bc_loss: BC's ``id`` minus ``ood-distractors`` (``nan`` without both splits).
        bc_distractors: BC's ``ood-distractors`` success (``nan`` without that split).
        gain: The default's ``ood-distractors`` success over BC's where BC is confused, else
            ``None``.
        auroc: The default's mean element AUROC over its seeds (``nan`` when undefined or not
            recorded).
    """

    task: str
    seeds: int
    worst_split: str
    worst_delta: float
    bc_loss: float
    bc_distractors: float
    gain: float | None
    auroc: float

    @property
    def within(self) -> bool:
        """No split more than :data:`BELOW_BC` below BC."""
        return self.worst_delta >= -BELOW_BC - 1e-9

    @property
    def gains(self) -> bool | None:
        """The gain reached where it is asked for; ``None`` where BC is not confused."""
        return None if self.gain is None else self.gain >= GAIN - 1e-9

    @property
    def reachable(self) -> bool:
        """Whether :data:`GAIN` times BC's ``ood-distractors`` success is a rate at all (<= 1)."""
        return GAIN * self.bc_distractors <= 1.0 + 1e-9

    @property
    def reads(self) -> bool | None:
        """The element AUROC reached; ``None`` where it is undefined (every element relevant)."""
        return None if math.isnan(self.auroc) else self.auroc >= MIN_AUROC - 1e-9

    @property
    def met(self) -> bool:
        """Every part of the goal met on this task."""
        return self.within and self.gains is not False and self.reads is not False


def paired_split_means(
    rows_of_task: pd.DataFrame, default: str, baseline: str
) -> tuple[list[int], pd.DataFrame] | None:
    """One task's mean success per split, over the (seed, split) pairs both methods have.

    Args:
        rows_of_task: One task's rows of ``seed``, ``method``, ``split`` and ``success_rate``.
        default: The method checked.
        baseline: The method it is checked against.

    Returns:
        ``(seeds, means)``: the seeds both methods share and a frame of means indexed by split
        (in the rows' order) with one column per method; ``None`` where they share none.
    """
    table = rows_of_task.pivot_table(
        index=["seed", "split"], columns="method", values="success_rate", aggfunc="mean"
    )
    if default not in table or baseline not in table:
        return None
    table = table[[default, baseline]].dropna()
    if table.empty:
        return None
    seeds = sorted(set(table.index.get_level_values("seed")))
    return seeds, table.groupby(level="split", sort=False).mean()


def goal_rows(
    frame: pd.DataFrame, default: str = "transmask", baseline: str = "bc"
) -> list[GoalRow]:
    """One row per task that has both methods on a common seed, in the frame's task order.

    Args:
        frame: Rows of ``task``, ``seed``, ``method``, ``split``, ``success_rate`` and
            ``informative.auroc``.
        default: The method checked.
        baseline: The method it is checked against.
    """
    rows = []
    for task, rows_of_task in frame.groupby("task", sort=False):
        paired = paired_split_means(rows_of_task, default, baseline)
        if paired is None:
            continue
        seeds, means = paired
        delta = means[default] - means[baseline]
        worst = str(delta.idxmin())
        bc = means[baseline]
        bc_distractors = float(bc.get(_DISTRACTORS, math.nan))
        loss = float(bc.get("id", math.nan)) - bc_distractors
        gain = None
        if loss >= CONFUSED_LOSS - 1e-9:
            ratio = (
                float(means[default][_DISTRACTORS]) / bc_distractors if bc_distractors else math.inf
            )
            gain = ratio
        of_default = rows_of_task[
            (rows_of_task["method"] == default) & rows_of_task["seed"].isin(seeds)
        ].drop_duplicates("seed")
        auroc = (
            float(of_default["informative.auroc"].astype(float).mean())
            if "informative.auroc" in of_default and of_default["informative.auroc"].notna().any()
            else math.nan
        )
        rows.append(
            GoalRow(
                str(task), len(seeds), worst, float(delta[worst]), loss, bc_distractors, gain, auroc
            )
        )
    return rows


def _mark(ok: bool | None) -> str:
    return "–" if ok is None else ("yes" if ok else "**no**")


def _gain_mark(row: GoalRow) -> str:
    if row.gains is False and not row.reachable:
        return f"**no** (cannot: {GAIN}x BC is {GAIN * row.bc_distractors:.2f})"
    return _mark(row.gains)


def goal_markdown(frame: pd.DataFrame, default: str = "transmask", baseline: str = "bc") -> str:
    """The goal per task as Markdown: a counting sentence, then one row per task."""
    rows = goal_rows(frame, default, baseline)
    if not rows:
        return f"No task has both `{default}` and `{baseline}` on a common seed yet."
    table = []
    for row in rows:
        gain = "–" if row.gain is None else f"{row.gain:.2f}x"
        table.append(
            [
                row.task,
                str(row.seeds),
                f"{row.worst_delta:+.2f} ({row.worst_split})",
                _mark(row.within),
                "–" if math.isnan(row.bc_loss) else f"{row.bc_loss:+.2f}",
                gain,
                _gain_mark(row),
                "–" if math.isnan(row.auroc) else f"{row.auroc:.2f}",
                _mark(row.reads),
            ]
        )
    confused = [r for r in rows if r.gains is not None]
    unreachable = sum(not r.reachable for r in confused)
    sentence = (
        f"`{default}` against `{baseline}` on {len(rows)} tasks: within {BELOW_BC} of BC on every "
        f"split on {sum(r.within for r in rows)}; at least {GAIN}x BC's `{_DISTRACTORS}` success "
        f"on {sum(bool(r.gains) for r in confused)} of the {len(confused)} where BC loses at "
        f"least {CONFUSED_LOSS} there (on {unreachable} of them BC keeps more than "
        f"{1 / GAIN:.2f}, so {GAIN}x BC would exceed 1); element AUROC at least {MIN_AUROC} on "
        f"{sum(bool(r.reads) for r in rows)} of the {sum(r.reads is not None for r in rows)} "
        f"where it is defined; all three on {sum(r.met for r in rows)}. Means over the seeds "
        "both methods have; the element AUROC is over the elements that vary in the "
        "demonstrations (undefined where every element is relevant: no distractors)."
    )
    header = [
        "task",
        "seeds",
        f"worst {default} − {baseline} (split)",
        f"≥ −{BELOW_BC}",
        f"{baseline} loss to distractors",
        f"{default} / {baseline}, `{_DISTRACTORS}`",
        f"≥ {GAIN}x",
        "element AUROC",
        f"≥ {MIN_AUROC}",
    ]
    return sentence + "\n\n" + markdown_table(header, table)
