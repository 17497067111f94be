"""The sweep: spec validation, cells, the resumable runner (local and Ray) and the report.

The end-to-end tests run the real ``run_experiment`` (real Meta-World, real BC training) on
``benchmarks/sweeps/tiny.yaml``: two cells, 2 demos, 1 epoch, 2 rollouts per split.
"""

from __future__ import annotations

import importlib.util
import json
import re
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from conftest import SHORT_EPISODES, tiny_spec
from matplotlib import image

from transmask_gym.sweep.cells import (
    ERROR_FILE,
    RESULT_FILE,
    CellState,
    cell_status,
)
from transmask_gym.sweep.report import write_report
from transmask_gym.sweep.runner import run_sweep
from transmask_gym.sweep.spec import (
    SweepSpec,
    SweepSpecError,
    expand_cells,
    expand_rl_cells,
    load_sweep,
    parse_sweep,
)
from transmask_gym.sweep.stats import common_subjects, repeated_measures_anova, summarize

TINY = Path(__file__).resolve().parents[1] / "benchmarks" / "sweeps" / "tiny.yaml"
PAPER = TINY.with_name("paper_privileged.yaml")


@pytest.fixture(scope="module")
def resumed(tmp_path_factory: pytest.TempPathFactory, demo_cache: Path):
    """The tiny sweep, interrupted after one cell (``max_cells=1``), then resumed."""
    out = tmp_path_factory.mktemp("tiny-sweep")
    spec = tiny_spec(demo_cache)
    first = run_sweep(spec, out, max_cells=1, progress=False)
    finished = out / "cells" / first.outcomes[0].cell_id / RESULT_FILE
    snapshot = (finished.stat().st_mtime_ns, finished.read_bytes())
    second = run_sweep(spec, out, progress=False)
    return {
        "out": out,
        "spec": spec,
        "first": first,
        "second": second,
        "finished": finished,
        "snapshot": snapshot,
    }


# --------------------------------------------------------------------------- runner


def test_interrupted_sweep_resumes_without_recomputing_finished_cells(resumed) -> None:
    first, second = resumed["first"], resumed["second"]
    assert (first.total, first.skipped, first.succeeded, first.not_run) == (2, 0, 1, 1)
    assert (second.skipped, second.succeeded, second.failed, second.not_run) == (1, 1, 0, 0)
    assert first.outcomes[0].cell_id != second.outcomes[0].cell_id
    finished = resumed["finished"]
    assert (finished.stat().st_mtime_ns, finished.read_bytes()) == resumed["snapshot"]
    statuses = [cell_status(c, resumed["out"] / "cells") for c in expand_cells(resumed["spec"])]
    assert [s.state for s in statuses] == [CellState.DONE, CellState.DONE]
    again = run_sweep(resumed["spec"], resumed["out"], progress=False)
    assert (again.skipped, again.outcomes) == (2, [])


def test_cell_results_follow_the_contract(resumed) -> None:
    for cell in expand_cells(resumed["spec"]):
        directory = resumed["out"] / "cells" / cell.cell_id
        assert directory.name == f"metaworld-pick-place-v0__{cell.method}__mlp__n2__seed0"
        result = json.loads((directory / RESULT_FILE).read_text())
        assert result["config"]["method"] == cell.method
        assert result["config"]["epochs"] == 1 and result["config"]["distractors"] == 2
        for split in ("id", "ood"):
            scores = result["splits"][split]
            assert scores["episodes"] == 2
            assert scores["success_rate"] == scores["successes"] / 2
        masked = cell.method == "transmask"
        assert (result["importance"] is not None) == masked
        assert (directory / "mask.png").exists() == masked
        assert result["wall_time_s"] > 0


