"""The dev/test split of the covered scenes, and the test sweeps that use it."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from transmask_gym.scenes import scene_specs
from transmask_gym.scenes.benchmark_split import DEV_SCENES, TEST_SCENES, scene_role
from transmask_gym.scenes.metaworld.mt50 import task_family
from transmask_gym.scenes.metaworld.placement import DISTRACTOR_PRESETS
from transmask_gym.sweep.spec import expand_cells, load_sweep

ROOT = Path(__file__).resolve().parents[1]
COVERAGE = ROOT / "transmask_gym" / "scenes" / "metaworld" / "coverage.json"


def test_every_covered_scene_is_dev_or_test_and_never_both() -> None:
    assert not set(DEV_SCENES) & set(TEST_SCENES)
    assert set(DEV_SCENES) | set(TEST_SCENES) == set(scene_specs())


def test_the_test_tasks_span_families_and_the_robosuite_roles_are_fixed() -> None:
    covered = {t for t, v in json.loads(COVERAGE.read_text())["tasks"].items() if v["covered"]}
    metaworld = [s for s in TEST_SCENES if "metaworld" in s]
    names = [s.removeprefix("TransMask/metaworld-").removesuffix("-v0") + "-v3" for s in metaworld]
    assert len(names) >= 12 and set(names) <= covered
    assert len({task_family(n) for n in names}) == len(names)  # one task per family
    assert scene_role("TransMask/robosuite-lift-v0") == "dev"
    assert {scene_role(f"TransMask/robosuite-{t}-v0") for t in ("stack", "push")} == {"test"}
    for tuned in ("pick-place", "push", "dial-turn", "push-back"):
        assert scene_role(f"TransMask/metaworld-{tuned}-v0") == "dev"
    with pytest.raises(ValueError, match="neither a dev nor a test scene"):
        scene_role("MyLab/my-scene-v0")


@pytest.mark.parametrize("name", ["test_privileged", "test_privileged_0d"])
def test_the_test_sweeps_name_only_test_scenes_and_search_nothing(name: str) -> None:
    spec = load_sweep(ROOT / "benchmarks" / "sweeps" / f"{name}.yaml")
    assert {scene_role(s) for s in spec.grid.scenes} == {"test"}
    assert not any(key.startswith("tune_") for key in spec.settings.experiment)
    assert "bc" in spec.grid.methods and "transmask" in spec.grid.methods


@pytest.mark.parametrize(
    ("name", "test_name"),
    [("dev_default", "test_privileged"), ("dev_default_0d", "test_privileged_0d")],
)
def test_the_dev_default_sweeps_name_only_dev_scenes_at_the_test_tables_sizes(
    name: str, test_name: str
) -> None:
    dev = load_sweep(ROOT / "benchmarks" / "sweeps" / f"{name}.yaml")
    test = load_sweep(ROOT / "benchmarks" / "sweeps" / f"{test_name}.yaml")
    assert {scene_role(s) for s in dev.grid.scenes} == {"dev"}
    tuned_before = {f"TransMask/metaworld-{t}-v0" for t in ("pick-place", "push", "dial-turn")}
    assert not tuned_before & set(dev.grid.scenes)
    assert {"bc", "transmask-sparsemax-3rows", "transmask-softmax"} <= set(dev.grid.methods)
    assert (dev.grid.n_demos, dev.grid.seeds) == (test.grid.n_demos, test.grid.seeds)
    assert (dev.settings.epochs, dev.settings.n_rollouts) == (
        test.settings.epochs,
        test.settings.n_rollouts,
    )
    assert dev.settings.experiment == test.settings.experiment
    assert dev.settings.splits == test.settings.splits
    assert dev.settings.scene_kwargs["distractors"] == test.settings.scene_kwargs["distractors"]


def test_the_test_table_places_distractors_by_the_confusion_records() -> None:
    # The preset where some placement confused BC; region (no proxy for a fixture) elsewhere.
    spec = load_sweep(ROOT / "benchmarks" / "sweeps" / "test_privileged.yaml")
    for cell in expand_cells(spec):
        if "metaworld" not in cell.scene:
            continue
        task = cell.scene.removeprefix("TransMask/metaworld-").removesuffix("-v0") + "-v3"
        preset = DISTRACTOR_PRESETS[task]
        expected = preset.placement if preset.confuses else "region"
        assert cell.scene_kwargs["distractor_placement"] == expected, task
