"""The default mask's re-check on dev tasks: the written rule applied to the dev stores.

The rule (``docs/design/choosing-the-default.md``) compares each candidate mask with the
default over three out-of-distribution columns of the dev tasks, `ood-distractors` and
`ood-target` with distractors and `ood-target` without:

1. A candidate is eligible if it is within 0.05 of BC on every split on at least as many tasks
   as the default is.
2. Its score is the mean of its interquartile means over the three columns.
3. It replaces the default if its score beats the default's by more than the paired t-test's
   minimum detectable difference, or if it is within that difference and costs fewer mask rows;
   of several such candidates, the one with the highest score.

- :data:`CANDIDATES`: the default, its variants and the reference (BC), each with the two stores
  (with distractors, without) and the method name its cells carry there.
- :func:`candidate_frame`: every candidate's success per column, task and seed, from the stores.
- :func:`decision_rows` / :func:`decision_markdown`: the rule on the records so far (a preview
  until every store is complete).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from transmask_gym.sweep.cells import CellState
from transmask_gym.sweep.goals import BELOW_BC, goal_rows
from transmask_gym.sweep.markdown import markdown_table
from transmask_gym.sweep.power import paired_mdd
from transmask_gym.sweep.results import load_results, success_frame
from transmask_gym.sweep.store import STORE_FILE

__all__ = [
    "CANDIDATES",
    "SCORED_COLUMNS",
    "Candidate",
    "DecisionRow",
    "candidate_frame",
    "decision_markdown",
    "decision_rows",
]

RESULTS = Path("benchmarks/results")


@dataclass(frozen=True)
class Candidate:
    """One mask the rule compares (or the reference).

    Attributes:
        label: How the tables name it.
        method: The method name its cells carry in its stores.
        stores: Its store with distractors and its store without (under
            ``benchmarks/results/``).
        rows_per_element: Rows of ``M`` per state element (its cost: the mask and the head's
            first layer grow with it).
    """

    label: str
    method: str
    stores: tuple[str, str]
    rows_per_element: int


_DEV = ("dev_default", "dev_default_0d")
_UNSCALED = ("dev_default_unscaled", "dev_default_0d_unscaled")
REFERENCE = Candidate("bc", "bc", _DEV, 0)
# The default the rule re-checked; its records were run as "transmask", the name the winner has
# now (sweep.rename moved them).
DEFAULT = Candidate(
    "transmask-sparsemax-3rows (the default re-checked)", "transmask-sparsemax-3rows", _DEV, 3
)
CANDIDATES = (
    REFERENCE,
    DEFAULT,
    Candidate(
        "transmask-sparsemax-3rows, column_scale=none", "transmask-sparsemax-3rows", _UNSCALED, 3
    ),
    Candidate("transmask-sparsemax-l2 (square)", "transmask-sparsemax-l2", _DEV, 1),
    Candidate("transmask-softmax (the paper's)", "transmask-softmax", _DEV, 1),
)
SCORED_COLUMNS = (
    "4 distractors, ood-distractors",
    "4 distractors, ood-target",
    "0 distractors, ood-target",
)
"""The columns a candidate's score averages (its IQM over tasks and seeds in each)."""


def _column(store_index: int, split: str) -> str:
    return f"{4 if store_index == 0 else 0} distractors, {split}"


def candidate_frame(root: str | Path) -> tuple[pd.DataFrame, list[str]]:
    """Every candidate's success rate per column, task and seed; and the stores not complete.

    Returns:
        Rows of ``candidate``, ``column``, ``task``, ``seed``, ``success_rate``; and the names of
        the stores that are missing or still have cells to run.
    """
    frames, incomplete = [], set()
    loaded: dict[str, pd.DataFrame] = {}
    for candidate in CANDIDATES:
        for index, store in enumerate(candidate.stores):
            path = Path(root) / RESULTS / store
            if store not in loaded:
                if not (path / STORE_FILE).is_file():
                    loaded[store] = pd.DataFrame()
                    incomplete.add(store)
                    continue
                results = load_results(path)
                if any(s.state is not CellState.DONE for s in results.statuses):
                    incomplete.add(store)
                loaded[store] = success_frame(results)
            frame = loaded[store]
            if frame.empty:
                continue
            rows = frame[frame["method"] == candidate.method]
            frames.append(
                pd.DataFrame(
                    {
                        "candidate": candidate.label,
                        "column": [_column(index, split) for split in rows["split"]],
                        "task": rows["task"].to_numpy(),
                        "seed": rows["seed"].to_numpy(),
                        "success_rate": rows["success_rate"].to_numpy(),
                    }
                )
            )
    columns = ["candidate", "column", "task", "seed", "success_rate"]
    frame = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=columns)
    return frame, sorted(incomplete)