def test_corrupt_cell_file_is_detected_and_rerun(resumed, tmp_path: Path) -> None:
    out = tmp_path / "sweep"
    shutil.copytree(resumed["out"], out)
    spec = resumed["spec"]
    bc, transmask = expand_cells(spec)
    bc_path = out / "cells" / bc.cell_id / RESULT_FILE
    good = bc_path.read_text()
    kept = out / "cells" / transmask.cell_id / RESULT_FILE
    kept_before = (kept.stat().st_mtime_ns, kept.read_bytes())

    # Three ways a result can be bad: cut short, a contract key missing, other settings.
    bc_path.write_text(good[: len(good) // 2])
    assert cell_status(bc, out / "cells").state is CellState.CORRUPT
    assert "not valid JSON" in cell_status(bc, out / "cells").reason
    bc_path.write_text(json.dumps({k: v for k, v in json.loads(good).items() if k != "splits"}))
    assert "lacks the keys ['splits']" in cell_status(bc, out / "cells").reason
    other = json.loads(good)
    other["config"]["epochs"] = 7
    bc_path.write_text(json.dumps(other))
    assert "epochs=7" in cell_status(bc, out / "cells").reason

    bc_path.write_text(good[:100])
    summary = run_sweep(spec, out, progress=False)
    assert (summary.skipped, [o.cell_id for o in summary.outcomes]) == (1, [bc.cell_id])
    assert summary.outcomes[0].ok
    assert cell_status(bc, out / "cells").state is CellState.DONE
    assert (bc_path.parent / "result.json.corrupt").read_text() == good[:100]
    assert (kept.stat().st_mtime_ns, kept.read_bytes()) == kept_before


def test_failed_cell_writes_its_traceback_and_is_retried(tmp_path: Path) -> None:
    cache = tmp_path / "cache"
    spec = tiny_spec(cache, "grid.methods=[bc]")
    (cell,) = expand_cells(spec)
    # A damaged cached demonstration set is never used silently: the cell fails.
    damaged = cache / cell.demo_key
    damaged.mkdir(parents=True)
    (damaged / "manifest.json").write_text("{ not json")
    out = tmp_path / "sweep"
    first = run_sweep(spec, out, progress=False)
    assert (first.succeeded, first.failed) == (0, 1)
    assert "DemoFileError" in first.outcomes[0].error
    error = json.loads((out / "cells" / cell.cell_id / ERROR_FILE).read_text())
    assert error["cell"]["cell_id"] == cell.cell_id
    assert "Traceback" in error["traceback"]
    assert not (out / "cells" / cell.cell_id / RESULT_FILE).exists()
    assert cell_status(cell, out / "cells").state is CellState.FAILED
    second = run_sweep(spec, out, progress=False)
    assert [o.cell_id for o in second.outcomes] == [cell.cell_id]


@pytest.mark.slow
def test_local_backend_runs_cells_in_parallel_processes(resumed, tmp_path: Path) -> None:
    out = tmp_path / "sweep"
    shutil.copytree(resumed["out"], out)
    for cell in expand_cells(resumed["spec"]):
        (out / "cells" / cell.cell_id / RESULT_FILE).unlink()
    summary = run_sweep(resumed["spec"], out, workers=2, progress=False)
    assert (summary.succeeded, summary.failed) == (2, 0)
    for cell in expand_cells(resumed["spec"]):
        fresh = json.loads((out / "cells" / cell.cell_id / RESULT_FILE).read_text())
        old = json.loads((resumed["out"] / "cells" / cell.cell_id / RESULT_FILE).read_text())
        assert fresh["demos"]["cache_hit"] is True
        assert fresh["splits"]["id"]["successes"] == old["splits"]["id"]["successes"]


@pytest.mark.slow
def test_ray_backend_on_a_local_ray_instance(demo_cache: Path, tmp_path: Path) -> None:
    # Not importorskip: the backend imports Ray itself, after opting out of Ray's `uv run`
    # runtime-env hook (which must happen before Ray is first imported).
    if importlib.util.find_spec("ray") is None:
        pytest.skip('Ray is not installed (an optional extra: pip install "transmask-gym[ray]")')
    spec = tiny_spec(demo_cache, "grid.methods=[bc]")
    out = tmp_path / "sweep"
    summary = run_sweep(
        spec,
        out,
        backend="ray",
        ray_options={"num_cpus": 1, "include_dashboard": False},
        progress=False,
    )
    assert (summary.succeeded, summary.failed) == (1, 0), summary.outcomes
    (cell,) = expand_cells(spec)
    assert cell_status(cell, out / "cells").state is CellState.DONE
    assert (out / "cells" / cell.cell_id / "policy").is_dir()
    assert run_sweep(spec, out, progress=False).skipped == 1


# --------------------------------------------------------------------------- report


def test_report_of_the_tiny_sweep(resumed) -> None:
    files = write_report(resumed["out"])
    frame = pd.read_csv(files.csv)
    assert len(frame) == 4  # 2 cells x 2 splits
    assert set(frame["method"]) == {"bc", "transmask"}
    assert set(frame["split"]) == {"id", "ood"}
    assert (frame["episodes"] == 2).all()
    np.testing.assert_allclose(frame["success_rate"], frame["successes"] / frame["episodes"])
    for row in frame.itertuples():
        result = json.loads((resumed["out"] / "cells" / row.cell_id / RESULT_FILE).read_text())
        assert row.success_rate == result["splits"][row.split]["success_rate"]

    text = files.markdown.read_text()
    assert "| method | privileged MLP ID | privileged MLP OOD |" in text
    for method in ("bc", "transmask"):
        rate = frame.query("method == @method and split == 'id'")["success_rate"].item()
        assert f"| {method} | " in text and f"{rate:.2f}" in text
    assert "AnovaRM" in text and "skipped: needs at least 2 (task, seed) subjects" in text
    assert "Wall time per cell" in text

    names = sorted(path.name for path in files.figures)
    assert names == [
        "importance__metaworld-pick-place__privileged__mlp__n2.png",
        "success__privileged__n2.png",
    ]
    for path in files.figures:
        pixels = image.imread(path)
        assert pixels.ndim == 3 and min(pixels.shape[:2]) > 100
        assert pixels.std() > 0.01  # not a blank canvas


def test_report_of_a_directory_without_a_sweep(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match=r"sweep\.json is missing"):
        write_report(tmp_path)


def test_summary_interval_is_the_t_interval() -> None:
    from scipy import stats

    values = [0.2, 0.5, 0.4, 0.9]
    summary = summarize(values)
    low, high = stats.t.interval(0.95, 3, loc=np.mean(values), scale=stats.sem(values))
    assert summary.n == 4 and summary.std == pytest.approx(np.std(values, ddof=1))
    assert (summary.ci_low, summary.ci_high) == pytest.approx((low, high))
    assert summarize([0.3]).format() == "0.30 (1 seed)"


def test_repeated_measures_anova_matches_the_textbook_formula() -> None:
    rng = np.random.default_rng(0)
    methods, subjects = ["bc", "transmask", "transmask-sparsemax"], 6
    scores = rng.uniform(size=(subjects, len(methods))) + np.array([0.0, 0.3, 0.1])
    rows = [
        {"task": f"task{s // 3}", "seed": s % 3, "method": m, "success_rate": scores[s, j]}
        for s in range(subjects)
        for j, m in enumerate(methods)
    ]
    # An incomplete subject is dropped, not imputed.
    rows.append({"task": "task9", "seed": 0, "method": "bc", "success_rate": 1.0})
    result = repeated_measures_anova(pd.DataFrame(rows))

    grand = scores.mean()
    ss_method = subjects * ((scores.mean(axis=0) - grand) ** 2).sum()
    ss_subject = len(methods) * ((scores.mean(axis=1) - grand) ** 2).sum()
    ss_error = ((scores - grand) ** 2).sum() - ss_method - ss_subject
    df_num, df_den = len(methods) - 1, (len(methods) - 1) * (subjects - 1)
    expected = (ss_method / df_num) / (ss_error / df_den)
    assert (result.n_subjects, result.df_num, result.df_den) == (subjects, df_num, df_den)
    assert result.f_value == pytest.approx(expected)
    assert 0.0 < result.p_value < 1.0
    assert result.format().startswith(f"F({df_num}, {df_den}) = ")


def test_task_averages_compare_methods_over_the_same_tasks_and_seeds() -> None:
    # A sweep not finished: transmask lacks the hard task on ood only; bc lacks seed 1 on id.
    rows = [
        ("easy", 0, "bc", "id", 0.8), ("easy", 0, "transmask", "id", 0.9),
        ("hard", 0, "bc", "id", 0.1), ("hard", 0, "transmask", "id", 0.3),
        ("easy", 1, "transmask", "id", 0.7),
        ("easy", 0, "bc", "ood", 0.6), ("easy", 0, "transmask", "ood", 0.8),
        ("hard", 0, "bc", "ood", 0.0),
        ("easy", 0, "bc", "ood-target", 0.5), ("hard", 0, "bc", "ood-target", 0.1),
    ]  # fmt: skip
    frame = pd.DataFrame(rows, columns=["task", "seed", "method", "split", "success_rate"])
    frame = frame.assign(state_type="privileged", head="mlp", n_demos=10)
    kept, left_out = common_subjects(frame, ["bc", "transmask"])
    assert left_out == ["easy seed 1 (no bc)", "hard seed 0 (no transmask)"]
    by_split = kept.groupby(["split", "method"])["success_rate"].mean().round(3).to_dict()
    assert by_split == {
        ("id", "bc"): 0.45, ("id", "transmask"): 0.6, ("ood", "bc"): 0.6, ("ood", "transmask"): 0.8,
        ("ood-target", "bc"): 0.3,  # a method absent from a whole column is not required there
    }  # fmt: skip


def test_anova_says_why_it_was_skipped() -> None:
    one_method = pd.DataFrame(
        {"task": ["a", "b"], "seed": [0, 0], "method": ["bc", "bc"], "success_rate": [0.1, 0.2]}
    )
    assert "at least 2 methods" in repeated_measures_anova(one_method).skipped
    flat = pd.DataFrame(
        {
            "task": ["a"] * 2 + ["b"] * 2,
            "seed": [0] * 4,
            "method": ["bc", "transmask"] * 2,
            "success_rate": [0.0] * 4,
        }
    )
    assert "no variance" in repeated_measures_anova(flat).skipped


# --------------------------------------------------------------------------- spec and cells


def test_cells_expand_deterministically_with_cleanrl_names() -> None:
    spec = parse_sweep(
        {
            "grid": {
                "scenes": ["TransMask/metaworld-push-v0", "TransMask/robosuite-lift-v0"],
                "methods": ["bc", "transmask-sparsemax"],
                "heads": ["mlp"],
                "n_demos": [5, 10],
                "seeds": [0, 1],
            },
            "settings": {
                "epochs": 3,
                "n_rollouts": 4,
                "scene_kwargs": {"distractors": 4},
                "scene_overrides": {"TransMask/robosuite-lift-v0": {"distractors": 2}},
            },
        }
    )
    cells = expand_cells(spec)
    ids = [cell.cell_id for cell in cells]
    assert len(cells) == 16 and len(set(ids)) == 16
    assert ids[:3] == [
        "metaworld-push-v0__bc__mlp__n5__seed0",
        "metaworld-push-v0__bc__mlp__n5__seed1",
        "metaworld-push-v0__bc__mlp__n10__seed0",
    ]
    assert ids == [cell.cell_id for cell in expand_cells(spec)]
    lift = [c for c in cells if "robosuite" in c.scene]
    assert {c.experiment_config().distractors for c in lift} == {2}
    assert cells[0].experiment_config().distractors == 4
    assert cells[0].config_fields()["epochs"] == 3


def _override_spec(overrides: object) -> SweepSpec:
    return parse_sweep(
        {
            "grid": {
                "scenes": ["TransMask/metaworld-push-v0"],
                "methods": ["bc", "transmask"],
                "heads": ["mlp"],
                "n_demos": [5],
                "seeds": [0],
            },
            "settings": {
                "epochs": 3,
                "n_rollouts": 4,
                "experiment": {"lr": 1e-4, "batch_size": 16},
                "method_overrides": overrides,
            },
        }
    )


def test_a_method_override_gives_that_method_its_own_budget_and_no_other() -> None:
    spec = _override_spec({"bc": {"epochs": 5, "lr": 1e-3}})
    bc, mask = (cell.experiment_config() for cell in expand_cells(spec))
    assert (bc.epochs, bc.lr, bc.batch_size) == (5, 1e-3, 16)
    assert (mask.epochs, mask.lr, mask.batch_size) == (3, 1e-4, 16)
    assert parse_sweep(spec.to_dict()) == spec
    # Without overrides the file reads as it did before the key existed (store files compare).
    assert "method_overrides" not in _override_spec({}).to_dict()["settings"]


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"vae-x": {"lr": 1e-3}}, "method_overrides: unknown key 'vae-x'"),
        ({"bc": {"colour": 1}}, "method_overrides.bc: unknown key 'colour'"),
        ({"bc": {"seed": 1}}, "method_overrides.bc.seed: set by grid.seeds"),
        ({"bc": {"epochs": -1}}, "method_overrides.bc.epochs"),
        ({"bc": 0.001}, "method_overrides.bc: expected a mapping"),
    ],
)
def test_a_bad_method_override_names_its_key(overrides: object, message: str) -> None:
    with pytest.raises(SweepSpecError, match=re.escape(message)):
        _override_spec(overrides)


