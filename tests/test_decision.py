"""The dev-task rule that may replace the default mask, on success tables of known outcome."""

from __future__ import annotations

import numpy as np
import pandas as pd

from transmask_gym.sweep.decision import CANDIDATES, DEFAULT, SCORED_COLUMNS, decision_rows

_COLUMNS = ("4 distractors, id", *SCORED_COLUMNS, "0 distractors, id")


def _frame(offsets: dict[str, float], bc_0d_target: float = 0.5) -> pd.DataFrame:
    """4 tasks x 3 seeds; the default at 0.7 with noise, each candidate shifted by its offset."""
    rng = np.random.default_rng(0)
    rows = []
    for task in ("t0", "t1", "t2", "t3"):
        for seed in (0, 1, 2):
            base = {column: 0.7 + rng.normal(0.0, 0.03) for column in _COLUMNS}
            for candidate in CANDIDATES:
                for column in _COLUMNS:
                    if candidate.label == "bc":
                        rate = bc_0d_target if column == "0 distractors, ood-target" else 0.5
                    else:
                        rate = base[column] + offsets.get(candidate.label, 0.0)
                        rate += rng.normal(0.0, 0.01)
                    rows.append(
                        {
                            "candidate": candidate.label,
                            "column": column,
                            "task": task,
                            "seed": seed,
                            "success_rate": float(np.clip(rate, 0.0, 1.0)),
                        }
                    )
    return pd.DataFrame(rows)


def test_a_clearly_better_candidate_replaces_the_default_and_a_tie_goes_to_the_cheaper() -> None:
    unscaled, square, softmax = (c.label for c in CANDIDATES[2:])
    rows = {
        r.candidate: r for r in decision_rows(_frame({unscaled: 0.2, square: 0.0, softmax: -0.15}))
    }
    assert rows[unscaled].difference > rows[unscaled].mdd > 0
    assert rows[unscaled].replaces_default  # beats it by more than the MDD
    assert rows[square].cheaper and abs(rows[square].difference) <= rows[square].mdd
    assert rows[square].replaces_default  # a tie, with a third of the rows
    assert rows[softmax].difference < 0 and not rows[softmax].replaces_default
    assert rows[DEFAULT.label].subjects == 12


def test_a_candidate_below_bc_on_more_tasks_than_the_default_is_not_eligible() -> None:
    square = CANDIDATES[3].label
    # BC at 0.6 without distractors: a candidate 0.2 below the default falls under it there.
    rows = {r.candidate: r for r in decision_rows(_frame({square: -0.2}, bc_0d_target=0.6))}
    assert rows[DEFAULT.label].within_bc == 4
    assert rows[square].within_bc == 0 and not rows[square].eligible
    assert not rows[square].replaces_default
