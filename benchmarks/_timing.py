"""Shared helpers of the speed benchmarks (never imported by the library).

- :class:`Timing`: summary of repeated timings of one operation.
- :func:`time_call`: times one call, returns seconds.
- :func:`summarize`: per-call seconds -> :class:`Timing` (median is the headline figure).
- :func:`interleaved`: times several operations in alternating rounds, so that load from other
  processes on a shared machine hits all of them alike.
- :func:`write_results`: merges one section into a JSON file atomically (temp file + rename).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from transmask_gym.atomic import atomic_write_json

__all__ = ["Timing", "interleaved", "summarize", "time_call", "write_results"]


@dataclass(frozen=True)
class Timing:
    """Summary of repeated timings, in milliseconds."""

    median_ms: float
    mean_ms: float
    p10_ms: float
    p90_ms: float
    calls: int

    def to_dict(self) -> dict[str, float]:
        return asdict(self)


def time_call(function: Callable[[], Any]) -> float:
    """Seconds one call of ``function`` takes."""
    start = time.perf_counter()
    function()
    return time.perf_counter() - start


def summarize(seconds: list[float]) -> Timing:
    """Milliseconds summary of per-call timings."""
    ms = np.asarray(seconds, dtype=np.float64) * 1e3
    return Timing(
        median_ms=float(np.median(ms)),
        mean_ms=float(ms.mean()),
        p10_ms=float(np.percentile(ms, 10)),
        p90_ms=float(np.percentile(ms, 90)),
        calls=int(ms.size),
    )


def interleaved(
    rounds: int, operations: Mapping[str, Callable[[], list[float]]]
) -> dict[str, Timing]:
    """Runs each operation once per round, alternating; each returns its per-call seconds.

    Args:
        rounds: Number of rounds.
        operations: Name to a function that runs a batch of calls and returns their timings.

    Returns:
        Name to the summary over all rounds.
    """
    collected: dict[str, list[float]] = {name: [] for name in operations}
    for _ in range(rounds):
        for name, operation in operations.items():
            collected[name].extend(operation())
    return {name: summarize(values) for name, values in collected.items()}


def write_results(path: Path, section: str, payload: Mapping[str, Any]) -> None:
    """Sets ``section`` of the JSON file at ``path`` to ``payload``, keeping other sections.

    The file is written to a temporary file in the same folder and renamed into place.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    data: dict[str, Any] = {}
    if path.exists():
        try:
            data = json.loads(path.read_text())
        except json.JSONDecodeError:
            data = {}
    data[section] = payload
    atomic_write_json(path, dict(sorted(data.items())))