@pytest.mark.parametrize(
    ("edits", "message"),
    [
        ([("seeds: [0]", "seeds: [0")], "not valid YAML"),
        ([("settings:", "colour: red\nsettings:")], "unknown key 'colour'; allowed keys"),
        ([("[bc, transmask]", "[bc, vea]")], "grid.methods[1]: unknown method 'vea'; known: ['bc'"),
        ([("seeds: [0]", "seeds: 0")], "grid.seeds: expected a list, actual type: int"),
        ([("seeds: [0]", "seeds: []")], "grid.seeds: must list at least one value"),
        (
            [("pick-place-v0", "nope-v0")],
            "grid.scenes[0]: unknown scene 'TransMask/metaworld-nope-v0'; known: [",
        ),
        (
            [("heads: [mlp]", "heads: [dit]")],
            "grid.heads[0]: unknown head 'dit'; known: ['dp', 'mlp']",
        ),
        ([("[bc, transmask]", "[bc, bc]")], "grid.methods[1]: 'bc' is listed twice"),
        ([("epochs: 1", "epochs: ten")], "settings.epochs: expected an int, actual type: str"),
        ([("  epochs: 1\n", "")], "settings: missing key 'epochs'"),
        (
            [("distractors: 2", "distractor: 2")],
            "settings.scene_kwargs: unknown scene keyword 'distractor' for "
            "TransMask/metaworld-pick-place-v0; allowed: [",
        ),
        (
            [("obs_mode: privileged", "obs_mode: rgbd")],
            "settings.scene_kwargs: Unknown obs_mode 'rgbd'; choose one of ['privileged'",
        ),
        (
            [("distractors: 2", "distractors: 9")],
            "settings.scene_kwargs: distractors=9 is out of range; use 0 to 8 distractors",
        ),
        (
            [("distractors: 2", "distractors: 2\n    split: ood")],
            "settings.scene_kwargs.split: set by settings.splits",
        ),
        ([("n_envs: 1", "n_envs: 1\n    epochs: 3")], "settings.experiment.epochs: set by"),
        ([("n_envs: 1", "n_envs: 0")], "n_envs must be >= 1, got 0"),
    ],
)
def test_bad_sweep_files_say_what_is_wrong(
    tmp_path: Path, edits: list[tuple[str, str]], message: str
) -> None:
    text = TINY.read_text()
    for old, new in edits:
        assert old in text
        text = text.replace(old, new)
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(SweepSpecError) as caught:
        load_sweep(path)
    assert message in str(caught.value)
    assert str(caught.value).startswith(str(path))


