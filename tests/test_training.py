"""BC training, the policy head, evaluation and the experiment cell, on a real Meta-World scene."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
import torch
from gymnasium import spaces

from transmask_gym.data import CollectConfig, SceneConfig, load_or_collect
from transmask_gym.masking import NormalizedFlattenExtractor, TransMask
from transmask_gym.training import (
    RESULT_FILE,
    ExperimentConfig,
    TanhActorCriticPolicy,
    TrainConfig,
    TrainedPolicy,
    build_policy,
    evaluate_policy_success,
    get_method,
    run_experiment,
    train_bc,
)

SCENE = "TransMask/metaworld-pick-place-v0"
#: The module's demonstrations and experiment end episodes after 100 steps, not Meta-World's 500:
#: the expert needs fewer, and a policy trained for one epoch fails and would run all 500.
SHORT = {"max_episode_steps": 100}


@pytest.fixture(scope="module")
def cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("train-cache")


@pytest.fixture(scope="module")
def demos(cache: Path):
    config = CollectConfig(
        scene=SCENE, n_demos=3, seed=1, scene_kwargs=SHORT, cache_dir=str(cache), progress=False
    )
    return load_or_collect(config)[0]


@pytest.fixture(scope="module")
def trained(demos, tmp_path_factory: pytest.TempPathFactory) -> tuple[TrainedPolicy, Path]:
    out = tmp_path_factory.mktemp("run")
    config = TrainConfig(
        method="transmask", epochs=6, batch_size=32, checkpoint_every=3, progress=False
    )
    return train_bc(config, demos, out), out


def test_unknown_method_and_head_list_the_known_ones() -> None:
    with pytest.raises(ValueError, match=r"known methods: \['bc', 'bc-pixels', 'class', "):
        get_method("nope")
    with pytest.raises(ValueError, match=r"known heads: \['dp', 'mlp'\]"):
        TrainConfig(head="diffusion")
    with pytest.raises(ValueError, match="known methods"):
        ExperimentConfig(method="nope")


def test_tanh_head_bounds_actions_and_rescales_to_the_action_space() -> None:
    observation_space = spaces.Box(-np.inf, np.inf, shape=(6,), dtype=np.float32)
    action_space = spaces.Box(np.array([0.0, -2.0], np.float32), np.array([4.0, 2.0], np.float32))
    stats = {"input_mean": (0.0,) * 6, "input_std": (1.0,) * 6}
    torch.manual_seed(0)
    policy = build_policy(get_method("bc"), "mlp", observation_space, action_space, stats)
    assert isinstance(policy, TanhActorCriticPolicy)
    obs = torch.as_tensor(np.random.default_rng(0).normal(size=(50, 6)) * 100, dtype=torch.float32)
    with torch.no_grad():
        mean = policy.get_distribution(obs).mode()
    assert float(mean.abs().max()) <= 1.0
    actions, _ = policy.predict(obs.numpy(), deterministic=True)
    expected = policy.unscale_action(mean.numpy())
    np.testing.assert_allclose(actions, expected, rtol=1e-5)
    assert np.all(actions >= action_space.low) and np.all(actions <= action_space.high)


def test_training_writes_curve_checkpoints_and_a_loadable_policy(trained, demos) -> None:
    result, out = trained
    rows = list(csv.DictReader((out / "training_curve.csv").open()))
    assert [int(float(row["epoch"])) for row in rows] == [1, 2, 3, 4, 5, 6]
    assert float(rows[-1]["loss"]) < float(rows[0]["loss"])
    assert sorted(p.name for p in (out / "checkpoints").iterdir()) == [
        "epoch_0003",
        "epoch_0006",
    ]
    loaded = TrainedPolicy.load(out)
    assert isinstance(loaded.policy.features_extractor, TransMask)
    obs = demos.trajectories[0].obs[:7]
    np.testing.assert_allclose(
        loaded.policy.predict(obs, deterministic=True)[0],
        result.policy.predict(obs, deterministic=True)[0],
        rtol=1e-6,
    )
    # The demonstrations' standardisation travels with the policy.
    mean = demos.observations().mean(axis=0)
    np.testing.assert_allclose(
        loaded.policy.features_extractor.standardizer.mean.numpy(), mean, rtol=1e-4, atol=1e-5
    )
    metadata = json.loads((out / "training.json").read_text())
    assert metadata["scene"] == SCENE and metadata["config"]["method"] == "transmask"


def test_bc_and_transmask_share_the_input_standardisation(demos) -> None:
    bc = train_bc(TrainConfig(method="bc", epochs=1, batch_size=32, progress=False), demos)
    assert isinstance(bc.policy.features_extractor, NormalizedFlattenExtractor)
    stats = bc.policy.features_extractor.standardizer
    assert stats.mode == "fixed"
    np.testing.assert_allclose(
        stats.mean.numpy(), demos.observations().mean(axis=0), rtol=1e-4, atol=1e-5
    )


def test_too_few_transitions_for_one_batch_is_a_clear_error(demos) -> None:
    with pytest.raises(ValueError, match="fewer than one batch"):
        train_bc(TrainConfig(epochs=1, batch_size=100_000, progress=False), demos)


def test_evaluation_is_seeded_and_independent_of_the_number_of_envs(trained) -> None:
    result, _ = trained
    scene = SceneConfig(scene=SCENE, scene_kwargs={"max_episode_steps": 40})
    one = evaluate_policy_success(result.policy, scene, "ood", 3, seed=5, n_envs=1, progress=False)
    two = evaluate_policy_success(result.policy, scene, "ood", 3, seed=5, n_envs=2, progress=False)
    assert one["episodes"] == 3 and 0 <= one["successes"] <= 3
    assert one["outcomes"] == two["outcomes"]
    other = evaluate_policy_success(
        result.policy, scene, "ood", 3, seed=6, n_envs=2, progress=False
    )
    assert [o["seed"] for o in other["outcomes"]] != [o["seed"] for o in one["outcomes"]]


def test_an_environment_that_ran_its_queue_stops_simulating() -> None:
    import gymnasium

    from transmask_gym.data.scene_config import make_scene_env
    from transmask_gym.training.evaluate import _SeedQueue

    class CountSteps(gymnasium.Wrapper):
        steps = 0

        def step(self, action):  # type: ignore[no-untyped-def]
            CountSteps.steps += 1
            return self.env.step(action)

    scene = SceneConfig(scene=SCENE, scene_kwargs={"max_episode_steps": 5})
    env = _SeedQueue(CountSteps(make_scene_env(scene, "id")), [3, 4])
    action = np.zeros(env.action_space.shape, dtype=np.float32)
    first, _ = env.reset()
    for _episode in range(2):
        done = False
        while not done:
            observation, _, terminated, truncated, _ = env.step(action)
            done = terminated or truncated
        parked, _ = env.reset()
    assert CountSteps.steps == 10
    assert not np.array_equal(first, observation)
    assert np.array_equal(parked, observation)  # parked: the last observation, no new episode
    for _ in range(3):
        again, _, terminated, truncated, _ = env.step(action)
        assert np.array_equal(again, observation) and not (terminated or truncated)
    assert CountSteps.steps == 10
    env.close()


def test_policy_whose_n_does_not_match_the_scene_is_rejected(trained) -> None:
    result, _ = trained
    scene = SceneConfig(scene=SCENE, distractors=2)
    with pytest.raises(ValueError, match=r"n=42 elements but .* gives n=\d+"):
        evaluate_policy_success(result.policy, scene, "id", 1, progress=False)


def test_run_experiment_writes_the_result_contract(cache: Path, tmp_path: Path) -> None:
    config = ExperimentConfig(
        scene=SCENE,
        method="transmask-sparsemax",
        n_demos=3,
        seed=1,
        epochs=1,
        batch_size=32,
        n_rollouts=2,
        n_envs=2,
        scene_kwargs=SHORT,
        cache_dir=str(cache),
        progress=False,
    )
    result = run_experiment(config, tmp_path)
    assert json.loads((tmp_path / RESULT_FILE).read_text()) == json.loads(json.dumps(result))
    assert set(result["splits"]) == {"id", "ood"}
    for numbers in result["splits"].values():
        assert numbers["episodes"] == 2
        assert numbers["success_rate"] == numbers["successes"] / 2
    assert result["demos"]["cache_hit"]  # the module fixture collected the same set
    assert set(result["importance"]) == set(g["name"] for g in result_layout(tmp_path)["groups"])
    assert 0.0 <= result["auroc"] <= 1.0
    assert "effective_rank" in result["collapse"]
    assert (tmp_path / "mask.png").stat().st_size > 1000
    assert result["wall_time_s"] > 0


def result_layout(run_dir: Path) -> dict:
    return json.loads((run_dir / "policy" / "training.json").read_text())["state_layout"]


@pytest.mark.slow
def test_bc_learns_robosuite_lift_without_distractors(tmp_path: Path) -> None:
    """Plain BC on Lift (issue 11): it failed in distribution until the gripper hold band and
    the quarter-turn cube yaw (measured at this size: 27/30 ID)."""
    lift = SceneConfig(scene="TransMask/robosuite-lift-v0", distractors=0)
    config = CollectConfig(
        scene=lift.scene,
        distractors=0,
        n_demos=100,
        seed=0,
        cache_dir=str(tmp_path),
        progress=False,
    )
    demos = load_or_collect(config)[0]
    trained = train_bc(TrainConfig(method="bc", epochs=300, progress=False), demos)
    result = evaluate_policy_success(trained.policy, lift, "id", 20, progress=False)
    assert result["successes"] >= 12, result["successes"]
