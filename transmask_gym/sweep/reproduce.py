"""Re-running a sample of stale records to show that a code change left their numbers alone.

- :func:`code_path` / :func:`plan_reproduction`: stale records grouped by the code they run
  (method, head, state, simulator) and the commit that produced their numbers, and the
  cheapest record of each group to re-run.
- :func:`same_outcomes`: whether two records of one cell measured the same thing.
- :func:`reproduce_stale`: re-runs each group's sample with the current code; when it reproduces
  its record episode for episode, every stale record of the group is re-stamped with the current
  code fingerprints and a ``reproduced`` entry naming the commit, the re-run cell and when.
- :class:`Reproduction`: what one group's re-run found; :class:`Vouch`: a reproduced sample that
  re-stamps the same group in another store.

A record goes stale when any module its process loaded changed (see
:mod:`transmask_gym.sweep.store`), so a refactor (an import moved, a function renamed) stales a
whole store although it changes no number. Running every cell again costs the store's cell-hours;
this re-runs one cell per code path instead. Cells are deterministic on one CPU (same seed,
same episodes), so a behaviour-preserving change reproduces the sampled record exactly: the
same episode seeds, successes and step counts on every split, for the policy and for the
expert, and the same final training loss and importance within float round-off. A group
whose sample differs stays stale (the sample's re-run replaces its record) and
:func:`reproduce_stale` reports the first difference; ``transmask-gym sweep`` then runs the
rest again. Only staleness by code fingerprints is
handled this way: a raised ``BENCHMARK_VERSION`` or sweep ``version`` says the measurement
itself changed, and those records are never re-stamped.

The check is a sample, not a proof: a change that alters only the cells of a group that the
sample does not exercise (another task's placement code, say) would pass it. Groups are
therefore per simulator, method, head and state, and per the commit whose code a record's
numbers are known to equal (:func:`reproduction_group`): a sample run at one commit says
nothing about records another commit produced, whose code may have differed in what the sample
does not touch. The re-stamped records say which cell vouched for them.

A group that spans several stores (the same code path and origin in a dev and a test store)
needs one sample: pass one ``vouched`` mapping to every store's :func:`reproduce_stale`, and a
sample that reproduced in one store re-stamps the group's records in the next, naming it,
where both stores give the method the same options (``settings.method_kwargs`` choose code
inside a method, so a store with other options runs its own sample).

Example:
    >>> a = {"splits": {"id": {"episodes_detail": {"seeds": [1], "success": [1], "steps": [9]}}}}
    >>> same_outcomes(a, a)
    ''
    >>> b = {"splits": {"id": {"episodes_detail": {"seeds": [1], "success": [0], "steps": [9]}}}}
    >>> same_outcomes(a, b)
    "splits['id'] episodes differ: success [1] vs [0]"
"""

from __future__ import annotations

import json
import math
import shutil
import tempfile
import time
from collections.abc import Callable, Mapping, MutableMapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from transmask_gym.sweep.cells import Cell, CellState, read_json
from transmask_gym.sweep.execute import RECORD_FILE, execute_cell
from transmask_gym.sweep.spec import SweepSpec, expand_cells
from transmask_gym.sweep.store import (
    checkout_commit,
    record_path,
    record_status,
    result_code_origin,
    write_record,
)

__all__ = [
    "Reproduction",
    "Vouch",
    "code_path",
    "plan_reproduction",
    "reproduce_stale",
    "reproduction_group",
    "same_outcomes",
    "select_groups",
]

_CODE_REASON = "code changed"
_EPISODE_KEYS = ("seeds", "success", "steps")
_REL_TOLERANCE = 1e-6


@dataclass(frozen=True)
class Vouch:
    """A sample that reproduced its record: what it lets another store's group re-stamp.

    Attributes:
        by_cell: ``<store>/<cell id>`` of the sample.
        code: The code fingerprints of its re-run.
        stamp: The ``reproduced`` entry its group's records got.
    """

    by_cell: str
    code: Mapping[str, str]
    stamp: Mapping[str, Any]