@dataclass(frozen=True)
class DecisionRow:
    """The rule's reading of one candidate against the default.

    Attributes:
        candidate: The candidate.
        subjects: (task, seed) subjects with every scored column for it and the default.
        within_bc: Tasks where it is within 0.05 of BC on every column (of the tasks that
            have it, the default and BC).
        default_within_bc: The same count for the default, on the same tasks.
        iqms: Its IQM per scored column.
        score: The mean of ``iqms``.
        difference: ``score`` minus the default's on the same subjects.
        mdd: The paired t-test's minimum detectable difference of the per-subject mean over the
            scored columns (``nan`` under 2 subjects).
        cheaper: Whether it has fewer mask rows than the default.
    """

    candidate: str
    subjects: int
    within_bc: int
    default_within_bc: int
    iqms: tuple[float, ...]
    score: float
    difference: float
    mdd: float
    cheaper: bool

    @property
    def eligible(self) -> bool:
        """Rule 1."""
        return self.within_bc >= self.default_within_bc

    @property
    def replaces_default(self) -> bool:
        """Rule 3 (with rule 1): beats the default beyond the MDD, or ties it and is cheaper."""
        if not self.eligible or math.isnan(self.mdd):
            return False
        return self.difference > self.mdd or (abs(self.difference) <= self.mdd and self.cheaper)


def _iqm(values: np.ndarray) -> float:
    return float(stats.trim_mean(values, 0.25)) if values.size else math.nan


def _within_bc(frame: pd.DataFrame, label: str, tasks: Sequence[str]) -> int:
    """Tasks where ``label`` is within :data:`BELOW_BC` of BC on every column.

    The goal table's own check (:attr:`~transmask_gym.sweep.goals.GoalRow.within`), with the
    columns as its splits.
    """
    rows = frame[frame["task"].isin(tasks)].rename(
        columns={"candidate": "method", "column": "split"}
    )
    return sum(row.within for row in goal_rows(rows, default=label, baseline=REFERENCE.label))


def decision_rows(frame: pd.DataFrame) -> list[DecisionRow]:
    """The rule's reading of every candidate but BC (the default's own row included)."""
    rows = []
    default_rows = frame[frame["candidate"] == DEFAULT.label]
    for candidate in CANDIDATES[1:]:
        mine = frame[frame["candidate"] == candidate.label]
        both = pd.concat([mine.assign(who="c"), default_rows.assign(who="d")])
        scored = both[both["column"].isin(SCORED_COLUMNS)]
        table = scored.pivot_table(
            index=["task", "seed"], columns=["who", "column"], values="success_rate"
        )
        wanted = [(who, column) for who in ("c", "d") for column in SCORED_COLUMNS]
        table = table.reindex(columns=pd.MultiIndex.from_tuples(wanted)).dropna()
        if table.empty:
            continue
        iqms = tuple(_iqm(table[("c", column)].to_numpy()) for column in SCORED_COLUMNS)
        default_iqms = [_iqm(table[("d", column)].to_numpy()) for column in SCORED_COLUMNS]
        paired = (table["c"] - table["d"]).mean(axis=1).to_numpy()
        sd = float(np.std(paired, ddof=1)) if len(paired) > 1 else math.nan
        tasks = sorted(
            set(mine["task"])
            & set(default_rows["task"])
            & set(frame.loc[frame["candidate"] == REFERENCE.label, "task"])
        )
        rows.append(
            DecisionRow(
                candidate=candidate.label,
                subjects=len(paired),
                within_bc=_within_bc(frame, candidate.label, tasks),
                default_within_bc=_within_bc(frame, DEFAULT.label, tasks),
                iqms=iqms,
                score=float(np.mean(iqms)),
                difference=float(np.mean(iqms) - np.mean(default_iqms)),
                mdd=paired_mdd(sd, len(paired)) if math.isfinite(sd) and sd > 0 else math.nan,
                cheaper=candidate.rows_per_element < DEFAULT.rows_per_element,
            )
        )
    return rows


def decision_markdown(root: str | Path) -> str:
    """The rule on the dev stores as they stand: a status line, then one row per candidate."""
    frame, incomplete = candidate_frame(root)
    rows = decision_rows(frame)
    status = (
        "Every dev store is complete: this is the decision, and the package applied it."
        if not incomplete
        else "A preview, not the decision: still to run in "
        + ", ".join(f"`{store}`" for store in incomplete)
        + " (each results page says how many cells)."
    )
    if not rows:
        return status + " No candidate has every scored column on a (task, seed) yet."
    table = []
    for row in rows:
        is_default = row.candidate == DEFAULT.label
        verdict = (
            "–"
            if is_default
            else ("replaces the default" if row.replaces_default else "keeps the default")
        )
        table.append(
            [
                row.candidate,
                str(row.subjects),
                f"{row.within_bc} (default {row.default_within_bc})",
                *(f"{value:.2f}" for value in row.iqms),
                f"{row.score:.3f}",
                "–" if is_default else f"{row.difference:+.3f}",
                "–" if is_default or math.isnan(row.mdd) else f"{row.mdd:.3f}",
                "yes" if row.cheaper else "no",
                verdict,
            ]
        )
    header = [
        "candidate",
        "subjects",
        f"tasks within {BELOW_BC} of BC",
        *(f"IQM {column}" for column in SCORED_COLUMNS),
        "score",
        "− default",
        "MDD",
        "fewer rows",
        "rule",
    ]
    winners = sorted((r for r in rows if r.replaces_default), key=lambda r: -r.score)
    verb = "became" if not incomplete else "would become"
    outcome = (
        f"Under the rule the default {verb} **{winners[0].candidate}** (of the candidates "
        "that replace it, the highest score)."
        if winners
        else "Under the rule the default stays."
    )
    return status + " " + outcome + "\n\n" + markdown_table(header, table)
