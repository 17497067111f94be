"""Which MT50 tasks are covered: read from ``coverage.json`` (data; imports no simulator).

- :class:`TaskCoverage`: one task's measured expert success and whether it is covered.
- :data:`COVERAGE_FILE`: the checked-in file, written by ``benchmarks/metaworld_coverage.py``.
- :data:`COVERAGE_THRESHOLD`: the expert's ID success with 4 distractors a task needs.
- :func:`load_coverage`: every measured task, by name.
- :func:`covered_tasks`: the covered tasks, in MT50 order.
- :func:`uncovered_reason`: why a task is not covered (``None`` when it is).
- :func:`coverage_message`: the covered tasks and the reasons for the others, for errors.

A task is covered when Meta-World's scripted policy, acting on the scene's privileged state,
succeeds in at least :data:`COVERAGE_THRESHOLD` of the seeded ID episodes with 4 distractors.
The file is generated (``python benchmarks/metaworld_coverage.py --write-coverage``), never
typed by hand; the registry registers ``TransMask/metaworld-<task>-v0`` for the covered tasks.

Example:
    >>> set(covered_tasks()) <= set(load_coverage())
    True
"""

from __future__ import annotations

import functools
import json
from dataclasses import dataclass
from pathlib import Path

from transmask_gym.scenes.metaworld.mt50 import MT50_TASKS

__all__ = [
    "COVERAGE_FILE",
    "COVERAGE_THRESHOLD",
    "TaskCoverage",
    "coverage_message",
    "covered_tasks",
    "load_coverage",
    "uncovered_reason",
]

COVERAGE_FILE = Path(__file__).with_name("coverage.json")
COVERAGE_THRESHOLD = 0.9


@dataclass(frozen=True)
class TaskCoverage:
    """One task's coverage record.

    Attributes:
        task: Meta-World task name.
        covered: Whether the task is registered.
        id_success: The expert's ID success rate with 4 distractors (``None``: not measured,
            e.g. the scene could not be built).
        episodes: Episodes behind ``id_success``.
        reason: Why the task is not covered (empty when it is).
    """

    task: str
    covered: bool
    id_success: float | None
    episodes: int
    reason: str


@functools.cache
def load_coverage() -> dict[str, TaskCoverage]:
    """Every task measured in :data:`COVERAGE_FILE` (empty when the file is missing)."""
    if not COVERAGE_FILE.is_file():
        return {}
    raw = json.loads(COVERAGE_FILE.read_text())
    return {
        name: TaskCoverage(
            task=name,
            covered=bool(entry["covered"]),
            id_success=entry.get("id_success"),
            episodes=int(entry.get("episodes", 0)),
            reason=str(entry.get("reason", "")),
        )
        for name, entry in raw["tasks"].items()
    }


def covered_tasks() -> tuple[str, ...]:
    """The covered tasks, in MT50 order."""
    coverage = load_coverage()
    return tuple(task for task in MT50_TASKS if task in coverage and coverage[task].covered)


def uncovered_reason(task: str) -> str | None:
    """Why ``task`` is not covered; ``None`` for a covered task."""
    coverage = load_coverage()
    if task not in MT50_TASKS:
        return f"{task!r} is not a Meta-World v3 task of MT50"
    if task not in coverage:
        return f"{task} was not measured by benchmarks/metaworld_coverage.py"
    record = coverage[task]
    return None if record.covered else record.reason


def coverage_message() -> str:
    """The covered tasks and why each other MT50 task is not covered (one sentence each)."""
    covered = covered_tasks()
    others = [task for task in MT50_TASKS if task not in covered]
    reasons = "; ".join(f"{task}: {uncovered_reason(task)}" for task in others)
    return (
        f"Covered tasks (TransMask/metaworld-<task>-v0): {list(covered)}. "
        f"Not covered: {reasons or 'none'}."
    )
