"""Aggregates across tasks: rliable's IQM and probability of improvement, and our interval."""

from __future__ import annotations

import numpy as np
import pandas as pd

from transmask_gym.sweep.aggregate import (
    improvement_interval,
    iqm_interval,
    iqm_table,
    score_matrices,
)


def _frame(rng: np.random.Generator) -> pd.DataFrame:
    rows = [
        {
            "task": f"t{t}",
            "seed": s,
            "method": m,
            "split": "id",
            "success_rate": float(
                np.clip(rng.normal(0.5 + (0.3 if m == "mask" else 0.0), 0.1), 0, 1)
            ),
        }
        for t in range(6)
        for s in range(3)
        for m in ("bc", "mask")
    ]
    return pd.DataFrame(rows)


def test_a_clearly_better_method_improves_on_bc_with_an_interval_above_half() -> None:
    frame = _frame(np.random.default_rng(0))
    rows = {r.method: r for r in iqm_table(frame, ["id"], ["bc", "mask"], reps=300)}
    assert rows["mask"].iqm > rows["bc"].iqm + 0.2
    assert rows["mask"].improves is not None and rows["mask"].improves > 0.8
    assert 0.5 < rows["mask"].improves_low <= rows["mask"].improves <= rows["mask"].improves_high
    assert rows["bc"].improves is None
    assert (rows["mask"].tasks, rows["mask"].seeds) == (6, 3)


def test_the_interval_brackets_rliables_bootstrap_of_the_same_statistic() -> None:
    from rliable import library as rly
    from rliable import metrics

    rng = np.random.default_rng(1)
    x, y = rng.random((3, 5)), rng.random((3, 5))
    ours = improvement_interval(x, y, reps=2000, seed=0)
    np.random.seed(0)  # noqa: NPY002 (rliable draws from NumPy's global state)
    _, theirs = rly.get_interval_estimates(
        {"x,y": (x, y)}, metrics.probability_of_improvement, reps=300
    )
    low, high = np.ravel(theirs["x,y"])
    assert abs(ours[0] - low) < 0.08 and abs(ours[1] - high) < 0.08


def test_the_iqm_interval_matches_rliables_bootstrap_whatever_numpys_global_state() -> None:
    from rliable import library as rly
    from rliable import metrics

    scores = np.random.default_rng(3).random((3, 9))
    ours = iqm_interval(scores, reps=2000, seed=0)
    # rliable's StratifiedBootstrap ignores its random_state and draws from NumPy's global
    # state, which is why the tables use iqm_interval; seed that state to compare with it.
    np.random.seed(0)  # noqa: NPY002
    _, theirs = rly.get_interval_estimates(
        {"m": scores}, lambda s: np.array([metrics.aggregate_iqm(s)]), reps=2000
    )
    low, high = np.ravel(theirs["m"])
    assert abs(ours[0] - low) < 0.03 and abs(ours[1] - high) < 0.03
    assert ours[0] < metrics.aggregate_iqm(scores) < ours[1]
    # The global state rliable just moved changes nothing; the seed does.
    np.random.seed(123)  # noqa: NPY002
    assert iqm_interval(scores, reps=2000, seed=0) == ours
    assert iqm_interval(scores, reps=2000, seed=1) != ours


def test_only_subjects_every_method_has_enter_the_matrices() -> None:
    frame = _frame(np.random.default_rng(2))
    frame = frame[~((frame["task"] == "t0") & (frame["method"] == "mask"))]
    matrices = score_matrices(frame, "id", ["bc", "mask"])
    assert matrices["bc"].shape == matrices["mask"].shape == (3, 5)