def test_overrides_are_validated_like_the_file(demo_cache: Path) -> None:
    spec = tiny_spec(demo_cache, "grid.seeds=[0, 1]", "settings.n_rollouts=5")
    assert spec.grid.seeds == (0, 1) and spec.settings.n_rollouts == 5
    with pytest.raises(SweepSpecError, match=r"grid.n_demos\[0\]: must be >= 1, got 0"):
        tiny_spec(demo_cache, "grid.n_demos=[0]")
    with pytest.raises(SweepSpecError, match=r"expected KEY\.PATH=VALUE"):
        tiny_spec(demo_cache, "settings.epochs")


def test_the_paper_sweep_file_validates() -> None:
    spec = load_sweep(PAPER)
    assert spec.grid.methods == ("bc", "transmask", "transmask-sparsemax-3rows")
    assert spec.grid.seeds == (0, 1, 2) and spec.grid.n_demos == (100,)
    assert spec.settings.n_rollouts == 100
    assert len(expand_cells(spec)) == 6 * 3 * 3


@pytest.mark.parametrize("path", sorted(TINY.parent.glob("*.yaml")), ids=lambda path: path.stem)
def test_every_checked_in_sweep_file_validates_and_expands(path: Path) -> None:
    spec = load_sweep(path)
    cells = [*expand_cells(spec), *expand_rl_cells(spec)]
    assert cells and len({cell.cell_id for cell in cells}) == len(cells)


