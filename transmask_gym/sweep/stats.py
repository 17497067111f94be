"""Statistics of a sweep: mean ± std over seeds with a t confidence interval, and the ANOVA.

- :class:`Summary`: mean, standard deviation, t-interval and count of some values.
- :func:`summarize`: a :class:`Summary` of values (one per seed).
- :func:`seed_means`: success per seed, averaged over the tasks (the paper's Table 1 protocol).
- :class:`AnovaResult` / :func:`repeated_measures_anova`: statsmodels ``AnovaRM`` across methods,
  subjects = (task, seed) pairs, or the reason it could not be run.

Example:
    >>> s = summarize([0.2, 0.4, 0.6])
    >>> round(s.mean, 3), round(s.std, 3), s.n
    (0.4, 0.2, 3)
    >>> round(s.ci_low, 3), round(s.ci_high, 3)
    (-0.097, 0.897)
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

__all__ = [
    "SUBJECT_GROUPS",
    "AnovaResult",
    "Summary",
    "common_subjects",
    "repeated_measures_anova",
    "seed_means",
    "summarize",
]


@dataclass(frozen=True)
class Summary:
    """Mean ± sample standard deviation and a t-distribution confidence interval.

    Attributes:
        mean: The mean.
        std: Sample standard deviation (``ddof=1``); ``nan`` for a single value.
        ci_low: Lower end of the confidence interval (``nan`` for a single value).
        ci_high: Upper end.
        n: Number of values.
        confidence: Level of the interval.
    """

    mean: float
    std: float
    ci_low: float
    ci_high: float
    n: int
    confidence: float = 0.95

    def format(self, digits: int = 2, bounds: tuple[float, float] | None = None) -> str:
        """``"0.53 ± 0.19 [0.06, 1.00]"``; a single value shows as ``"0.53 (1 seed)"``.

        Args:
            digits: Decimals.
            bounds: Clip the interval to these (e.g. ``(0, 1)`` for a rate).
        """
        if self.n < 2:
            return f"{self.mean:.{digits}f} (1 seed)"
        low, high = self.ci_low, self.ci_high
        if bounds is not None:
            low, high = max(low, bounds[0]), min(high, bounds[1])
        spread = f"{self.std:.{digits}f} [{low:.{digits}f}, {high:.{digits}f}]"
        return f"{self.mean:.{digits}f} ± {spread}"


def summarize(values: Sequence[float] | np.ndarray, confidence: float = 0.95) -> Summary:
    """Mean, std and the t-interval ``mean ± t_{(1+c)/2, n-1} · std / sqrt(n)`` of ``values``.

    Raises:
        ValueError: For no values or a confidence outside (0, 1).
    """
    from scipy import stats

    array = np.asarray(values, dtype=np.float64)
    if array.size == 0:
        raise ValueError("summarize needs at least one value.")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}.")
    mean = float(array.mean())
    if array.size < 2:
        return Summary(mean, math.nan, math.nan, math.nan, 1, confidence)
    std = float(array.std(ddof=1))
    quantile = float(stats.t.ppf((1.0 + confidence) / 2.0, array.size - 1))
    half = quantile * std / math.sqrt(array.size)
    return Summary(mean, std, mean - half, mean + half, int(array.size), confidence)


def seed_means(frame: pd.DataFrame, by: Sequence[str]) -> pd.DataFrame:
    """Success rate per seed, averaged over the tasks, for each group of ``by``.

    The paper's Table 1 reports the success "averaged across all the tasks" as mean ± std over
    seeds: for every seed the tasks' success rates are averaged first.

    Args:
        frame: :func:`~transmask_gym.sweep.results.success_frame` rows.
        by: Grouping columns (e.g. method, head, state type, demo count, split).

    Returns:
        Columns ``by + ["seed", "success_rate", "tasks"]``.
    """
    grouped = frame.groupby([*by, "seed"], sort=False)["success_rate"]
    means = grouped.agg(success_rate="mean", tasks="count")
    return means.reset_index()


SUBJECT_GROUPS = ("state_type", "head", "n_demos", "split")
"""The columns within which methods are compared over the same (task, seed) subjects."""


def common_subjects(frame: pd.DataFrame, methods: Sequence[str]) -> tuple[pd.DataFrame, list[str]]:
    """The rows of the (task, seed) subjects that every method has, and what was left out.

    An average over the tasks compares methods only when it is over the same tasks and seeds:
    in a sweep that has not finished, a method missing one hard task would otherwise look
    better than the others by that task's absence. Within each group of
    :data:`SUBJECT_GROUPS`, a (task, seed) pair is kept when every one of ``methods`` that the
    group has at all has it (a method with no row in a group, such as a head-less baseline
    under the MLP head's columns, is simply not in that column).

    Args:
        frame: Success rows (``task``, ``seed``, ``method`` and the group columns).
        methods: The methods compared.

    Returns:
        The kept rows, and one ``"<task> seed <seed> (no <methods>)"`` line per left-out pair.

    Example:
        >>> rows = pd.DataFrame({"task": ["a", "a", "b"], "seed": 0, "method": ["bc", "tm", "bc"],
        ...     "state_type": "privileged", "head": "mlp", "n_demos": 10, "split": "id",
        ...     "success_rate": [0.5, 0.9, 0.1]})
        >>> kept, left_out = common_subjects(rows, ["bc", "tm"])
        >>> kept["task"].tolist(), left_out
        (['a', 'a'], ['b seed 0 (no tm)'])
    """
    groups = [column for column in SUBJECT_GROUPS if column in frame]
    keep = pd.Series(False, index=frame.index)
    left_out: dict[str, None] = {}
    wanted = set(methods)
    for _, group in frame.groupby(groups, sort=False) if groups else [(None, frame)]:
        in_group = set(group["method"])
        present = [m for m in methods if m in in_group]
        for (task, seed), subject in group.groupby(["task", "seed"], sort=False):
            in_subject = set(subject["method"])
            missing = [m for m in present if m not in in_subject]
            if missing:
                left_out[f"{task} seed {seed} (no {', '.join(missing)})"] = None
            else:
                keep[subject.index[subject["method"].isin(wanted)]] = True
    return frame[keep], list(left_out)


@dataclass(frozen=True)
class AnovaResult:
    """A repeated-measures ANOVA across methods, or why it was skipped.

    Attributes:
        f_value: The F statistic (``nan`` when skipped).
        df_num: Numerator degrees of freedom (methods - 1).
        df_den: Denominator degrees of freedom ((methods - 1)(subjects - 1)).
        p_value: The p-value (``nan`` when skipped).
        n_subjects: Subjects (task, seed pairs) with a result for every method.
        methods: The methods compared.
        skipped: Why no test was run (empty when it ran).
    """

    f_value: float
    df_num: float
    df_den: float
    p_value: float
    n_subjects: int
    methods: tuple[str, ...]
    skipped: str = ""

    def format(self) -> str:
        """``"F(2, 16) = 9.516, p = 0.0019"`` or ``"skipped: ..."``."""
        if self.skipped:
            return f"skipped: {self.skipped}"
        return f"F({self.df_num:g}, {self.df_den:g}) = {self.f_value:.3f}, p = {self.p_value:.4g}"


def repeated_measures_anova(frame: pd.DataFrame) -> AnovaResult:
    """Runs statsmodels' ``AnovaRM``: success rate ~ method, within subjects = (task, seed) pairs.

    Subjects that lack a result for some method are dropped (the design must be balanced).

    Args:
        frame: Success rows of one split, state type, head and demo count, with the columns
            ``task``, ``seed``, ``method`` and ``success_rate``.

    Returns:
        The test, or an :class:`AnovaResult` whose ``skipped`` says why it could not run (fewer
        than two methods or two complete subjects, or no variance within subjects).
    """
    methods = tuple(dict.fromkeys(frame["method"]))
    complete, _ = common_subjects(frame, methods)
    data = complete.assign(
        subject=complete["task"].astype(str) + "/seed" + complete["seed"].astype(str)
    )
    n_subjects = int(data["subject"].nunique())

    def skip(reason: str) -> AnovaResult:
        return AnovaResult(math.nan, math.nan, math.nan, math.nan, n_subjects, methods, reason)

    if len(methods) < 2:
        return skip(f"needs at least 2 methods, the sweep has {len(methods)}")
    if n_subjects < 2:
        return skip(f"needs at least 2 (task, seed) subjects with every method, found {n_subjects}")
    residual = data["success_rate"] - data.groupby("subject")["success_rate"].transform("mean")
    if np.allclose(residual, 0.0):
        return skip("no variance within subjects (every method scored the same)")
    from statsmodels.stats.anova import AnovaRM

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        table = AnovaRM(data, depvar="success_rate", subject="subject", within=["method"]).fit()
    row = table.anova_table.loc["method"]
    return AnovaResult(
        f_value=float(row["F Value"]),
        df_num=float(row["Num DF"]),
        df_den=float(row["Den DF"]),
        p_value=float(row["Pr > F"]),
        n_subjects=n_subjects,
        methods=methods,
    )
