"""Re-running a sample of stale records: re-stamped when it reproduces, left stale when not.

The store comes from a real two-cell sweep (``benchmarks/sweeps/tiny.yaml``, BC only, seeds 0
and 1); staleness is made by changing one recorded code fingerprint, as a code change would.
The sweep and its re-runs take about a minute, so those tests are ``slow``; the comparison of
two records runs by default (and in the module's doctest).
"""

from __future__ import annotations

import json
import shutil
import subprocess
from collections.abc import Callable
from pathlib import Path

import pytest
from conftest import tiny_spec

from transmask_gym.sweep.cells import CellState
from transmask_gym.sweep.reproduce import plan_reproduction, reproduce_stale, same_outcomes
from transmask_gym.sweep.runner import run_sweep
from transmask_gym.sweep.spec import expand_cells
from transmask_gym.sweep.store import record_path, record_status, result_code_origin

GROUP = "metaworld/bc/mlp/privileged"


@pytest.fixture(scope="module")
def two_seeds(tmp_path_factory: pytest.TempPathFactory, demo_cache: Path):
    root = tmp_path_factory.mktemp("reproduce")
    spec = tiny_spec(demo_cache, "grid.methods=[bc]", "grid.seeds=[0, 1]")
    run_sweep(spec, root / "work", store=root / "store", progress=False)
    return spec, root / "store"


def _edit_record(store: Path, cell_id: str, edit: Callable[[dict], object]) -> None:
    """Reads a stored record, lets ``edit`` change it in place, writes it back."""
    path = record_path(store, cell_id)
    record = json.loads(path.read_text())
    edit(record)
    path.write_text(json.dumps(record))


def _stale_copy(spec, store: Path, target: Path) -> Path:
    shutil.copytree(store, target)
    for cell in expand_cells(spec):
        _edit_record(
            target,
            cell.cell_id,
            lambda r: r["record"]["code"].update(
                {"transmask_gym.training.experiment": "000000000000"}
            ),
        )
        assert record_status(cell, target, spec.version).state is CellState.STALE
    return target


@pytest.mark.slow
def test_a_reproduced_sample_restamps_its_code_path(two_seeds, tmp_path: Path) -> None:
    spec, store = two_seeds
    stale = _stale_copy(spec, store, tmp_path / "store")
    plan = plan_reproduction(spec, stale)
    ((group, members),) = plan.items()  # both records came from one commit
    assert group.split("@")[0] == GROUP and len(members) == 2
    (result,) = reproduce_stale(spec, stale, allow_dirty=True)
    assert result.reproduced, result.difference
    assert sorted(result.restamped) == sorted(c.cell_id for c in expand_cells(spec))
    for cell in expand_cells(spec):
        assert record_status(cell, stale, spec.version).state is CellState.DONE
    other = next(c for c in expand_cells(spec) if c.cell_id != result.cell_id)
    stamp = json.loads(record_path(stale, other.cell_id).read_text())["record"]["reproduced"]
    assert stamp[-1]["by_cell"] == result.cell_id


@pytest.mark.slow
def test_a_sample_that_differs_leaves_its_code_path_stale(two_seeds, tmp_path: Path) -> None:
    spec, store = two_seeds
    stale = _stale_copy(spec, store, tmp_path / "store")
    ((_, members),) = plan_reproduction(spec, stale).items()
    sample = members[0][0]

    def flip_successes(record: dict) -> None:
        detail = record["splits"]["id"]["episodes_detail"]
        detail["success"] = [1 - s for s in detail["success"]]

    _edit_record(stale, sample.cell_id, flip_successes)
    (result,) = reproduce_stale(spec, stale, allow_dirty=True)
    assert not result.reproduced and "episodes differ: success" in result.difference
    assert record_status(sample, stale, spec.version).state is CellState.DONE  # its re-run
    others = [c for c in expand_cells(spec) if c.cell_id != sample.cell_id]
    assert all(record_status(c, stale, spec.version).state is CellState.STALE for c in others)


@pytest.mark.slow
def test_an_unknown_code_path_is_refused_with_the_known_ones(two_seeds, tmp_path: Path) -> None:
    spec, store = two_seeds
    stale = _stale_copy(spec, store, tmp_path / "store")
    with pytest.raises(ValueError, match="stale groups: \\['metaworld/bc/mlp/privileged@"):
        reproduce_stale(spec, stale, groups=["robosuite/bc/mlp/privileged"], allow_dirty=True)


def test_losses_within_round_off_count_as_the_same() -> None:
    base = {"splits": {}, "train": {"final_loss": 0.25}}
    assert same_outcomes(base, {"splits": {}, "train": {"final_loss": 0.25 * (1 + 1e-9)}}) == ""
    assert "final_loss" in same_outcomes(base, {"splits": {}, "train": {"final_loss": 0.26}})


