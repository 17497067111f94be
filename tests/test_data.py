"""Demonstration collection, the on-disk format and the cache, on a real Meta-World scene."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from transmask_gym.data import (
    CollectConfig,
    CollectionError,
    DemoFileError,
    SceneConfig,
    cache_key,
    collect_demonstrations,
    derive_seeds,
    load_demoset,
    load_or_collect,
    save_demoset,
)
from transmask_gym.data.storage import DATA_FILE, MANIFEST_FILE
from transmask_gym.layout import StateLayout

SCENE = "TransMask/metaworld-pick-place-v0"


@pytest.fixture(scope="module")
def cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("demo-cache")


@pytest.fixture(scope="module")
def collected(cache: Path) -> tuple[CollectConfig, object, bool]:
    config = CollectConfig(scene=SCENE, n_demos=3, seed=7, cache_dir=str(cache), progress=False)
    demos, hit = load_or_collect(config)
    return config, demos, hit


def test_collect_keeps_successful_demos_with_a_full_manifest(collected) -> None:
    _, demos, hit = collected
    assert not hit
    assert len(demos.trajectories) == 3
    manifest = demos.manifest
    assert manifest["scene"] == SCENE
    assert manifest["split"] == "id" and manifest["keywords"]["split"] == "id"
    assert manifest["keywords"]["distractors"] == 4
    assert manifest["seed"] == 7 and manifest["n_demos"] == 3
    assert manifest["attempts"] == 3 + manifest["discarded"]
    assert "metaworld" in manifest["expert"].lower()
    assert manifest["versions"]["metaworld"] == "3.1.1"
    layout = StateLayout.from_dict(manifest["state_layout"])
    for trajectory in demos.trajectories:
        assert trajectory.obs.shape == (len(trajectory) + 1, layout.size)
        assert trajectory.obs.dtype == np.float32
        assert trajectory.terminal  # ended by success, not by the time limit
        assert np.all(np.abs(trajectory.acts) <= 1.0)
    tried = derive_seeds(7, "demos", manifest["attempts"])
    assert demos.seeds == [seed for seed in tried if seed in demos.seeds]
    assert demos.seeds[-1] == tried[-1]  # collection stops at the N-th success


def test_second_collect_hits_the_cache_with_identical_data(collected) -> None:
    config, demos, _ = collected
    again, hit = load_or_collect(config)
    assert hit
    assert again.path == demos.path
    assert all(a == b for a, b in zip(again.trajectories, demos.trajectories, strict=True))


def test_cache_key_changes_with_every_keyword() -> None:
    base = CollectConfig(scene=SCENE, n_demos=3, seed=7)
    variants = [
        CollectConfig(scene=SCENE, n_demos=4, seed=7),
        CollectConfig(scene=SCENE, n_demos=3, seed=8),
        CollectConfig(scene=SCENE, n_demos=3, seed=7, distractors=2),
        CollectConfig(scene=SCENE, n_demos=3, seed=7, scene_kwargs={"table": "marble"}),
        CollectConfig(scene="TransMask/metaworld-push-v0", n_demos=3, seed=7),
    ]
    keys = {cache_key(base), *(cache_key(v) for v in variants)}
    assert len(keys) == len(variants) + 1


def _copy_set(demos, target: Path) -> Path:
    return save_demoset(demos, target)


def test_truncated_data_file_is_detected(collected, tmp_path: Path) -> None:
    _, demos, _ = collected
    directory = _copy_set(load_demoset(demos.path), tmp_path / "set")
    data = directory / DATA_FILE
    data.write_bytes(data.read_bytes()[:-100])
    with pytest.raises(DemoFileError, match="truncated"):
        load_demoset(directory)


def test_corrupt_data_file_is_detected(collected, tmp_path: Path) -> None:
    _, demos, _ = collected
    directory = _copy_set(load_demoset(demos.path), tmp_path / "set")
    data = directory / DATA_FILE
    content = bytearray(data.read_bytes())
    content[len(content) // 2] ^= 0xFF
    data.write_bytes(bytes(content))
    with pytest.raises(DemoFileError, match="sha256"):
        load_demoset(directory)


def test_missing_manifest_or_directory_is_reported(collected, tmp_path: Path) -> None:
    _, demos, _ = collected
    directory = _copy_set(load_demoset(demos.path), tmp_path / "set")
    (directory / MANIFEST_FILE).unlink()
    with pytest.raises(DemoFileError, match=r"manifest\.json is missing"):
        load_demoset(directory)
    with pytest.raises(DemoFileError, match="does not exist"):
        load_demoset(tmp_path / "nowhere")


def test_manifest_that_lies_about_n_is_rejected(collected, tmp_path: Path) -> None:
    _, demos, _ = collected
    directory = _copy_set(load_demoset(demos.path), tmp_path / "set")
    manifest = json.loads((directory / MANIFEST_FILE).read_text())
    manifest["n_demos"] = 5
    (directory / MANIFEST_FILE).write_text(json.dumps(manifest))
    with pytest.raises(DemoFileError, match="shapes"):
        load_demoset(directory)


def test_damaged_cache_entry_is_never_silently_used(collected, tmp_path: Path) -> None:
    config, demos, _ = collected
    cache_dir = tmp_path / "cache"
    directory = cache_dir / cache_key(config)
    save_demoset(load_demoset(demos.path), directory)
    data = directory / DATA_FILE
    data.write_bytes(data.read_bytes()[:1000])
    damaged = CollectConfig(**{**vars(config), "cache_dir": str(cache_dir)})
    with pytest.raises(DemoFileError, match="collect again"):
        load_or_collect(damaged)


def test_failed_episodes_are_discarded_and_counted() -> None:
    # A time limit shorter than the expert's fastest episode: nothing succeeds.
    config = CollectConfig(
        scene=SCENE,
        n_demos=1,
        seed=0,
        max_attempts_factor=1.0,
        scene_kwargs={"max_episode_steps": 5},
        progress=False,
    )
    with pytest.raises(CollectionError, match=r"succeeded in only 0 of 3 episodes"):
        collect_demonstrations(config)


def test_unknown_scene_lists_the_known_ones() -> None:
    with pytest.raises(ValueError, match="known scenes"):
        collect_demonstrations(CollectConfig(scene="TransMask/nope-v0", n_demos=1, progress=False))


def test_scene_config_rejects_reserved_or_malformed_keywords() -> None:
    with pytest.raises(ValueError, match="distractors"):
        SceneConfig(scene_kwargs={"distractors": 2})
    with pytest.raises(ValueError, match="JSON object"):
        SceneConfig(scene_kwargs="[1, 2]")  # type: ignore[arg-type]
    assert SceneConfig(scene_kwargs='{"table": "marble"}').scene_kwargs == {"table": "marble"}  # type: ignore[arg-type]