@dataclass
class Reproduction:
    """What one code path's re-run found.

    Attributes:
        group: The code path (see :func:`code_path`).
        cell_id: The re-run cell.
        stale: The stale cells of the group.
        reproduced: Whether the re-run matched its record (either way, the re-run's record
            replaces the old one: it is a current record of that cell).
        difference: The first difference ("" when it matched) or the re-run's error.
        wall_time_s: How long the re-run took.
        restamped: The records re-stamped as current.
        vouched_by: ``<store>/<cell id>`` of another store's sample of the same group that
            reproduced (nothing was re-run here), or "".
    """

    group: str
    cell_id: str
    stale: list[str]
    reproduced: bool = False
    difference: str = ""
    wall_time_s: float = 0.0
    restamped: list[str] = field(default_factory=list)
    vouched_by: str = ""

    def describe(self) -> str:
        """One line for a terminal."""
        if self.vouched_by:
            return (
                f"{self.group}: vouched for by {self.vouched_by}, which reproduced its record;"
                f" {len(self.restamped)} record(s) re-stamped"
            )
        if self.reproduced:
            return (
                f"{self.group}: {self.cell_id} reproduced its record in {self.wall_time_s:.0f} s;"
                f" {len(self.restamped)} record(s) re-stamped"
            )
        return (
            f"{self.group}: {self.cell_id} did not reproduce ({self.difference});"
            f" {len(self.stale)} record(s) stay stale"
        )


def code_path(cell: Cell) -> str:
    """The code a cell runs: ``simulator/method/head/state`` (its reproduction group).

    Example:
        >>> cell = Cell(scene="TransMask/metaworld-reach-v0", method="bc", head="mlp",
        ...             n_demos=5, seed=0, epochs=1, n_rollouts=1)
        >>> code_path(cell)
        'metaworld/bc/mlp/privileged'
    """
    simulator = cell.scene.split("/")[-1].split("-")[0]
    return f"{simulator}/{cell.method}/{cell.head}/{cell.state_type}"


def reproduction_group(cell: Cell, record: Mapping[str, Any]) -> str:
    """``<code path>@<origin>``: a stale record's group, by its code path and origin.

    The origin is the last commit whose code the record's numbers are known to equal: the
    commit of its last re-stamp by a sample of its own group (a stamp that names its
    ``group``), else the one it was produced at (``record.commit``). It is named by the hash of
    that commit's result-bearing files (:func:`~transmask_gym.sweep.store.result_code_origin`),
    so records from commits that changed only reports, docs or benchmarks share a group; where
    git does not know the commit, by the commit's first 8 digits. Records re-stamped together
    thus stay one group; stamps made before groups had commits (no ``group``) do not count,
    since their samples may have come from another origin.

    Example:
        >>> cell = Cell(scene="TransMask/metaworld-reach-v0", method="bc", head="mlp",
        ...             n_demos=5, seed=0, epochs=1, n_rollouts=1)
        >>> reproduction_group(cell, {"record": {"commit": "9429fd0c6f0e1d2c"}})
        'metaworld/bc/mlp/privileged@9429fd0c'
    """
    provenance = record.get("record") or {}
    grouped = [stamp for stamp in provenance.get("reproduced", []) if stamp.get("group")]
    commit = str((grouped[-1] if grouped else provenance).get("commit") or "unknown")
    return f"{code_path(cell)}@{result_code_origin(commit) or commit[:8]}"


def select_groups(plan: Mapping[str, Any], asked: Sequence[str]) -> list[str]:
    """The groups of ``plan`` that ``asked`` names: whole names, or bare code paths (every commit).

    Example:
        >>> select_groups({"m/bc/mlp/privileged@1": [], "m/oracle/mlp/privileged@1": []},
        ...               ["m/bc/mlp/privileged"])
        ['m/bc/mlp/privileged@1']
    """
    return sorted(name for name in plan if name in asked or name.split("@")[0] in asked)


def plan_reproduction(spec: SweepSpec, store: str | Path) -> dict[str, list[tuple[Cell, float]]]:
    """The store's records that are stale by code alone, grouped by :func:`reproduction_group`.

    Returns:
        Group to ``(cell, recorded wall time)`` pairs, cheapest first (ties by cell id).
    """
    groups: dict[str, list[tuple[Cell, float]]] = {}
    for cell in expand_cells(spec):
        status = record_status(cell, store, spec.version)
        if status.state is not CellState.STALE or not status.reason.startswith(_CODE_REASON):
            continue
        record = read_json(record_path(store, cell.cell_id))
        wall = float(record.get("wall_time_s") or math.inf)
        groups.setdefault(reproduction_group(cell, record), []).append((cell, wall))
    for members in groups.values():
        members.sort(key=lambda pair: (pair[1], pair[0].cell_id))
    return groups


