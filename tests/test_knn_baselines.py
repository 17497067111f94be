"""VINN and CLASS building blocks on real demonstrations: kNN policy, BYOL, DTW pair weights,
CLASS's contrastive loss, and the collection's table mix."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from transmask_gym.baselines.byol import BYOLConfig, train_state_byol
from transmask_gym.baselines.dtw_pairs import (
    dtw_distances,
    future_action_chunks,
    pair_weights,
    rank_weights,
)
from transmask_gym.baselines.knn import KNNPolicy, knn_over_encoder
from transmask_gym.baselines.supcon import ContrastiveConfig, train_class_encoder
from transmask_gym.data.cache import cache_key, load_or_collect
from transmask_gym.data.collect import CollectConfig
from transmask_gym.data.storage import DemoSet

SCENE = "TransMask/metaworld-pick-place-v0"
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
    with pytest.raises(ValueError, match="larger than the demonstration set"):
        _knn(demos, k=demos.n_transitions + 1)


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
