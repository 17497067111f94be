"""Aggregates across tasks with rliable: interquartile mean and probability of improvement.

- :func:`score_matrices`: one split's success rates as a ``runs x tasks`` matrix per method,
  over the (task, seed) subjects every method has.
- :func:`iqm_table`: per method and split, the interquartile mean over tasks and seeds with a
  stratified-bootstrap 95 % interval, and the probability that the method improves on a baseline.
- :func:`iqm_interval`: the stratified-bootstrap interval of one method's IQM.
- :func:`improvement_interval`: the bootstrap interval of that probability.

rliable (Agarwal et al., 2021) is the anchor: with few seeds per task, a mean over tasks hides
how uncertain it is, and a median throws most runs away; the IQM with stratified-bootstrap
intervals is its recommended aggregate, as ``P(X > Y)`` is for comparing two methods.

Example:
    >>> import pandas as pd
    >>> frame = pd.DataFrame({"task": ["a", "a", "b", "b"] * 2, "seed": [0, 1] * 4,
    ...     "method": ["bc"] * 4 + ["mask"] * 4, "split": "id",
    ...     "success_rate": [0.2, 0.3, 0.4, 0.5, 0.9, 0.8, 0.7, 0.6]})
    >>> matrices = score_matrices(frame, "id", ["bc", "mask"])
    >>> matrices["mask"].shape
    (2, 2)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

__all__ = [
    "AggregateRow",
    "improvement_interval",
    "iqm_interval",
    "iqm_table",
    "score_matrices",
]


def score_matrices(
    frame: pd.DataFrame, split: str, methods: Sequence[str]
) -> dict[str, np.ndarray]:
    """Success rates of ``split`` as ``seeds x tasks`` matrices, one per method.

    Only tasks where every method has the same seeds enter, and only those seeds (rliable's
    matrices are rectangular); a method missing everywhere gives no matrix.

    Args:
        frame: Rows with ``task``, ``seed``, ``method``, ``split`` and ``success_rate``.
        split: The split.
        methods: The methods to compare.
    """
    rows = frame[(frame["split"] == split) & (frame["method"].isin(methods))]
    seeds_per_task: dict[str, set[int]] = {}
    for task, by_task in rows.groupby("task", sort=True):
        common = None
        for method in methods:
            have = set(by_task.loc[by_task["method"] == method, "seed"])
            common = have if common is None else common & have
        if common:
            seeds_per_task[str(task)] = common
    if not seeds_per_task:
        return {}
    shared = set.intersection(*seeds_per_task.values())
    tasks = [t for t, s in seeds_per_task.items() if shared <= s] if shared else []
    if not tasks:
        return {}
    seeds = sorted(shared)
    index = rows.set_index(["method", "seed", "task"])["success_rate"]
    index = index[~index.index.duplicated()]
    return {
        method: np.array([[float(index[(method, seed, task)]) for task in tasks] for seed in seeds])
        for method in methods
    }


@dataclass(frozen=True)
class AggregateRow:
    """One method on one split, across tasks.

    Attributes:
        method: The method.
        split: The split.
        iqm: Interquartile mean of the success rate over every (seed, task) run.
        low: Lower end of its stratified-bootstrap 95 % interval.
        high: Upper end.
        improves: ``P(method > baseline)`` (rliable's probability of improvement), ``None`` for
            the baseline itself.
        improves_low: Lower end of its interval.
        improves_high: Upper end.
        tasks: Number of tasks.
        seeds: Number of seeds.
    """

    method: str
    split: str
    iqm: float
    low: float
    high: float
    improves: float | None
    improves_low: float | None
    improves_high: float | None
    tasks: int
    seeds: int


def iqm_table(
    frame: pd.DataFrame,
    splits: Sequence[str],
    methods: Sequence[str],
    baseline: str = "bc",
    reps: int = 1000,
    seed: int = 0,
) -> list[AggregateRow]:
    """The IQM [95 % CI] and ``P(improves on baseline)`` per method and split.

    Args:
        frame: Rows with ``task``, ``seed``, ``method``, ``split`` and ``success_rate``.
        splits: The splits, in column order.
        methods: The methods (the baseline among them for the improvement column).
        baseline: The method the others are compared with.
        reps: Bootstrap repetitions.
        seed: Seed of the bootstrap (the same seed gives the same intervals).

    Returns:
        The rows; a split where no (task, seed) subject has every method gives none.
    """
    from rliable import metrics

    out: list[AggregateRow] = []
    for split in splits:
        matrices = score_matrices(frame, split, methods)
        if not matrices:
            continue
        seeds, tasks = next(iter(matrices.values())).shape
        for method in methods:
            low_iqm, high_iqm = iqm_interval(matrices[method], reps=reps, seed=seed)
            improves = low = high = None
            if method != baseline and baseline in matrices:
                improves = float(
                    metrics.probability_of_improvement(matrices[method], matrices[baseline])
                )
                low, high = improvement_interval(
                    matrices[method], matrices[baseline], reps=reps, seed=seed
                )
            out.append(
                AggregateRow(
                    method=method,
                    split=split,
                    iqm=float(metrics.aggregate_iqm(matrices[method])),
                    low=low_iqm,
                    high=high_iqm,
                    improves=improves,
                    improves_low=low,
                    improves_high=high,
                    tasks=tasks,
                    seeds=seeds,
                )
            )
    return out


def iqm_interval(scores: np.ndarray, reps: int = 1000, seed: int = 0) -> tuple[float, float]:
    """Stratified-bootstrap 95 % percentile interval of the interquartile mean of ``scores``.

    The bootstrap rliable recommends: each repetition resamples the runs within every task
    with replacement, and the IQM is taken over all resampled runs and tasks. It draws from a
    seeded NumPy ``Generator``, so the same seed gives the same interval in every process
    (rliable's own ``StratifiedBootstrap`` draws its indices from NumPy's global state whatever
    ``random_state`` it is given).

    Args:
        scores: ``runs x tasks`` scores of one method.
        reps: Bootstrap repetitions.
        seed: Seed of the resampling.

    Returns:
        The 2.5th and 97.5th percentiles.
    """
    from scipy import stats

    resampled = _resampled_runs(scores, reps, np.random.default_rng(seed))
    return _percentile_interval(
        stats.trim_mean(resampled.reshape(reps, -1), proportiontocut=0.25, axis=1)
    )


def _resampled_runs(scores: np.ndarray, reps: int, rng: np.random.Generator) -> np.ndarray:
    """``reps x runs x tasks``: each repetition draws the runs of every task with replacement."""
    n_runs, n_tasks = scores.shape
    picks = rng.integers(0, n_runs, (reps, n_runs, n_tasks))
    return np.take_along_axis(scores[None], picks, axis=1)


def _percentile_interval(samples: np.ndarray) -> tuple[float, float]:
    low, high = np.percentile(samples, [2.5, 97.5])
    return float(low), float(high)


def improvement_interval(
    x: np.ndarray, y: np.ndarray, reps: int = 2000, seed: int = 0
) -> tuple[float, float]:
    """Stratified-bootstrap 95 % interval of rliable's probability of improvement ``P(X > Y)``.

    The point estimate is rliable's :func:`rliable.metrics.probability_of_improvement` (per
    task the Mann-Whitney U statistic over its runs, scaled to [0, 1], averaged over tasks); this
    resamples the runs within each task, as rliable's stratified bootstrap does, in one
    vectorised step (rliable's own loop took 7 s per 200 repetitions of one pair of 3 x 16
    matrices here).

    Args:
        x: ``runs x tasks`` scores of the method.
        y: ``runs x tasks`` scores of the baseline.
        reps: Bootstrap repetitions.
        seed: Seed of the resampling.

    Returns:
        The 2.5th and 97.5th percentiles.
    """
    rng = np.random.default_rng(seed)
    xs, ys = _resampled_runs(x, reps, rng), _resampled_runs(y, reps, rng)
    wins = (xs[:, :, None, :] > ys[:, None, :, :]).astype(float)
    wins += 0.5 * (xs[:, :, None, :] == ys[:, None, :, :])
    return _percentile_interval(wins.mean(axis=(1, 2)).mean(axis=1))