def _episodes_difference(where: str, old: Any, new: Any) -> str:
    if not isinstance(old, Mapping) or not isinstance(new, Mapping):
        return "" if old == new else f"{where} differ: {old!r} vs {new!r}"
    for split in sorted(set(old) | set(new)):
        before, after = old.get(split), new.get(split)
        if not isinstance(before, Mapping) or not isinstance(after, Mapping):
            if before != after:
                return f"{where}[{split!r}] differ: {before!r} vs {after!r}"
            continue
        detail_before = before.get("episodes_detail") or {}
        detail_after = after.get("episodes_detail") or {}
        for key in _EPISODE_KEYS:
            if detail_before.get(key) != detail_after.get(key):
                return (
                    f"{where}[{split!r}] episodes differ: {key} "
                    f"{detail_before.get(key)} vs {detail_after.get(key)}"
                )
        if before.get("same_as") != after.get("same_as"):
            return f"{where}[{split!r}] same_as differs"
    return ""


def _numbers_difference(where: str, old: Any, new: Any) -> str:
    if isinstance(old, Mapping) and isinstance(new, Mapping):
        if set(old) != set(new):
            return f"{where} keys differ: {sorted(set(old) ^ set(new))}"
        for key in old:
            found = _numbers_difference(f"{where}.{key}", old[key], new[key])
            if found:
                return found
        return ""
    if isinstance(old, Sequence) and not isinstance(old, str):
        if not isinstance(new, Sequence) or isinstance(new, str) or len(old) != len(new):
            return f"{where} differs in length"
        for index, (a, b) in enumerate(zip(old, new, strict=True)):
            found = _numbers_difference(f"{where}[{index}]", a, b)
            if found:
                return found
        return ""
    if isinstance(old, float) or isinstance(new, float):
        if not isinstance(old, (int, float)) or not isinstance(new, (int, float)):
            return f"{where}: {old!r} vs {new!r}"
        if not math.isclose(old, new, rel_tol=_REL_TOLERANCE, abs_tol=1e-12):
            return f"{where}: {old!r} vs {new!r}"
        return ""
    return "" if old == new else f"{where}: {old!r} vs {new!r}"


def same_outcomes(old: Mapping[str, Any], new: Mapping[str, Any]) -> str:
    """Why two records of one cell did not measure the same thing ("" when they did).

    Episodes (seeds, successes, step counts) must be equal on every split of the policy and
    the expert; the final training loss, importance and AUROC equal within a relative
    ``1e-6`` (float round-off of a reordered sum). Timings and cache hits are ignored.
    """
    for key in ("splits", "expert"):
        found = _episodes_difference(key, old.get(key), new.get(key))
        if found:
            return found
    old_loss = (old.get("train") or {}).get("final_loss")
    new_loss = (new.get("train") or {}).get("final_loss")
    found = _numbers_difference("train.final_loss", old_loss, new_loss)
    if found:
        return found
    for key in ("importance", "auroc"):
        found = _numbers_difference(key, old.get(key), new.get(key))
        if found:
            return found
    return ""


def _restamp(store: Path, cell_id: str, code: Mapping[str, str], stamp: Mapping[str, Any]) -> None:
    record = dict(read_json(record_path(store, cell_id)))
    provenance = dict(record["record"])
    provenance["code"] = dict(code)
    provenance["reproduced"] = [*provenance.get("reproduced", []), dict(stamp)]
    record["record"] = provenance
    write_record(store, record)


def _vouch_key(group: str, spec: SweepSpec, cell: Cell) -> str:
    """The group, and the method's options where the sweep gives it any."""
    options = spec.settings.method_kwargs.get(cell.method)
    return f"{group} {json.dumps(options, sort_keys=True)}" if options else group


def _restamp_members(
    store: Path,
    members: Sequence[tuple[Cell, float]],
    code: Mapping[str, str],
    stamp: Mapping[str, Any],
    outcome: Reproduction,
) -> None:
    """Re-stamps every member's record with ``code`` and ``stamp``; notes each in ``outcome``."""
    for other, _ in members:
        _restamp(store, other.cell_id, code, stamp)
        outcome.restamped.append(other.cell_id)


