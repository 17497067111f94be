"""The horizons table of the protocol notes, from the success-time measurements.

``benchmarks/success_horizons.py`` writes, per scene, the step at which every successful
episode succeeded (the scripted expert's and every stored policy's) and the smallest horizon
that keeps a share ``keep`` of them. This turns those JSON files into the table of
``docs/design/protocol.md``:

- :func:`horizon_rows`: one row of strings per scene of one file.
- :func:`horizons_markdown`: the rows of several files as one table, with a sentence on what
  the columns mean.

Example:
    >>> data = {"keep": 0.995, "episodes_per_split": 0, "scenes": {"TransMask/metaworld-x-v0": {
    ...     "current_horizon": 500, "stored_policy_episodes": 300,
    ...     "stored_steps_saved_at_that_horizon": 0.25,
    ...     "all": {"successes": 200, "max": 310, "horizon_keeping_0.995": 120,
    ...             "quantiles": {"p50": 80.0, "p90": 100.0}}}}}
    >>> horizon_rows(data)[0]
    ['metaworld-x', '500', '200 (300 stored episodes)', '80 / 100 / 310', '120', '25%']
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from transmask_gym.sweep.cells import read_json
from transmask_gym.sweep.markdown import markdown_table

__all__ = ["HORIZON_HEADER", "horizon_rows", "horizons_markdown"]

HORIZON_HEADER = (
    "scene",
    "horizon",
    "successes (episodes)",
    "success step p50 / p90 / latest",
    "horizon keeping 99.5 %",
    "stored steps it saves",
)


def _short(scene: str) -> str:
    return scene.removeprefix("TransMask/").removesuffix("-v0")


def _episodes(entry: Mapping[str, Any], expert_per_scene: int) -> str:
    parts = []
    if expert_per_scene:
        parts.append(f"{expert_per_scene} expert")
    if entry.get("stored_policy_episodes"):
        parts.append(f"{entry['stored_policy_episodes']} stored")
    return " + ".join(parts) + " episodes"


def horizon_rows(data: Mapping[str, Any]) -> list[list[str]]:
    """One row per scene of a ``success_horizons.py`` JSON (see :data:`HORIZON_HEADER`).

    Raises:
        ValueError: When the file was written with another ``keep`` than the header's 99.5 %.
    """
    keep = float(data["keep"])
    if abs(keep - 0.995) > 1e-9:
        raise ValueError(f"the table's column is the 99.5 % horizon; this file keeps {keep}.")
    expert = int(data.get("episodes_per_split", 0)) * len(data.get("splits", ()))
    rows = []
    for scene, entry in data["scenes"].items():
        summary = entry["all"]
        if not summary.get("successes"):
            continue
        quantiles = summary["quantiles"]
        saved = entry.get("stored_steps_saved_at_that_horizon")
        rows.append(
            [
                _short(scene),
                str(entry["current_horizon"]),
                f"{summary['successes']} ({_episodes(entry, expert)})",
                f"{quantiles['p50']:.0f} / {quantiles['p90']:.0f} / {summary['max']}",
                str(summary[f"horizon_keeping_{keep:g}"]),
                "–" if saved is None else f"{saved:.0%}",
            ]
        )
    return rows


def horizons_markdown(paths: Sequence[str | Path]) -> str:
    """The table of every scene in ``paths`` (``success_horizons.py`` JSON files), in order."""
    rows = [row for path in paths for row in horizon_rows(read_json(Path(path)))]
    return (
        "Per scene, the step at which each successful episode succeeded: the scripted expert's "
        "(episodes measured by the benchmark, where it ran them) and every trained policy's in "
        "the results stores (every method, split and seed), with the scene's horizon, the "
        "smallest horizon that keeps 99.5 % of those successes, and the share of the stored "
        "policy episodes' steps that it would not have run (failing episodes run the whole "
        "horizon). Generated from `benchmarks/results/speed/success_horizons*.json`.\n\n"
        + markdown_table(HORIZON_HEADER, rows)
    )