def test_the_zero_distractor_row_moves_no_distractor() -> None:
    spec = load_sweep(TINY.with_name("paper_privileged_0d.yaml"))
    assert spec.grid.scenes == load_sweep(PAPER).grid.scenes
    assert {cell.scene_kwargs["distractors"] for cell in expand_cells(spec)} == {0}
    assert not {"ood-distractors", "ood-lookalike"} & set(spec.settings.splits)


# --------------------------------------------------------------------------- command line


def test_sweep_and_report_subcommands(resumed, capsys: pytest.CaptureFixture[str]) -> None:
    from transmask_gym.cli import main

    out = str(resumed["out"])
    cache = f"settings.experiment.cache_dir={resumed['spec'].settings.experiment['cache_dir']}"
    store = str(resumed["out"] / "store")
    argv = ["sweep", str(TINY), "--out", out, "--store", store, "--no-progress", "--set", cache]
    argv.append(SHORT_EPISODES)
    assert main(argv) == 0  # the finished cells' records are adopted into the new store
    assert "2 cells: 2 already done, 0 finished now" in capsys.readouterr().out
    assert main(["report", out]) == 0
    assert "report.md" in capsys.readouterr().out


def test_subcommands_report_user_errors_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from transmask_gym.cli import main

    bad = tmp_path / "bad.yaml"
    bad.write_text(TINY.read_text().replace("[bc, transmask]", "[bc, vea]"))
    with pytest.raises(SystemExit) as caught:
        main(["sweep", str(bad), "--out", str(tmp_path / "out")])
    assert caught.value.code == 2
    assert "grid.methods[1]: unknown method 'vea'" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["report", str(tmp_path)])
    assert "sweep.json is missing" in capsys.readouterr().err


