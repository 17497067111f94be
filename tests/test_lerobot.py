"""LeRobot datasets in and out, and load_policy: real Meta-World demonstrations, tiny training."""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
import torch

import transmask_gym
from transmask_gym.cli import main
from transmask_gym.data import CollectConfig, DemoSet, load_or_collect
from transmask_gym.lerobot import (
    LeRobotDatasetError,
    export_lerobot,
    load_lerobot,
)
from transmask_gym.training import TrainConfig, mask_summary, train_policy

TINY_DP = {
    "pred_horizon": 4,
    "action_horizon": 2,
    "down_dims": [16, 32],
    "step_embed_dim": 16,
    "inference_steps": 2,
    "trace_inference": False,
}
DATA_FILE = "data/chunk-000/file-000.parquet"


@pytest.fixture(scope="module")
def cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("cache")


@pytest.fixture(scope="module")
def collect(cache: Path) -> CollectConfig:
    return CollectConfig(n_demos=3, seed=0, cache_dir=str(cache), progress=False)


@pytest.fixture(scope="module")
def demos(collect: CollectConfig) -> DemoSet:
    return load_or_collect(collect)[0]


@pytest.fixture(scope="module")
def exported(demos: DemoSet, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("lerobot") / "pick-place"
    export_lerobot(demos, out)
    return out


def _copy(exported: Path, tmp_path: Path) -> Path:
    copy = tmp_path / "copy"
    shutil.copytree(exported, copy)
    return copy


def _rewrite_data(root: Path, change: Any) -> None:
    table = pq.read_table(root / DATA_FILE)
    pq.write_table(change(table), root / DATA_FILE)


def _replace_column(table: pa.Table, name: str, values: np.ndarray) -> pa.Table:
    index = table.column_names.index(name)
    column = pa.FixedSizeListArray.from_arrays(pa.array(values.reshape(-1)), values.shape[1])
    return table.set_column(index, name, column)


def test_export_writes_v3_layout_and_import_gives_the_same_set(
    demos: DemoSet, exported: Path
) -> None:
    info = json.loads((exported / "meta/info.json").read_text())
    assert info["codebase_version"] == "v3.0" and info["fps"] == 80
    assert info["total_episodes"] == 3 and info["total_frames"] == demos.n_transitions
    state = info["features"]["observation.state"]
    assert state["shape"] == [demos.layout.size]
    assert state["names"] == demos.layout.element_names()
    assert info["transmask_gym"]["manifest"]["state_layout"] == demos.manifest["state_layout"]
    for name in ("stats.json", "tasks.parquet", "episodes/chunk-000/file-000.parquet"):
        name = f"meta/{name}"
        assert (exported / name).is_file(), name
    frames = pq.read_table(exported / DATA_FILE).to_pydict()
    assert frames["episode_index"][: len(demos.trajectories[0])] == [0] * len(demos.trajectories[0])
    assert sum(frames["next.success"]) == 3 and sum(frames["next.done"]) == 3
    episodes = pq.read_table(exported / "meta/episodes/chunk-000/file-000.parquet").to_pydict()
    assert episodes["length"] == [len(t) for t in demos.trajectories]
    assert episodes["dataset_to_index"][-1] == demos.n_transitions

    imported = load_lerobot(exported)
    assert imported.seeds == demos.seeds
    assert imported.layout == demos.layout
    assert imported.manifest["action_space"] == demos.manifest["action_space"]
    assert imported.manifest["scene"] == demos.manifest["scene"]
    for native, back in zip(demos.trajectories, imported.trajectories, strict=True):
        np.testing.assert_array_equal(back.obs, native.obs)
        np.testing.assert_array_equal(back.acts, native.acts)
        assert back.terminal == native.terminal


def test_train_on_export_through_cli_acts_as_training_on_the_native_set(
    collect: CollectConfig, demos: DemoSet, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    dataset, run = tmp_path / "dataset", tmp_path / "run"
    common = ["--n-demos", "3", "--cache-dir", str(collect.cache_dir), "--no-progress"]
    assert main(["export", "--format", "lerobot", "--out", str(dataset), *common]) == 0
    assert "exported 3 episodes" in capsys.readouterr().out
    argv = ["train", "--dataset", str(dataset), "--epochs", "2", "--batch-size", "32"]
    assert main([*argv, "--out", str(run), "--no-progress"]) == 0
    config = TrainConfig(epochs=2, batch_size=32, progress=False)
    native = train_policy(config, demos)
    deployed = transmask_gym.load_policy(run)
    observations = demos.observations()
    expected, _ = native.policy.predict(observations, deterministic=True)
    actual, _ = deployed.policy.predict(observations, deterministic=True)
    np.testing.assert_array_equal(actual, expected)


def test_load_policy_drives_a_scene_episode(demos: DemoSet, tmp_path: Path) -> None:
    config = TrainConfig(epochs=1, batch_size=32, progress=False)
    trained = train_policy(config, demos, tmp_path)
    policy = transmask_gym.load_policy(tmp_path)
    assert policy.layout == demos.layout and policy.device == torch.device("cpu")
    env = gymnasium.make(policy.scene, **policy.scene_keywords)
    try:
        observation, _ = env.reset(seed=0)
        policy.reset()
        for _ in range(20):
            action = policy.act(observation)
            expected, _ = trained.policy.predict(observation, deterministic=True)
            np.testing.assert_allclose(action, expected, rtol=0, atol=1e-6)
            assert action.shape == (4,) and np.all(np.abs(action) <= 1.0)
            observation, _, terminated, truncated, _ = env.step(action)
            assert not (terminated or truncated)
    finally:
        env.close()
    with pytest.raises(ValueError, match=r"shape \(42,\)"):
        policy.act(np.zeros(41))
    with pytest.raises(ValueError, match="NaN or inf"):
        policy.act(np.full(42, np.nan))


def test_load_policy_keeps_the_dp_history_and_plan(demos: DemoSet, tmp_path: Path) -> None:
    config = TrainConfig(head="dp", head_kwargs=TINY_DP, epochs=1, batch_size=32, progress=False)
    trained = train_policy(config, demos, tmp_path)
    policy = transmask_gym.load_policy(tmp_path)
    episode = demos.trajectories[0].obs[:6]

    def actions() -> np.ndarray:
        policy.reset()
        return np.stack([policy.act(obs) for obs in episode])

    first = actions()
    np.testing.assert_array_equal(actions(), first)  # reset() starts the same episode again
    reference = trained.policy
    expected = [
        reference.predict(obs[None], episode_start=np.array([step == 0]))[0][0]
        for step, obs in enumerate(episode)
    ]
    np.testing.assert_allclose(first, np.stack(expected), rtol=0, atol=1e-6)


def test_v21_layout_with_a_user_layout_file(exported: Path, demos: DemoSet, tmp_path: Path) -> None:
    # A v2.1 dataset as LeRobot 0.3 wrote it: a parquet file per episode, meta/episodes.jsonl,
    # and nothing of this library's own metadata.
    root = tmp_path / "v21"
    info = json.loads((exported / "meta/info.json").read_text())
    del info["transmask_gym"]
    info["codebase_version"] = "v2.1"
    info["features"]["observation.state"]["names"] = None
    info["data_path"] = "data/chunk-{episode_chunk:03d}/episode_{episode_index:06d}.parquet"
    table = pq.read_table(exported / DATA_FILE)
    episodes = np.asarray(table.column("episode_index"))
    (root / "meta").mkdir(parents=True)
    (root / "data/chunk-000").mkdir(parents=True)
    (root / "meta/info.json").write_text(json.dumps(info))
    lines = []
    for episode in range(3):
        rows = table.filter(pa.array(episodes == episode))
        pq.write_table(rows, root / f"data/chunk-000/episode_{episode:06d}.parquet")
        lines.append(json.dumps({"episode_index": episode, "length": rows.num_rows}))
    (root / "meta/episodes.jsonl").write_text("\n".join(lines))

    plain = load_lerobot(root)
    assert plain.layout.names[0] == "observation.state[0]" and plain.layout.size == 42
    assert not plain.manifest["source"]["relevance_known"]
    for native, back in zip(demos.trajectories, plain.trajectories, strict=True):
        np.testing.assert_array_equal(back.acts, native.acts)
        np.testing.assert_array_equal(back.obs[:-1], native.obs[:-1])
    trained = train_policy(TrainConfig(epochs=1, batch_size=32, progress=False), plain)
    summary = mask_summary(trained.policy, trained.layout)
    assert summary is not None and summary["auroc"] is None and len(summary["importance"]) == 42

    layout_file = tmp_path / "layout.yaml"
    layout_file.write_text(
        "groups:\n  - {name: robot, size: 4, relevant: true}\n  - {name: rest, size: 38}\n"
    )
    grouped = load_lerobot(root, layout=layout_file)
    assert grouped.layout.names == ["robot", "rest"]
    assert grouped.manifest["source"]["relevance_known"]
    layout_file.write_text("groups:\n  - {name: robot, size: 4}\n")
    with pytest.raises(ValueError, match="covers 4 state elements, but the state has 42"):
        load_lerobot(root, layout=layout_file)


def test_bad_datasets_give_clear_errors(exported: Path, tmp_path: Path) -> None:
    with pytest.raises(LeRobotDatasetError, match=r"meta/info.json is missing"):
        load_lerobot(tmp_path)
    with pytest.raises(LeRobotDatasetError, match=r"no feature 'observation.joints'.*--state-keys"):
        load_lerobot(exported, state_keys=("observation.joints",))
    with pytest.raises(LeRobotDatasetError, match=r"episode 0 has 5\d frames, fewer than 500"):
        load_lerobot(exported, min_episode_length=500)

    root = _copy(exported, tmp_path)
    info = json.loads((root / "meta/info.json").read_text())
    info["features"]["action"]["shape"] = [3]
    (root / "meta/info.json").write_text(json.dumps(info))
    with pytest.raises(LeRobotDatasetError, match=r"'action' is declared of shape \[3\]"):
        load_lerobot(root)
    info["features"]["action"]["shape"] = [4]
    info["codebase_version"] = "v1.6"
    (root / "meta/info.json").write_text(json.dumps(info))
    with pytest.raises(LeRobotDatasetError, match=r"codebase_version 'v1\.6'"):
        load_lerobot(root)
    info["codebase_version"] = "v3.0"
    (root / "meta/info.json").write_text(json.dumps(info))

    states = np.stack(pq.read_table(root / DATA_FILE).column("observation.state").to_numpy(False))
    states[7, 3] = np.nan
    _rewrite_data(root, lambda t: _replace_column(t, "observation.state", states))
    with pytest.raises(LeRobotDatasetError, match=r"non-finite values .* in 1 frames, .*episode 0"):
        load_lerobot(root)
    _rewrite_data(root, lambda t: t.drop_columns(["action"]))
    with pytest.raises(LeRobotDatasetError, match=r"has no columns \['action'\]"):
        load_lerobot(root)


def test_short_episodes_are_refused_for_the_dp_head(
    exported: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["train", "--dataset", str(exported), "--head", "dp", "--out", str(tmp_path)]
    with pytest.raises(SystemExit):
        main([*argv, "--head-kwargs", json.dumps({"pred_horizon": 64, "action_horizon": 8})])
    message = capsys.readouterr().err
    assert "episode 0 has" in message and "fewer than 64" in message and "pred_horizon" in message


def test_stored_camera_frames_become_one_video_per_camera(cache: Path, tmp_path: Path) -> None:
    import cv2

    visual = CollectConfig(
        n_demos=1,
        obs_mode="boxes",
        scene_kwargs={"image_size": 32, "box_source": "projected"},
        store_images=True,
        cache_dir=str(cache),
        progress=False,
    )
    demos = load_or_collect(visual)[0]
    summary = export_lerobot(demos, tmp_path / "visual")
    info = json.loads((summary.path / "meta/info.json").read_text())
    episodes = pq.read_table(summary.path / "meta/episodes/chunk-000/file-000.parquet")
    for role in demos.manifest["images"]["roles"]:
        key = f"observation.images.{role}"
        assert info["features"][key]["dtype"] == "video"
        assert info["features"][key]["shape"] == [32, 32, 3]
        video = summary.path / info["video_path"].format(video_key=key, chunk_index=0, file_index=0)
        capture = cv2.VideoCapture(str(video))
        assert capture.get(cv2.CAP_PROP_FRAME_COUNT) == demos.n_transitions
        capture.release()
        assert episodes.column(f"videos/{key}/from_timestamp").to_pylist() == [0.0]
    assert load_lerobot(summary.path).n_transitions == demos.n_transitions
    with pytest.raises(ValueError, match="stores no camera frames"):
        export_lerobot(load_lerobot(summary.path), tmp_path / "again", images=True, fps=80)