def reproduce_stale(
    spec: SweepSpec,
    store: str | Path,
    *,
    groups: Sequence[str] | None = None,
    budget_s: float | None = None,
    work_dir: str | Path | None = None,
    allow_dirty: bool = False,
    on_result: Callable[[Reproduction], None] | None = None,
    vouched: MutableMapping[str, Vouch] | None = None,
) -> list[Reproduction]:
    """Re-runs the cheapest stale record of each code path and re-stamps those that reproduce.

    Args:
        spec: The sweep the store belongs to.
        store: The results store.
        groups: Only these groups (:func:`reproduction_group` names, or bare code paths for
            every commit of a path; ``None``: all with stale records).
        budget_s: Start no re-run after this many seconds.
        work_dir: Where re-runs write their cells (``None``: a temporary directory, removed).
        allow_dirty: Re-stamp even when the package differs from its commit (for tests).
        on_result: Called with each :class:`Reproduction` as it finishes.
        vouched: Samples that reproduced in other stores, by group (and the method's options
            where a sweep gives any); a group found here is re-stamped from it without a
            re-run, and this store's reproduced samples are added.

    Returns:
        One :class:`Reproduction` per group that was re-run.

    Raises:
        ValueError: When the package's files differ from the checked-out commit (a re-stamp
            names the commit the code was checked at, so it must be committed first).
    """
    stamp_commit = checkout_commit()
    if stamp_commit.get("dirty") and not allow_dirty:
        raise ValueError(
            "the package has uncommitted changes: commit them first, since re-stamped records "
            "name the commit whose code reproduced them."
        )
    store = Path(store)
    plan = plan_reproduction(spec, store)
    if groups is not None:
        unknown = sorted(asked for asked in groups if not select_groups(plan, [asked]))
        if unknown:
            raise ValueError(
                f"no stale records in group(s) {unknown}; stale groups: {sorted(plan)}."
            )
        plan = {name: plan[name] for name in select_groups(plan, groups)}
    deadline = None if budget_s is None else time.monotonic() + budget_s
    scratch = Path(work_dir) if work_dir is not None else Path(tempfile.mkdtemp(prefix="repro-"))
    results: list[Reproduction] = []

    def finish(outcome: Reproduction) -> None:
        results.append(outcome)
        if on_result is not None:
            on_result(outcome)

    try:
        for name, members in sorted(plan.items()):
            key = _vouch_key(name, spec, members[0][0])
            if vouched is not None and key in vouched:
                voucher = vouched[key]
                outcome = Reproduction(
                    name,
                    voucher.by_cell,
                    [c.cell_id for c, _ in members],
                    reproduced=True,
                    vouched_by=voucher.by_cell,
                )
                _restamp_members(store, members, voucher.code, voucher.stamp, outcome)
                finish(outcome)
                continue
            if deadline is not None and time.monotonic() > deadline:
                break
            cell = members[0][0]
            outcome = Reproduction(name, cell.cell_id, [c.cell_id for c, _ in members])
            old = read_json(record_path(store, cell.cell_id))
            run = execute_cell(cell, scratch / "cells", spec.version)
            outcome.wall_time_s = run.wall_time_s
            if not run.ok:
                outcome.difference = f"the re-run failed: {run.error}"
            else:
                new = read_json(scratch / "cells" / cell.cell_id / RECORD_FILE)
                outcome.difference = same_outcomes(old, new)
                outcome.reproduced = not outcome.difference
                # The re-run is a current record of its cell either way.
                write_record(store, new)
            if outcome.reproduced:
                outcome.restamped.append(cell.cell_id)
                stamp = {
                    "commit": stamp_commit.get("commit"),
                    "group": name,
                    "by_cell": cell.cell_id,
                    "checked": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
                }
                _restamp_members(store, members[1:], new["record"]["code"], stamp, outcome)
                if vouched is not None:
                    by_cell = f"{store.name}/{cell.cell_id}"
                    vouched[key] = Vouch(
                        by_cell, new["record"]["code"], {**stamp, "by_cell": by_cell}
                    )
            finish(outcome)
    finally:
        if work_dir is None:
            shutil.rmtree(scratch, ignore_errors=True)
    return results
