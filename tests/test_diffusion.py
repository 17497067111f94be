"""The diffusion head: options, windows, save / load, the evaluator hook, and real training."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch
from gymnasium import spaces

from transmask_gym.data.arrays import demoset_from_arrays
from transmask_gym.layout import StateLayout
from transmask_gym.masking import TransMask
from transmask_gym.policies import HEADS, TanhActorCriticPolicy, get_head
from transmask_gym.policies.diffusion import DiffusionConfig, DiffusionPolicy, window_indices
from transmask_gym.synthetic import make_causal_confusion_task
from transmask_gym.training import (
    TrainConfig,
    TrainedPolicy,
    build_policy,
    get_method,
    mask_summary,
    train_policy,
)

TINY = {"pred_horizon": 4, "action_horizon": 2, "down_dims": [16, 32], "step_embed_dim": 16}


def _box(n: int, low: float = -np.inf, high: float = np.inf) -> spaces.Box:
    return spaces.Box(low, high, shape=(n,), dtype=np.float32)


def _random_demos(episodes: int = 6, length: int = 12, n: int = 5, m: int = 2, seed: int = 0):
    rng = np.random.default_rng(seed)
    obs = rng.normal(size=(episodes * length, n)).astype(np.float32)
    acts = np.tanh(obs[:, :m] + 0.1 * rng.normal(size=(episodes * length, m))).astype(np.float32)
    layout = StateLayout.from_sizes([("relevant", m, True), ("other", n - m, False)])
    return demoset_from_arrays(obs, acts, [length] * episodes, layout)


@pytest.fixture(scope="module")
def small_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[TrainedPolicy, Path, object]:
    demos = _random_demos()
    out = tmp_path_factory.mktemp("dp-run")
    config = TrainConfig(
        method="transmask",
        head="dp",
        epochs=2,
        batch_size=16,
        checkpoint_every=1,
        progress=False,
        head_kwargs=TINY,
    )
    return train_policy(config, demos, out), out, demos


# --- options and bad input ---------------------------------------------------------------------


def test_heads_registry_lists_both_heads_and_rejects_unknown_options() -> None:
    assert sorted(HEADS) == ["dp", "mlp"]
    with pytest.raises(ValueError, match=r"known heads: \['dp', 'mlp'\]"):
        get_head("diffusion")
    with pytest.raises(ValueError, match=r"Unknown head_kwargs \['horizon'\] .* known: "):
        TrainConfig(head="dp", head_kwargs={"horizon": 3})
    with pytest.raises(ValueError, match="takes no head_kwargs"):
        TrainConfig(head="mlp", head_kwargs={"pred_horizon": 8})


def test_experiment_cells_and_sweeps_accept_the_dp_head(tmp_path: Path) -> None:
    from transmask_gym.sweep.spec import load_sweep
    from transmask_gym.training import ExperimentConfig

    cell = ExperimentConfig(head="dp", head_kwargs={"inference_steps": 4})
    assert cell.train_config().head_kwargs == {"inference_steps": 4}
    with pytest.raises(ValueError, match="Unknown head_kwargs"):
        ExperimentConfig(head="dp", head_kwargs={"steps": 4})
    spec = Path(__file__).parents[1] / "benchmarks" / "sweeps" / "dp_small.yaml"
    assert list(load_sweep(spec).grid.heads) == ["mlp", "dp"]


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"action_horizon": 16}, r"action_horizon=16 does not fit: at most .* = 15"),
        ({"pred_horizon": 0}, "pred_horizon must be >= 1"),
        ({"obs_horizon": 0}, "obs_horizon must be >= 1"),
        ({"pred_horizon": 10, "down_dims": (8, 16, 32)}, "must be a multiple of 4"),
        ({"down_dims": (12, 24)}, "n_groups=8 must divide"),
        ({"inference_steps": 200}, r"inference_steps must lie in 1\.\.train_steps=100"),
        ({"obs_normalization": "robust"}, "Unknown obs_normalization"),
    ],
)
def test_bad_options_are_clear_errors(options: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        DiffusionConfig(**options)


def test_action_space_must_be_a_bounded_box() -> None:
    method = get_method("bc")
    stats = {"input_mean": (0.0,) * 3, "input_std": (1.0,) * 3}
    with pytest.raises(TypeError, match="needs a continuous Box action space"):
        build_policy(method, "dp", _box(3), spaces.Discrete(3), stats, head_kwargs=TINY)
    with pytest.raises(ValueError, match="needs a bounded Box"):
        build_policy(method, "dp", _box(3), _box(2), stats, head_kwargs=TINY)


def test_windows_stay_inside_episodes_and_pad_like_diffusion_policy() -> None:
    obs_index, act_index = window_indices([5, 3], obs_horizon=2, pred_horizon=4, action_horizon=2)
    episode = np.r_[np.zeros(5, int), np.ones(3, int)]
    for obs_row, act_row in zip(obs_index, act_index, strict=True):
        assert len(set(episode[obs_row]) | set(episode[act_row])) == 1
    # The first window repeats the first observation; the last repeats the last action.
    assert obs_index[0].tolist() == [0, 0] and act_index[0].tolist() == [0, 0, 1, 2]
    assert act_index[len(act_index) - 1].tolist()[-2:] == [7, 7]
    with pytest.raises(ValueError, match="at least one transition"):
        window_indices([3, 0], 2, 4, 2)


def test_mask_is_applied_to_every_observation_step() -> None:
    method = get_method("transmask")
    stats = {"input_mean": (0.0,) * 4, "input_std": (1.0,) * 4}
    policy = build_policy(method, "dp", _box(4), _box(1, -1.0, 1.0), stats, head_kwargs=TINY)
    assert isinstance(policy, DiffusionPolicy)
    assert isinstance(policy.features_extractor, TransMask)
    obs_seq = torch.randn(3, 2, 4)
    with torch.no_grad():
        cond = policy.model.condition(obs_seq)
        expected = torch.cat([policy.model.extractor(obs_seq[:, t]) for t in range(2)], dim=1)
    torch.testing.assert_close(cond, expected)


def test_traced_inference_gives_the_eager_numbers_and_follows_weight_changes() -> None:
    stats = {"input_mean": (0.0,) * 4, "input_std": (1.0,) * 4}
    policies = []
    for trace in (True, False):
        torch.manual_seed(0)
        policies.append(
            build_policy(
                get_method("transmask"),
                "dp",
                _box(4),
                _box(2, -1.0, 1.0),
                stats,
                head_kwargs={**TINY, "trace_inference": trace},
            )
        )
    for batch in (1, 3):
        obs, noise = torch.randn(batch, 2, 4), torch.randn(batch, 4, 2)
        outputs = [policy.predict_action(obs, noise) for policy in policies]
        torch.testing.assert_close(outputs[0], outputs[1])
    with torch.no_grad():
        for policy in policies:
            for parameter in policy.ema_model.unet.parameters():
                parameter.mul_(1.5)
    outputs = [policy.predict_action(obs, noise) for policy in policies]
    torch.testing.assert_close(outputs[0], outputs[1])


# --- save / load, acting, the evaluator's hook ------------------------------------------------


def test_training_writes_the_run_directory_and_loads_back_exactly(small_run) -> None:
    trained, out, demos = small_run
    assert sorted(p.name for p in (out / "checkpoints").iterdir()) == [
        "epoch_0001",
        "epoch_0002",
    ]
    assert [row["epoch"] for row in trained.curve] == [1, 2]
    loaded = TrainedPolicy.load(out)
    assert isinstance(loaded.policy, DiffusionPolicy)
    assert loaded.policy.config == trained.policy.config
    for name, tensor in trained.policy.state_dict().items():
        torch.testing.assert_close(loaded.policy.state_dict()[name], tensor, rtol=0, atol=0)
    obs = np.stack([t.obs[:4] for t in demos.trajectories[:3]], axis=1)  # (4 steps, 3 envs, n)
    trained.policy.reset_episodes(None)
    first = [trained.policy.predict(step)[0] for step in obs]
    second = [loaded.policy.predict(step)[0] for step in obs]
    np.testing.assert_array_equal(np.stack(first), np.stack(second))
    summary = mask_summary(loaded.policy, loaded.layout)
    assert summary is not None and set(summary["importance"]) == {"relevant", "other"}


def test_checkpoint_of_another_head_is_a_clear_error(small_run, tmp_path: Path) -> None:
    _, out, _ = small_run
    with pytest.raises(ValueError, match="checkpoint of the 'dp' head, not of the 'mlp' head"):
        TanhActorCriticPolicy.load(out)
    stats = {"input_mean": (0.0,) * 5, "input_std": (1.0,) * 5}
    mlp = build_policy(get_method("bc"), "mlp", _box(5), _box(2, -1.0, 1.0), stats)
    mlp.save(tmp_path / "mlp")
    with pytest.raises(ValueError, match="checkpoint of the 'mlp' head, not of the 'dp' head"):
        DiffusionPolicy.load(tmp_path / "mlp")


def test_policy_executes_its_plan_and_forgets_it_per_environment(small_run) -> None:
    trained, _, demos = small_run
    policy: DiffusionPolicy = trained.policy
    obs = np.stack([demos.trajectories[0].obs[0], demos.trajectories[1].obs[0]])
    policy.reset_episodes(None)
    policy.predict(obs)
    assert [len(plan) for plan in policy._plans] == [1, 1]  # action_horizon 2, one executed
    policy.reset_episodes([1])
    assert [len(plan) for plan in policy._plans] == [1, 0]
    assert len(policy._histories[1]) == 0
    # Seeded per episode: env 1 restarting from the same observation plans the same actions.
    again, _ = policy.predict(obs)
    policy.reset_episodes(None)
    fresh, _ = policy.predict(obs)
    np.testing.assert_allclose(again[1], fresh[1], atol=1e-5)  # batch of 1 vs 2: rounding
    with pytest.raises(ValueError, match="Expected observations of shape"):
        policy.predict(np.zeros((2, 7), np.float32))


def test_too_few_windows_for_one_batch_is_a_clear_error() -> None:
    config = TrainConfig(head="dp", epochs=1, batch_size=10_000, progress=False, head_kwargs=TINY)
    with pytest.raises(ValueError, match="windows, fewer than one batch"):
        train_policy(config, _random_demos(episodes=2))


def test_training_is_seeded() -> None:
    config = TrainConfig(
        method="bc", head="dp", epochs=1, batch_size=16, progress=False, head_kwargs=TINY
    )
    one = train_policy(config, _random_demos()).policy.state_dict()
    two = train_policy(config, _random_demos()).policy.state_dict()
    for name, tensor in one.items():
        torch.testing.assert_close(two[name], tensor, rtol=0, atol=0)


# --- what the head learns (real training; slow) -----------------------------------------------


def _bimodal_demos(episodes: int, length: int, seed: int = 0):
    """Each episode goes one way (+0.8 or -0.8) whatever the state: a two-mode expert."""
    rng = np.random.default_rng(seed)
    obs = rng.normal(size=(episodes * length, 4)).astype(np.float32)
    modes = rng.choice([-0.8, 0.8], size=episodes)
    acts = np.repeat(modes, length)[:, None] + 0.02 * rng.normal(size=(episodes * length, 1))
    layout = StateLayout.from_sizes([("state", 4, True)])
    return demoset_from_arrays(obs, acts.astype(np.float32), [length] * episodes, layout)


@pytest.mark.slow
def test_diffusion_covers_both_modes_where_mse_regression_averages_them() -> None:
    demos = _bimodal_demos(episodes=256, length=16)
    common = {"method": "bc", "batch_size": 256, "lr": 2e-3, "progress": False}
    dp = train_policy(
        TrainConfig(head="dp", epochs=40, head_kwargs={**TINY, "warmup_steps": 10}, **common),
        demos,
    )
    mlp = train_policy(TrainConfig(head="mlp", epochs=40, net_arch=(64, 64), **common), demos)
    test_obs = np.random.default_rng(1).normal(size=(200, 4)).astype(np.float32)
    dp_actions = dp.policy.predict(test_obs)[0][:, 0]
    mlp_actions = mlp.policy.predict(test_obs, deterministic=True)[0][:, 0]

    def coverage(actions: np.ndarray) -> float:
        return float(np.mean(np.abs(np.abs(actions) - 0.8) < 0.25))

    assert coverage(dp_actions) >= 0.9
    assert 0.25 <= float(np.mean(dp_actions > 0)) <= 0.75  # both modes, not one
    assert coverage(mlp_actions) <= 0.1  # the MSE head averages the modes into ~0


@pytest.mark.slow
@pytest.mark.parametrize(
    ("method", "least_auroc"),
    # Under this head the paper's softmax mask (the default; on this state without image
    # features transmask runs exactly it) reads out perfectly here (1.0) and the previous
    # default (3 sparsemax rows, unit-L2 rows; chosen on the MLP head) less well (0.875 at 30
    # and 60 epochs; plain sparsemax 0.79 / 0.67): kept as measured, not hidden.
    [("transmask-softmax", 0.95), ("transmask-sparsemax-3rows", 0.85)],
)
def test_mask_under_diffusion_finds_the_relevant_elements(method: str, least_auroc: float) -> None:
    task = make_causal_confusion_task(seed=0, n_train=2000, n_test=10)
    demos = demoset_from_arrays(task.train_obs, task.train_acts, [1] * 2000, task.layout)
    config = TrainConfig(
        method=method,
        head="dp",
        epochs=30,
        batch_size=128,
        lr=2e-3,
        progress=False,
        head_kwargs={**TINY, "warmup_steps": 10},
    )
    trained = train_policy(config, demos)
    summary = mask_summary(trained.policy, task.layout)
    assert summary is not None and summary["auroc"] >= least_auroc


# --- a real scene, end to end -----------------------------------------------------------------

SCENE = "TransMask/metaworld-pick-place-v0"


def test_dp_trains_and_evaluates_on_a_real_scene(tmp_path: Path) -> None:
    from transmask_gym.data import CollectConfig, SceneConfig, load_or_collect
    from transmask_gym.training import evaluate_policy_success, write_mask_heatmap

    collect = CollectConfig(
        scene=SCENE, n_demos=2, seed=0, cache_dir=str(tmp_path / "cache"), progress=False
    )
    demos = load_or_collect(collect)[0]
    config = TrainConfig(
        method="transmask",
        head="dp",
        epochs=1,
        batch_size=32,
        progress=False,
        head_kwargs={"down_dims": [16, 32], "step_embed_dim": 16},
    )
    trained = train_policy(config, demos, tmp_path / "run")
    loaded = TrainedPolicy.load(tmp_path / "run")
    scene = SceneConfig(scene=SCENE, scene_kwargs={"max_episode_steps": 20})
    runs = [
        evaluate_policy_success(policy, scene, "ood", 3, seed=2, n_envs=2, progress=False)
        for policy in (trained.policy, loaded.policy, trained.policy)
    ]
    assert runs[0]["episodes"] == 3 and all(o["steps"] <= 20 for o in runs[0]["outcomes"])
    assert runs[0]["outcomes"] == runs[1]["outcomes"] == runs[2]["outcomes"]
    summary = mask_summary(loaded.policy, loaded.layout)
    assert summary is not None and list(summary["importance"]) == [
        group.name for group in demos.layout.groups
    ]
    assert write_mask_heatmap(loaded.policy, loaded.layout, tmp_path / "mask.png") is not None


@pytest.mark.slow
def test_cli_trains_and_evaluates_the_dp_head(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import json

    from transmask_gym.cli import main

    common = ["--scene", SCENE, "--n-demos", "2", "--cache-dir", str(tmp_path / "c")]
    tiny = json.dumps({"down_dims": [16, 32], "step_embed_dim": 16})
    run = tmp_path / "run"
    train = ["train", *common, "--head", "dp", "--head-kwargs", tiny, "--epochs", "1"]
    assert main([*train, "--batch-size", "16", "--out", str(run), "--no-progress"]) == 0
    assert "(dp head)" in capsys.readouterr().out
    evaluate = ["evaluate", "--policy", str(run), "--n-rollouts", "1", "--n-envs", "1"]
    assert main([*evaluate, "--splits", "id", "--no-progress"]) == 0
    result = json.loads((run / "evaluation.json").read_text())
    assert result["head"] == "dp" and result["splits"]["id"]["episodes"] == 1
    assert result["auroc"] is None or 0.0 <= result["auroc"] <= 1.0