def test_every_keyword_a_scene_takes_is_accepted_in_a_sweep(demo_cache: Path) -> None:
    keywords = "settings.scene_kwargs={distractor_range: [1, 3], light_intensity: [0.5, 1.5]}"
    spec = tiny_spec(demo_cache, keywords)
    assert spec.settings.scene_kwargs["distractor_range"] == [1, 3]
    robosuite_only = "settings.scene_overrides={TransMask/metaworld-pick-place-v0: {hard_reset: 1}}"
    with pytest.raises(
        SweepSpecError, match="unknown scene keyword 'hard_reset' for TransMask/metaworld"
    ):
        tiny_spec(demo_cache, robosuite_only)


def test_a_sweep_refuses_a_scene_keyword_as_the_experiment_config_does(demo_cache: Path) -> None:
    from transmask_gym.training.experiment import ExperimentConfig

    with pytest.raises(ValueError) as direct:
        ExperimentConfig(scene="TransMask/metaworld-pick-place-v0", scene_kwargs={"hard_reset": 1})
    with pytest.raises(SweepSpecError) as swept:
        tiny_spec(demo_cache, "settings.scene_kwargs={hard_reset: 1}")
    assert "unknown scene keyword 'hard_reset'" in str(direct.value)
    assert str(direct.value) in str(swept.value)


def test_a_scene_override_takes_that_scenes_own_keywords() -> None:
    lift = "TransMask/robosuite-lift-v0"
    spec = parse_sweep(
        {
            "grid": {
                "scenes": ["TransMask/metaworld-push-v0", lift],
                "methods": ["bc"],
                "heads": ["mlp"],
                "n_demos": [2],
                "seeds": [0],
            },
            "settings": {
                "epochs": 1,
                "n_rollouts": 2,
                "scene_kwargs": {"light_intensity": [0.5, 1.5]},
                "scene_overrides": {lift: {"hard_reset": False}},
            },
        }
    )
    push, lifted = expand_cells(spec)
    assert lifted.experiment_config().scene_kwargs == {
        "light_intensity": [0.5, 1.5],
        "hard_reset": False,
    }
    assert "hard_reset" not in push.experiment_config().scene_kwargs
    shared = {**spec.to_dict(), "settings": {**spec.to_dict()["settings"], "scene_overrides": {}}}
    shared["settings"]["scene_kwargs"] = {"hard_reset": False}  # Meta-World has no such keyword
    with pytest.raises(SweepSpecError, match="for TransMask/metaworld-push-v0; allowed: "):
        parse_sweep(shared)


def test_the_sweep_package_and_the_cli_import_in_no_circle() -> None:
    grimp = pytest.importorskip("grimp")
    graph = grimp.build_graph("transmask_gym")
    ours = {m for m in graph.modules if m.startswith("transmask_gym.sweep")}
    ours.add("transmask_gym.cli")
    circles = [
        (module, imported)
        for module in sorted(ours)
        for imported in sorted(graph.find_modules_directly_imported_by(module) & ours)
        if graph.find_shortest_chain(imported, module) is not None
    ]
    assert circles == []