OTHER_COMMIT = "0123456789abcdef0123456789abcdef01234567"


def _second_from_another_commit(spec, store: Path, stamps: list | None = None) -> list:
    """Marks the second cell's record as produced at :data:`OTHER_COMMIT`; returns the cells."""
    cells = expand_cells(spec)

    def from_other_commit(record: dict) -> None:
        record["record"]["commit"] = OTHER_COMMIT
        if stamps is not None:
            record["record"]["reproduced"] = stamps

    _edit_record(store, cells[1].cell_id, from_other_commit)
    return cells


@pytest.mark.slow
def test_records_from_another_commit_form_their_own_group(two_seeds, tmp_path: Path) -> None:
    # A sample run at one commit does not vouch for numbers another commit produced.
    spec, store = two_seeds
    stale = _stale_copy(spec, store, tmp_path / "store")
    cells = _second_from_another_commit(spec, stale)
    plan = plan_reproduction(spec, stale)
    assert len(plan) == 2 and f"{GROUP}@{OTHER_COMMIT[:8]}" in plan
    assert [c.cell_id for c, _ in plan[f"{GROUP}@{OTHER_COMMIT[:8]}"]] == [cells[1].cell_id]


@pytest.mark.slow
def test_records_restamped_together_stay_one_group(two_seeds, tmp_path: Path) -> None:
    spec, store = two_seeds
    stale = _stale_copy(spec, store, tmp_path / "store")
    first = expand_cells(spec)[0]
    sample = json.loads(record_path(stale, first.cell_id).read_text())["record"]
    stamp = {"commit": sample["commit"], "group": "g", "by_cell": first.cell_id}
    _second_from_another_commit(spec, stale, stamps=[stamp])
    assert len(plan_reproduction(spec, stale)) == 1  # vouched for at the sample's commit


def test_commits_that_change_no_result_bearing_file_are_one_origin(tmp_path: Path) -> None:
    def git(*args: str) -> str:
        return subprocess.run(
            ["git", "-c", "user.name=t", "-c", "user.email=t@t", *args],
            cwd=tmp_path,
            check=True,
            capture_output=True,
            text=True,
        ).stdout.strip()

    def commit(path: str, text: str) -> str:
        (tmp_path / path).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / path).write_text(text)
        git("add", "-A")
        git("commit", "-qm", path)
        return git("rev-parse", "HEAD")

    git("init", "-q")
    (tmp_path / "uv.lock").write_text("lock")
    first = commit("transmask_gym/masking/mask.py", "a = 1")
    report_only = commit("transmask_gym/sweep/report.py", "b = 2")
    docs_only = commit("docs/page.md", "words")
    code = commit("transmask_gym/masking/mask.py", "a = 2")
    origins = [result_code_origin(c, tmp_path) for c in (first, report_only, docs_only, code)]
    assert origins[0] is not None and origins[0] == origins[1] == origins[2] != origins[3]
    assert result_code_origin("0" * 40, tmp_path) is None  # unknown: the group keeps the commit


@pytest.mark.slow
def test_a_group_in_two_stores_is_reproduced_once(two_seeds, tmp_path: Path) -> None:
    spec, store = two_seeds
    first = _stale_copy(spec, store, tmp_path / "first")
    second = _stale_copy(spec, store, tmp_path / "second")
    vouched: dict = {}
    (run,) = reproduce_stale(spec, first, allow_dirty=True, vouched=vouched)
    assert run.reproduced and not run.vouched_by and list(vouched) == [run.group]
    (again,) = reproduce_stale(spec, second, allow_dirty=True, vouched=vouched)
    assert again.vouched_by == f"first/{run.cell_id}" and again.wall_time_s == 0.0
    for cell in expand_cells(spec):
        assert record_status(cell, second, spec.version).state is CellState.DONE
        record = json.loads(record_path(second, cell.cell_id).read_text())
        assert record["record"]["reproduced"][-1]["by_cell"] == f"first/{run.cell_id}"


def test_a_vouch_holds_only_for_the_same_method_options(demo_cache: Path) -> None:
    from transmask_gym.sweep.reproduce import _vouch_key

    plain = tiny_spec(demo_cache)
    optioned = tiny_spec(demo_cache, "settings.method_kwargs.transmask.column_scale=count")
    cell = next(c for c in expand_cells(plain) if c.method == "transmask")
    group = "metaworld/transmask/mlp/privileged@1"
    assert _vouch_key(group, plain, cell) == group
    assert _vouch_key(group, optioned, cell) != group
    bc = next(c for c in expand_cells(optioned) if c.method == "bc")
    assert _vouch_key(group, optioned, bc) == group  # the options of another method
