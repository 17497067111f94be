"""How small a difference a sweep can see: minimum detectable differences and sample sizes.

- :func:`two_proportion_mdd`: the smallest success-rate difference a two-sided two-proportion
  z-test detects with ``n`` episodes per method (episode level: ignores seed-to-seed variance).
- :func:`paired_mdd`: the smallest mean difference a two-sided paired t-test over ``n`` subjects
  ((task, seed) pairs) detects, given the standard deviation of the paired differences.
- :func:`subjects_needed`: the fewest subjects for which :func:`paired_mdd` reaches a target.
- :func:`power_markdown`: per comparison (each method against the first, per split): what it
  rests on (tasks x seeds x rollouts), the observed difference and both detectable differences.

Both tests at level ``alpha`` (two-sided) with power ``power`` (default 0.05 and 0.8). The
paired test is the one that matches the sweep's design (every method meets the same episodes
and seeds); the two-proportion bound is what the episodes alone allow, an optimistic floor.

Example:
    >>> round(two_proportion_mdd(100, p=0.5), 3)
    0.198
    >>> round(paired_mdd(0.1, 18), 3)
    0.07
    >>> subjects_needed(0.1, 0.15)
    20
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pandas as pd

from transmask_gym.sweep.markdown import markdown_table

__all__ = ["paired_mdd", "power_markdown", "subjects_needed", "two_proportion_mdd"]

_VARIANT = ["state_type", "head", "n_demos"]


def two_proportion_mdd(n: int, p: float = 0.5, alpha: float = 0.05, power: float = 0.8) -> float:
    """``(z_{1-alpha/2} + z_power) * sqrt(2 p (1 - p) / n)`` with ``n`` episodes per method.

    Raises:
        ValueError: For ``n < 1`` or ``p``, ``alpha``, ``power`` outside (0, 1) / [0, 1].
    """
    from scipy import stats

    if n < 1:
        raise ValueError(f"n must be >= 1 episode per method, got {n}.")
    if not 0.0 <= p <= 1.0 or not 0.0 < alpha < 1.0 or not 0.0 < power < 1.0:
        raise ValueError(f"need 0 <= p <= 1 and alpha, power in (0, 1); got {p}, {alpha}, {power}.")
    variance = max(p * (1.0 - p), 1e-4)  # p = 0 or 1: a tiny floor, not a zero width
    z = float(stats.norm.ppf(1.0 - alpha / 2.0) + stats.norm.ppf(power))
    return z * math.sqrt(2.0 * variance / n)


def paired_mdd(sd_diff: float, n: int, alpha: float = 0.05, power: float = 0.8) -> float:
    """The paired t-test's detectable mean difference: ``d * sd_diff``, ``nan`` for ``n < 2``.

    ``d`` is the standardised effect that a two-sided one-sample t-test on ``n`` differences
    detects with the given power (statsmodels ``TTestPower``, the exact noncentral t).
    """
    if n < 2 or not math.isfinite(sd_diff):
        return math.nan
    from statsmodels.stats.power import TTestPower

    effect = TTestPower().solve_power(nobs=n, alpha=alpha, power=power, alternative="two-sided")
    return float(effect) * sd_diff


def subjects_needed(
    delta: float, sd_diff: float, alpha: float = 0.05, power: float = 0.8, limit: int = 10_000
) -> int:
    """The fewest subjects ``n >= 2`` with ``paired_mdd(sd_diff, n) <= delta``.

    Raises:
        ValueError: For a non-positive ``delta`` or when ``limit`` subjects do not suffice.
    """
    if not delta > 0.0:
        raise ValueError(f"delta must be a positive difference, got {delta}.")
    for n in range(2, limit + 1):
        if paired_mdd(sd_diff, n, alpha, power) <= delta:
            return n
    raise ValueError(f"more than {limit} subjects would be needed to detect {delta}.")


def _paired(frame: pd.DataFrame, method: str, reference: str) -> pd.Series:
    """Per (task, seed) subject, ``method``'s success minus ``reference``'s."""
    table = frame.pivot_table(
        index=["task", "seed"], columns="method", values="success_rate", aggfunc="mean"
    )
    return (table[method] - table[reference]).dropna()


def power_markdown(
    frame: pd.DataFrame, methods: Sequence[str], alpha: float = 0.05, power: float = 0.8
) -> str:
    """A table of every comparison against the first method, per variant and split.

    Args:
        frame: :func:`~transmask_gym.sweep.results.success_frame` rows.
        methods: The methods; the first is the reference.
        alpha: Test level (two-sided).
        power: Power.

    Returns:
        Markdown: columns, comparison, tasks x seeds x rollouts, the observed difference, the
        two-proportion MDD (episode level, pooled rate) and the paired-t MDD over subjects.
    """
    if len(methods) < 2:
        return "Only one method: no comparison."
    reference = methods[0]
    rows = []
    for (state_type, head, n_demos), variant in frame.groupby(_VARIANT, sort=False):
        for split, subset in variant.groupby("split", sort=False):
            for method in methods[1:]:
                pair = subset[subset["method"].isin([method, reference])]
                if not {method, reference} <= set(pair["method"]):
                    continue  # a store without the reference (a twin of one method) or the method
                diffs = _paired(pair, method, reference)
                if diffs.empty:
                    continue
                kept = pair.set_index(["task", "seed"]).loc[diffs.index].reset_index()
                episodes = kept.groupby("method")["episodes"].sum()
                n_arm = int(episodes.min())
                pooled = float(kept["successes"].sum() / kept["episodes"].sum())
                rollouts = sorted(set(kept["episodes"].astype(int)))
                tasks, seeds = kept["task"].nunique(), kept["seed"].nunique()
                sd = float(np.std(diffs.to_numpy(), ddof=1)) if len(diffs) > 1 else math.nan
                paired = paired_mdd(sd, len(diffs), alpha, power)
                rows.append(
                    [
                        f"{state_type} {str(head).upper()} {split.upper()} ({n_demos} demos)",
                        f"{method} − {reference}",
                        f"{tasks} × {seeds} × {'/'.join(map(str, rollouts))}",
                        f"{float(diffs.mean()):+.3f}",
                        f"{two_proportion_mdd(n_arm, pooled, alpha, power):.3f} (n={n_arm})",
                        "–"
                        if math.isnan(paired)
                        else f"{paired:.3f} (sd={sd:.3f}, n={len(diffs)})",
                    ]
                )
    header = [
        "columns",
        "comparison",
        "tasks × seeds × rollouts",
        "observed Δ",
        "MDD two-proportion (episodes per method)",
        "MDD paired t (subjects)",
    ]
    return markdown_table(header, rows)
