"""The tracked results store: compact records, resuming from them, staleness, claims, budgets.

The sweeps here are ``benchmarks/sweeps/tiny.yaml`` (real Meta-World, real BC training, 2 demos,
1 epoch, 2 rollouts per split), so the store's records come from real runs.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import shutil
import time
from pathlib import Path

import pytest
from conftest import tiny_spec

from transmask_gym.sweep.cells import Cell, CellState
from transmask_gym.sweep.claims import Heartbeat, try_claim
from transmask_gym.sweep.commands import parse_duration
from transmask_gym.sweep.execute import prepare_demos
from transmask_gym.sweep.rename import rename_method
from transmask_gym.sweep.report import write_report
from transmask_gym.sweep.results import load_results, success_frame
from transmask_gym.sweep.runner import run_sweep, subject_order
from transmask_gym.sweep.spec import expand_all, expand_cells, load_sweep
from transmask_gym.sweep.store import (
    STORE_FILE,
    code_fingerprints,
    config_hash,
    record_path,
    record_status,
)

TINY = Path(__file__).resolve().parents[1] / "benchmarks" / "sweeps" / "tiny.yaml"
TRACKED = TINY.parents[1] / "results" / "test_privileged"


@pytest.fixture(scope="module")
def stored(tmp_path_factory: pytest.TempPathFactory, demo_cache: Path):
    """The tiny sweep (``ood-texture`` for ``ood``) run once into a work directory and a store."""
    root = tmp_path_factory.mktemp("stored")
    spec = tiny_spec(demo_cache, "settings.splits=[id, ood-texture]")
    summary = run_sweep(spec, root / "work", store=root / "store", progress=False)
    return {"root": root, "spec": spec, "summary": summary, "store": root / "store"}


def test_finished_cells_leave_compact_records_with_their_provenance(stored) -> None:
    assert stored["summary"].succeeded == 2
    store = stored["store"]
    assert (store / STORE_FILE).is_file()
    for cell in expand_cells(stored["spec"]):
        path = record_path(store, cell.cell_id)
        record = json.loads(path.read_text())
        provenance = record["record"]
        assert provenance["cell_id"] == cell.cell_id
        assert len(provenance["config_hash"]) == 16
        assert provenance["machine"]["cpu_count"] == os.cpu_count()
        assert "cpu_model" in provenance["machine"]  # None where /proc/cpuinfo is missing
        assert "transmask_gym.training.experiment" in provenance["code"]
        assert not any(name.startswith("transmask_gym.sweep") for name in provenance["code"])
        assert record["versions"]["torch"]
        detail = record["splits"]["id"]["episodes_detail"]
        assert len(detail["seeds"]) == len(detail["success"]) == len(detail["steps"]) == 2
        assert "path" not in record["demos"]
        # The layout's ground truth, from the demonstrations' manifest: the robot matters.
        relevant = {g["name"]: g["relevant"] for g in record["state_layout"]["groups"]}
        assert relevant["robot"] and set(record["importance"] or relevant) <= set(relevant)
        assert path.stat().st_size < 20_000  # compact: no policy, no image, no arrays of floats
        assert record_status(cell, store).state is CellState.DONE


def test_a_sweep_resumes_from_the_store_alone(stored, tmp_path: Path) -> None:
    again = run_sweep(
        stored["spec"], tmp_path / "fresh-work", store=stored["store"], progress=False
    )
    assert again.skipped == 2 and not again.outcomes


def test_a_narrower_run_keeps_the_stores_wider_grid(stored, tmp_path: Path) -> None:
    store = tmp_path / "narrowed"
    shutil.copytree(stored["store"], store)
    narrow = tiny_spec(
        stored["root"] / "unused", "settings.splits=[id, ood-texture]", "grid.methods=[bc]"
    )
    assert run_sweep(narrow, tmp_path / "work", store=store, progress=False).skipped == 1
    assert len(load_results(store).statuses) == 2  # the grid of both methods is kept
    run_sweep(narrow, tmp_path / "work", store=store, progress=False, replace_grid=True)
    statuses = load_results(store).statuses
    assert [status.cell.method for status in statuses] == ["bc"]  # the dropped cell leaves
    assert len(list((store / "cells").glob("*.json"))) == 2  # its record stays


def test_a_renamed_method_keeps_its_records_under_the_new_name(stored, tmp_path: Path) -> None:
    store = tmp_path / "renamed"
    shutil.copytree(stored["store"], store)
    before = json.loads(
        record_path(store, "metaworld-pick-place-v0__transmask__mlp__n2__seed0").read_text()
    )
    # On the privileged state the default runs exactly what the paper's mask runs.
    renaming = rename_method(store, "transmask", "transmask-softmax")
    assert renaming.grid_methods == ("bc", "transmask-softmax") and len(renaming.moved) == 1
    assert not record_path(store, before["record"]["cell_id"]).exists()
    after = json.loads(record_path(store, renaming.moved[0]).read_text())
    assert after["config"]["method"] == "transmask-softmax"
    assert after["record"]["renamed_from"] == "transmask"
    assert after["splits"] == before["splits"] and after["importance"] == before["importance"]
    renamed_spec = tiny_spec(
        stored["root"] / "unused",
        "settings.splits=[id, ood-texture]",
        "grid.methods=[bc, transmask-softmax]",
    )
    assert after["record"]["config_hash"] == config_hash(
        next(
            c for c in expand_cells(renamed_spec) if c.method == "transmask-softmax"
        ).config_fields()
    )
    # The store is whole under the new name: a sweep of the renamed file runs nothing.
    again = run_sweep(renamed_spec, tmp_path / "work", store=store, progress=False)
    assert again.skipped == 2 and not again.outcomes
    assert rename_method(store, "transmask", "transmask-softmax").moved == ()  # done before
    with pytest.raises(ValueError, match="already runs 'transmask-softmax' beside 'bc'"):
        rename_method(store, "bc", "transmask-softmax")
    with pytest.raises(ValueError, match="runs no method 'vae'"):
        rename_method(store, "vae", "transmask")
    with pytest.raises(ValueError, match="unknown method 'no-such-method'"):
        rename_method(store, "bc", "no-such-method")


def test_the_report_is_rebuilt_from_the_store_alone(stored, tmp_path: Path) -> None:
    store = tmp_path / "copied-store"
    shutil.copytree(stored["store"], store)
    results = load_results(store)
    frame = success_frame(results)
    assert set(frame["method"]) == {"bc", "transmask"}
    assert set(frame["split"]) == {"id"}  # ood-texture is not evaluated on the privileged state
    files = write_report(store, tmp_path / "report")
    text = files.markdown.read_text()
    assert "2 done" in text
    assert "same as id by construction" in text


def test_a_texture_only_split_is_not_evaluated_on_the_privileged_state(stored) -> None:
    for cell in expand_cells(stored["spec"]):
        record = json.loads(record_path(stored["store"], cell.cell_id).read_text())
        texture, same = record["splits"]["ood-texture"], record["splits"]["id"]
        assert texture["same_as"] == "id" and "episodes_detail" not in texture
        assert texture["success_rate"] == same["success_rate"]
        if record["expert"] is not None:
            assert record["expert"]["ood-texture"]["same_as"] == "id"


def test_a_record_whose_code_changed_is_stale_and_runs_again(stored, tmp_path: Path) -> None:
    store = tmp_path / "stale-store"
    shutil.copytree(stored["store"], store)
    cell = expand_cells(stored["spec"])[0]
    path = record_path(store, cell.cell_id)
    record = json.loads(path.read_text())
    record["record"]["code"]["transmask_gym.training.experiment"] = "000000000000"
    path.write_text(json.dumps(record))
    status = record_status(cell, store)
    assert status.state is CellState.STALE
    assert "training.experiment" in status.reason
    results = load_results(store)
    assert [c.cell_id for c in results.done] == [expand_cells(stored["spec"])[1].cell_id]
    summary = run_sweep(stored["spec"], tmp_path / "work", store=store, progress=False)
    assert [o.cell_id for o in summary.outcomes] == [cell.cell_id]
    assert record_status(cell, store).state is CellState.DONE


def test_a_raised_sweep_version_makes_every_record_stale(stored) -> None:
    spec = tiny_spec(stored["root"] / "unused", "version=2")
    for cell in expand_cells(stored["spec"]):
        status = record_status(cell, stored["store"], spec.version)
        assert status.state is CellState.STALE and "sweep version 1, now 2" in status.reason


def test_fingerprints_ignore_docstrings_but_not_code(tmp_path: Path, monkeypatch) -> None:
    from transmask_gym.sweep import store as store_module

    package = tmp_path / "transmask_gym"
    package.mkdir()
    module = package / "thing.py"
    monkeypatch.setattr(store_module, "_package_root", lambda: package)
    module.write_text('"""Old words."""\n\ndef f(x):\n    """Doc."""\n    return x + 1  # note\n')
    before = code_fingerprints(["transmask_gym.thing"])
    module.write_text('"""New words."""\n\ndef f(x):\n    return x + 1\n')
    assert code_fingerprints(["transmask_gym.thing"]) == before
    module.write_text('"""New words."""\n\ndef f(x):\n    return x + 2\n')
    assert code_fingerprints(["transmask_gym.thing"]) != before
    module.unlink()
    assert code_fingerprints(["transmask_gym.thing"]) == {"transmask_gym.thing": "missing"}


def _sweep_process(cache: str, work: str, store: str, queue) -> None:
    spec = tiny_spec(Path(cache), "settings.n_rollouts=1")
    summary = run_sweep(spec, work, store=store, progress=False)
    queue.put([o.cell_id for o in summary.outcomes])


def test_a_cell_claimed_by_a_live_process_is_left_to_it(stored, tmp_path: Path) -> None:
    store = tmp_path / "claimed"
    shutil.copytree(stored["store"], store)
    first, second = expand_cells(stored["spec"])
    for cell in (first, second):
        record_path(store, cell.cell_id).unlink()
    other = try_claim(store / "claims", first.cell_id, owner="another-machine:1")
    assert other is not None
    summary = run_sweep(stored["spec"], tmp_path / "work", store=store, progress=False)
    assert [o.cell_id for o in summary.outcomes] == [second.cell_id]
    assert summary.claimed_elsewhere == 1 and "running elsewhere" in summary.describe()
    assert other.path.exists()  # the other process's claim is untouched


@pytest.mark.slow
def test_two_sweeps_on_one_store_never_run_the_same_cell(demo_cache: Path, tmp_path: Path) -> None:
    prepare_demos(expand_cells(tiny_spec(demo_cache))[0])  # both processes then load them
    context = multiprocessing.get_context("spawn")
    queue = context.Queue()
    processes = [
        context.Process(
            target=_sweep_process,
            args=(str(demo_cache), str(tmp_path / f"work{i}"), str(tmp_path / "store"), queue),
        )
        for i in range(2)
    ]
    for process in processes:
        process.start()
    ran = [queue.get(timeout=600) for _ in processes]
    for process in processes:
        process.join(timeout=60)
    everything = sorted(cell for cells in ran for cell in cells)
    assert everything == sorted(c.cell_id for c in expand_cells(tiny_spec(demo_cache)))
    assert not list((tmp_path / "store" / "claims").glob("*.claim"))


def test_a_dead_owners_claim_is_taken_over(tmp_path: Path) -> None:
    held = try_claim(tmp_path, "cell", owner="dead")
    assert held is not None
    assert try_claim(tmp_path, "cell", owner="alive", stale_after_s=60) is None
    past = time.time() - 120
    os.utime(held.path, (past, past))
    taken = try_claim(tmp_path, "cell", owner="alive", stale_after_s=60)
    assert taken is not None and taken.owner == "alive"
    held.release()  # the dead owner's late release leaves the new claim alone
    assert taken.path.exists()


def test_the_heartbeat_keeps_a_claim_fresh(tmp_path: Path) -> None:
    claim = try_claim(tmp_path, "cell", owner="me")
    assert claim is not None
    past = time.time() - 120
    os.utime(claim.path, (past, past))
    with Heartbeat(interval_s=0.05) as heartbeat:
        heartbeat.hold(claim)
        time.sleep(0.3)
        assert time.time() - claim.path.stat().st_mtime < 5
        assert try_claim(tmp_path, "cell", owner="other", stale_after_s=60) is None
    assert not claim.path.exists()  # released when the heartbeat stops


def _cell(scene: str, method: str, seed: int) -> Cell:
    return Cell(
        scene=scene, method=method, head="mlp", n_demos=2, seed=seed, epochs=1, n_rollouts=1
    )


def test_budgeted_order_finishes_whole_subjects_first() -> None:
    a, b = "TransMask/metaworld-push-v0", "TransMask/metaworld-pick-place-v0"
    cells = [_cell(s, m, seed) for s in (a, b) for m in ("bc", "transmask") for seed in (0, 1)]
    left = [c for c in cells if not (c.scene == b and c.seed == 1 and c.method == "bc")]
    order = [(c.scene, c.seed, c.method) for c in subject_order(left)]
    assert order[0] == (b, 1, "transmask")  # the subject with one cell left comes first
    assert order[1:3] == [(a, 0, "bc"), (a, 0, "transmask")]
    assert order[3:5] == [(b, 0, "bc"), (b, 0, "transmask")]


def test_a_spent_budget_starts_no_cell_and_says_so(demo_cache: Path, tmp_path: Path) -> None:
    summary = run_sweep(
        tiny_spec(demo_cache),
        tmp_path / "work",
        store=tmp_path / "store",
        budget_s=1e-9,
        progress=False,
    )
    assert not summary.outcomes and summary.out_of_time and summary.not_run == 2
    assert "the budget ran out" in summary.describe()


@pytest.mark.parametrize("text", ["0h", "-1m", "soon", ""])
def test_bad_budgets_say_what_is_accepted(text: str) -> None:
    with pytest.raises(ValueError, match="2h, 90m, 600s"):
        parse_duration(text)


def test_the_tracked_records_are_keyed_by_the_sweep_files_cells() -> None:
    """The tracked store's records keep matching the cells ``test_privileged.yaml`` expands to.

    A change to how a sweep file is parsed or expanded must not change a cell's id, its config
    hash or the config its record was checked against (the records would be orphaned or read as
    corrupt); code changes only make them stale.
    """
    spec = load_sweep(TINY.with_name("test_privileged.yaml"))
    cells = {cell.cell_id: cell for cell in expand_all(spec)}
    records = sorted((TRACKED / "cells").glob("*.json"))
    assert records
    for path in records:
        provenance = json.loads(path.read_text())["record"]
        cell = cells[provenance["cell_id"]]
        assert path.stem == cell.cell_id
        assert config_hash(cell.config_fields()) == provenance["config_hash"], path.name
        status = record_status(cell, TRACKED, spec.version)
        assert status.state in (CellState.DONE, CellState.STALE), status.reason
