"""VINN and CLASS on real demonstrations: the kNN policy, BYOL, DTW pair weights, CLASS's
contrastive loss, the collection's table mix, and the three registry methods end to end."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
import torch

from transmask_gym.baselines.byol import BYOLConfig, train_state_byol
from transmask_gym.baselines.class_baseline import fit_class_encoder
from transmask_gym.baselines.dtw_pairs import (
    dtw_distances,
    future_action_chunks,
    pair_weights,
    rank_weights,
)
from transmask_gym.baselines.encoders import EncoderExtractor, MLPEncoder, encoder_config
from transmask_gym.baselines.knn import KNNPolicy, knn_over_encoder
from transmask_gym.baselines.protocol import training_extractor
from transmask_gym.baselines.supcon import ContrastiveConfig, train_class_encoder
from transmask_gym.data.cache import cache_key, load_or_collect
from transmask_gym.data.collect import CollectConfig
from transmask_gym.data.scene_config import SceneConfig, make_scene_env
from transmask_gym.data.storage import DemoSet
from transmask_gym.training.bc_train import TrainConfig, TrainedPolicy
from transmask_gym.training.evaluate import evaluate_policy_success, pin_visual_weights
from transmask_gym.training.experiment import ExperimentConfig, run_experiment
from transmask_gym.training.train import train_policy

SCENE = "TransMask/metaworld-pick-place-v0"
torch.set_num_threads(1)  # small networks: one thread is fastest on a shared CPU
TINY_BYOL = BYOLConfig(
    epochs=20, batch_size=32, hidden=(32,), embed_dim=8, projection_size=16, projection_hidden=32
)


@pytest.fixture(scope="module")
def demos(tmp_path_factory: pytest.TempPathFactory) -> DemoSet:
    cache = tmp_path_factory.mktemp("cache")
    config = CollectConfig(scene=SCENE, distractors=1, n_demos=3, cache_dir=str(cache))
    return load_or_collect(config)[0]


def _bank(demos: DemoSet) -> tuple[np.ndarray, np.ndarray]:
    return demos.observations(), np.concatenate([t.acts for t in demos.trajectories])


def _knn(demos: DemoSet, k: int, temperature: float = 1.0) -> KNNPolicy:
    encoder, _ = train_state_byol(demos.observations(), TINY_BYOL, seed=0)
    return knn_over_encoder(encoder, demos, k=k, temperature=temperature)


def test_knn_returns_the_demo_action_exactly_on_a_demo_observation(demos: DemoSet) -> None:
    observations, actions = _bank(demos)
    policy = _knn(demos, k=1)
    predicted, _ = policy.predict(
        observations, episode_start=np.ones(len(observations), bool), deterministic=True
    )
    np.testing.assert_array_equal(predicted, actions)


def test_knn_averages_k_neighbours_with_softmax_of_minus_distance(demos: DemoSet, tmp_path) -> None:
    observations, actions = _bank(demos)
    policy = _knn(demos, k=4, temperature=0.5)
    query = observations[5:7] + 0.01
    predicted, _ = policy.predict(query, deterministic=True)
    with torch.no_grad():
        embedded = policy.features_extractor(torch.as_tensor(query))
        bank = policy.bank_embeddings
    distance = torch.cdist(embedded, bank).numpy()
    expected = []
    for row in distance:
        nearest = np.argsort(row)[:4]
        weights = np.exp(-row[nearest] / 0.5)
        expected.append((weights / weights.sum()) @ actions[nearest])
    np.testing.assert_allclose(predicted, np.clip(expected, -1, 1), atol=1e-5)
    policy.save(str(tmp_path / "knn.pt"))
    loaded = KNNPolicy.load(str(tmp_path / "knn.pt"))
    np.testing.assert_array_equal(loaded.predict(query, deterministic=True)[0], predicted)


def test_knn_rejects_k_larger_than_the_demo_set(demos: DemoSet) -> None:
    encoder = MLPEncoder(**encoder_config(demos.observations(), hidden=(4,), embed_dim=2))
    with pytest.raises(ValueError, match="larger than the demonstration set"):
        knn_over_encoder(encoder, demos, k=demos.n_transitions + 1)


def test_state_byol_loss_decreases(demos: DemoSet) -> None:
    _, curve = train_state_byol(demos.observations(), TINY_BYOL, seed=0)
    assert np.mean(curve[-3:]) < 0.7 * curve[0], curve


def test_dtw_weights_rank_an_identical_chunk_above_a_reversed_one(demos: DemoSet) -> None:
    chunks = future_action_chunks([t.acts for t in demos.trajectories], horizon=16)
    anchor = chunks[10]
    others = chunks[::7]
    stack = np.concatenate([anchor[None], anchor[None], anchor[::-1][None], others])
    weights = rank_weights(dtw_distances(stack), len(stack), quantile=0.1).dense()
    assert weights[0, 1] == pytest.approx(1.0)
    assert weights[0, 1] > weights[0, 2]
    assert weights[0, 0] == 0.0
    np.testing.assert_array_equal(weights, weights.T)


def test_class_contrastive_pretraining_lowers_its_loss(demos: DemoSet) -> None:
    actions = [t.acts for t in demos.trajectories]
    config = ContrastiveConfig(steps=60, batch_size=64, hidden=(32,), embed_dim=8, quantile=0.05)
    weights = pair_weights(actions, config.horizon, config.quantile)
    _, curve = train_class_encoder(demos.observations(), actions, config, seed=0, weights=weights)
    assert np.mean(curve[-10:]) < np.mean(curve[:10]), (curve[:10], curve[-10:])


def test_table_mix_collects_on_both_tables(tmp_path) -> None:
    config = CollectConfig(
        scene=SCENE, distractors=1, n_demos=2, table_mix=("id", "ood"), cache_dir=str(tmp_path)
    )
    assert config.table_mix == ("wood", "marble")
    assert [part.scene_kwargs["table"] for part, _ in config.parts()] == ["wood", "marble"]
    demos, _ = load_or_collect(config)
    assert demos.manifest["table_mix"] == ["wood", "marble"]
    assert demos.manifest["tables"] == ["wood", "marble"]
    assert len(set(demos.seeds)) == 2
    plain = CollectConfig(scene=SCENE, distractors=1, n_demos=2, cache_dir=str(tmp_path))
    assert cache_key(config) != cache_key(plain)
    assert "table_mix" not in load_or_collect(plain)[0].manifest


def test_table_mix_rejects_an_unknown_texture_and_a_second_table_keyword() -> None:
    with pytest.raises(ValueError, match=r"unknown table texture.*'plaid'.*known textures"):
        CollectConfig(scene=SCENE, table_mix=("wood", "plaid"))
    with pytest.raises(ValueError, match="either table_mix or scene_kwargs"):
        CollectConfig(scene=SCENE, table_mix=("id", "ood"), scene_kwargs={"table": "granite"})
    with pytest.raises(ValueError, match="at least two different tables"):
        CollectConfig(scene=SCENE, table_mix=("wood", "id"))


# --- the registry's vinn / class / class-mlp, end to end on a real scene ----------------------

TINY_OPTIONS = {
    "vinn": {"epochs": 3, "batch_size": 32, "hidden": [32], "embed_dim": 8, "k": 3},
    "class": {"steps": 20, "batch_size": 64, "hidden": [32], "embed_dim": 8, "k": 8},
    "class-mlp": {"steps": 20, "batch_size": 64, "hidden": [32], "embed_dim": 8},
}


@pytest.mark.parametrize("method", sorted(TINY_OPTIONS))
def test_each_method_trains_evaluates_and_round_trips_on_a_real_scene(
    demos: DemoSet, tmp_path, method: str
) -> None:
    config = TrainConfig(
        method=method, epochs=1, batch_size=32, progress=False, method_kwargs=TINY_OPTIONS[method]
    )
    trained = train_policy(config, demos, tmp_path / "run")
    loaded = TrainedPolicy.load(tmp_path / "run")
    assert type(loaded.policy) is type(trained.policy)
    observations = demos.observations()
    np.testing.assert_array_equal(
        loaded.policy.predict(observations, deterministic=True)[0],
        trained.policy.predict(observations, deterministic=True)[0],
    )
    scene = SceneConfig(scene=SCENE, distractors=1, scene_kwargs={"max_episode_steps": 15})
    runs = [
        evaluate_policy_success(policy, scene, "ood", 2, seed=3, n_envs=2, progress=False)
        for policy in (trained.policy, loaded.policy)
    ]
    assert runs[0]["episodes"] == 2 and runs[0]["outcomes"] == runs[1]["outcomes"]
    if method == "class-mlp":  # the head trained on the frozen, pre-trained encoder
        options = ContrastiveConfig(**TINY_OPTIONS[method])
        encoder, _ = fit_class_encoder(demos, options, seed=0)
        extractor = training_extractor(loaded.policy)
        assert isinstance(extractor, EncoderExtractor)
        for key, value in encoder.state_dict().items():
            torch.testing.assert_close(extractor.encoder.state_dict()[key], value)
    else:
        assert isinstance(loaded.policy, KNNPolicy)
        assert loaded.metadata["acts"]["k"] == TINY_OPTIONS[method]["k"]


def test_experiment_cell_of_vinn_collects_on_both_tables(tmp_path) -> None:
    config = ExperimentConfig(
        scene=SCENE,
        method="vinn",
        distractors=1,
        n_demos=2,
        n_rollouts=1,
        n_envs=1,
        epochs=1,
        cache_dir=str(tmp_path / "cache"),
        progress=False,
        expert_ceiling=False,
        method_kwargs=TINY_OPTIONS["vinn"],
    )
    result = run_experiment(config, tmp_path / "cell")
    assert result["demos"]["table_mix"] == ["wood", "marble"]
    assert set(result["splits"]) == {"id", "ood"}
    plain = ExperimentConfig(scene=SCENE, method="vinn", table_mix=("none",), n_demos=2)
    assert plain.collect_config().table_mix == ()
    assert ExperimentConfig(scene=SCENE, method="bc").collect_config().table_mix == ()


def test_knn_methods_reject_k_larger_than_the_demo_set_and_an_unknown_table(demos) -> None:
    for method in ("vinn", "class"):
        config = TrainConfig(method=method, progress=False, method_kwargs={"k": 10**6})
        with pytest.raises(ValueError, match="larger than the demonstration set"):
            train_policy(config, demos)
    with pytest.raises(ValueError, match="unknown table texture"):
        ExperimentConfig(scene=SCENE, method="vinn", table_mix=("wood", "plaid"))
    with pytest.raises(ValueError, match="Unknown method_kwargs"):
        TrainConfig(method="class", method_kwargs={"neighbours": 3})


@pytest.mark.slow
def test_vinn_image_mode_byol_on_stored_images_acts_on_the_scenes_own_features(tmp_path) -> None:
    visual = {"image_size": 32, "image_weights": "random"}
    collect = CollectConfig(
        scene=SCENE,
        distractors=1,
        n_demos=2,
        obs_mode="visual",
        store_images=True,
        scene_kwargs=visual,
        cache_dir=str(tmp_path / "cache"),
        progress=False,
    )
    demos, _ = load_or_collect(collect)
    options = {"epochs": 2, "batch_size": 32, "projection_size": 16, "projection_hidden": 32}
    config = TrainConfig(method="vinn", progress=False, method_kwargs={**options, "k": 1})
    trained = train_policy(config, demos, tmp_path / "run")
    assert trained.curve[-1]["loss"] < trained.curve[0]["loss"]
    trunk = (tmp_path / "run" / "vinn_image_trunk.pt").resolve()
    loaded = TrainedPolicy.load(tmp_path / "run")
    assert loaded.metadata["visual"]["image_weights"] == f"file:{trunk}"
    # The evaluation pins the scene's encoder to the BYOL trunk, which computed the bank's
    # features: k = 1 on a demo's first observation returns that demo's first action exactly.
    scene = pin_visual_weights(
        SceneConfig(scene=SCENE, distractors=1, obs_mode="visual", scene_kwargs=visual),
        loaded.metadata["visual"],
    )
    assert scene.scene_kwargs["image_weights"] == str(trunk)
    env = make_scene_env(scene, "id")
    try:
        obs, _ = env.reset(seed=demos.seeds[1])
    finally:
        env.close()
    first = demos.trajectories[0].acts.shape[0]
    np.testing.assert_array_equal(
        loaded.policy.predict(obs, deterministic=True)[0], demos.trajectories[1].acts[0]
    )
    assert loaded.policy.bank_embeddings.shape[0] == first + len(demos.trajectories[1].acts)
    result = evaluate_policy_success(
        loaded.policy,
        dataclasses.replace(scene, scene_kwargs=scene.scene_kwargs | {"max_episode_steps": 5}),
        "ood",
        1,
        n_envs=1,
        progress=False,
    )
    assert result["episodes"] == 1


@pytest.mark.slow
def test_vinn_on_a_pixels_state_embeds_the_images_in_the_state(tmp_path) -> None:
    collect = CollectConfig(
        scene=SCENE,
        distractors=1,
        n_demos=2,
        obs_mode="pixels",
        scene_kwargs={"image_size": 32},
        cache_dir=str(tmp_path / "cache"),
        progress=False,
    )
    demos, _ = load_or_collect(collect)
    options = {"epochs": 2, "batch_size": 32, "projection_size": 16, "projection_hidden": 32}
    config = TrainConfig(method="vinn", progress=False, method_kwargs={**options, "k": 1})
    train_policy(config, demos, tmp_path / "run")
    loaded = TrainedPolicy.load(tmp_path / "run")
    assert type(loaded.policy.features_extractor).__name__ == "PixelEmbeddingExtractor"
    observations, actions = _bank(demos)
    np.testing.assert_array_equal(loaded.policy.predict(observations)[0], actions)


def test_train_command_collects_vinn_demos_on_both_tables_unless_told_none(tmp_path) -> None:
    from transmask_gym.cli import main

    base = ["train", "--scene", SCENE, "--distractors", "1", "--n-demos", "2", "--method", "vinn"]
    base += ["--cache-dir", str(tmp_path / "cache"), "--no-progress"]
    base += ["--method-kwargs", '{"epochs": 1, "batch_size": 16, "k": 2}']
    assert main([*base, "--out", str(tmp_path / "mixed")]) == 0
    assert main([*base, "--table-mix", "none", "--out", str(tmp_path / "plain")]) == 0
    mixed = json.loads((tmp_path / "mixed" / "training.json").read_text())
    plain = json.loads((tmp_path / "plain" / "training.json").read_text())
    assert mixed["demos"]["path"] != plain["demos"]["path"]
    manifests = [
        json.loads((Path(run["demos"]["path"]) / "manifest.json").read_text())
        for run in (mixed, plain)
    ]
    assert manifests[0]["tables"] == ["wood", "marble"] and "table_mix" not in manifests[1]


def test_report_marks_the_rows_trained_on_both_tables() -> None:
    import pandas as pd

    from transmask_gym.sweep.report import table1_markdown

    rows = [
        {
            "method": method,
            "state_type": "privileged",
            "head": "mlp",
            "split": split,
            "task": "pick-place",
            "seed": seed,
            "success_rate": 0.5,
            "table_mix": mix,
        }
        for method, mix in (("bc", None), ("vinn", "wood+marble"))
        for split in ("id", "ood")
        for seed in (0, 1)
    ]
    table = table1_markdown(pd.DataFrame(rows), ["bc", "vinn"], ["mlp"])
    lines = {line.split("|")[1].strip(): line for line in table.splitlines() if "|" in line}
    assert "vinn (trained on both tables: wood+marble)" in lines
    assert "bc" in lines and "bc (trained" not in table
