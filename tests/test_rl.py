"""RL on the reach scene: configs and errors, warm start from a BC mask, the mask wrapper."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import gymnasium
import numpy as np
import pytest
import torch
from gymnasium import spaces
from stable_baselines3 import SAC

from transmask_gym._optional import MissingExtraError
from transmask_gym.cli import main
from transmask_gym.data import CollectConfig, SceneConfig, load_or_collect
from transmask_gym.masking import TransMask
from transmask_gym.rl import (
    MaskObservation,
    RLConfig,
    acting_extractor,
    check_action_space,
    get_algorithm,
    policy_extractors,
    train_rl,
)
from transmask_gym.training import EvalConfig, TrainConfig, train_bc

pytestmark = pytest.mark.filterwarnings("ignore:Constant\\(s\\) may be too high")

REACH = "TransMask/metaworld-reach-v0"
SCENE = SceneConfig(scene=REACH, distractors=2)
TINY_EVAL = EvalConfig(n_rollouts=2, n_envs=1, progress=False)


def tiny(**overrides: object) -> RLConfig:
    """A few hundred steps of SAC with small networks."""
    values: dict[str, object] = {
        "total_steps": 150,
        "learning_starts": 100,
        "batch_size": 32,
        "net_arch": (32, 32),
        "standardize_steps": 100,
        "eval_every": 0,
        "max_episode_steps": 50,
    }
    values.update(overrides)
    return RLConfig(**values)  # type: ignore[arg-type]


@pytest.fixture(scope="module")
def bc_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    cache = tmp_path_factory.mktemp("rl-cache")
    config = CollectConfig(
        scene=REACH, distractors=2, n_demos=3, seed=1, cache_dir=str(cache), progress=False
    )
    demos = load_or_collect(config)[0]
    out = tmp_path_factory.mktemp("bc-run")
    train = TrainConfig(
        method="transmask-sparsemax", epochs=3, batch_size=32, net_arch=(32, 32), progress=False
    )
    train_bc(train, demos, out)
    return out


def test_bad_configs_get_clear_errors() -> None:
    with pytest.raises(ValueError, match="known algorithms"):
        RLConfig(algorithm="dqn")
    with pytest.raises(ValueError, match="choose one of"):
        RLConfig(extractor="vae")
    with pytest.raises(ValueError, match="warm_start"):
        RLConfig(mask="finetune")
    with pytest.raises(ValueError, match="take nothing"):
        RLConfig(warm_start="somewhere")
    with pytest.raises(ValueError, match=r"sac needs a continuous Box .* Discrete; use ppo"):
        check_action_space(get_algorithm("sac"), spaces.Discrete(3))
    check_action_space(get_algorithm("ppo"), spaces.Discrete(3))


def test_cli_reports_an_algorithm_that_does_not_fit(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(["rl", "--algorithm", "ddpg"])
    assert exit_info.value.code == 2
    assert "known algorithms" in capsys.readouterr().err


@pytest.mark.parametrize("algorithm", ["sac", "td3", "ppo"])
def test_frozen_bc_mask_stays_bit_identical_through_rl_updates(
    bc_run: Path, algorithm: str
) -> None:
    from transmask_gym.training import TrainedPolicy

    trained = TrainedPolicy.load(bc_run)
    bc_extractor = trained.policy.features_extractor
    bc_logits = {k: v.clone() for k, v in bc_extractor.mask_logits.state_dict().items()}
    extra = {"algo_kwargs": {"n_steps": 64, "batch_size": 32}} if algorithm == "ppo" else {}
    run = train_rl(
        SCENE,
        tiny(algorithm=algorithm, warm_start=str(bc_run), mask="frozen", **extra),
        TINY_EVAL,
        progress=False,
    )
    extractors = policy_extractors(run.model.policy)
    assert len(extractors) == {"sac": 3, "td3": 4, "ppo": 1}[algorithm]
    for extractor in extractors:
        assert isinstance(extractor, TransMask) and extractor.mask_frozen
        for key, value in extractor.mask_logits.state_dict().items():
            assert torch.equal(value, bc_logits[key])
        assert torch.equal(extractor.standardizer.mean, bc_extractor.standardizer.mean)
        assert torch.equal(extractor.standardizer.var, bc_extractor.standardizer.var)
    # The head did learn: the RL updates ran.
    assert run.model.num_timesteps >= 150


def test_finetuned_mask_starts_from_bc_and_changes(bc_run: Path) -> None:
    from transmask_gym.training import TrainedPolicy

    bc_mask = TrainedPolicy.load(bc_run).policy.features_extractor.mask().detach()
    run = train_rl(SCENE, tiny(warm_start=str(bc_run), mask="finetune"), TINY_EVAL, progress=False)
    actor = acting_extractor(run.model.policy)
    assert not actor.mask_frozen
    assert not torch.equal(actor.mask().detach(), bc_mask)
    assert (actor.mask().detach() - bc_mask).abs().max() < 0.5


def test_warm_policy_copies_the_bc_actor(bc_run: Path) -> None:
    from transmask_gym.training import TrainedPolicy

    trained = TrainedPolicy.load(bc_run)
    config = tiny(warm_start=str(bc_run), mask="frozen", warm_policy=True, total_steps=1)
    config.learning_starts = 10
    run = train_rl(SCENE, config, TINY_EVAL, progress=False)
    env = gymnasium.make(REACH, distractors=2)
    obs = np.stack([env.reset(seed=seed)[0] for seed in range(5)])
    env.close()
    ours, _ = run.model.policy.predict(obs, deterministic=True)
    theirs, _ = trained.policy.predict(obs, deterministic=True)
    np.testing.assert_allclose(ours, theirs, atol=1e-5)


def test_warm_start_of_another_scene_or_size_is_refused(bc_run: Path) -> None:
    with pytest.raises(ValueError, match="trained on TransMask/metaworld-reach-v0, not"):
        train_rl(
            SceneConfig(scene="TransMask/metaworld-push-v0", distractors=2),
            tiny(warm_start=str(bc_run), mask="frozen"),
            TINY_EVAL,
            progress=False,
        )
    with pytest.raises(ValueError, match="distractor count it was trained with"):
        train_rl(
            SceneConfig(scene=REACH, distractors=3),
            tiny(warm_start=str(bc_run), mask="frozen"),
            TINY_EVAL,
            progress=False,
        )


def test_cli_rl_writes_the_run_directory(tmp_path: Path) -> None:
    out = tmp_path / "run"
    status = main(
        [
            "rl",
            "--scene",
            REACH,
            "--distractors",
            "2",
            "--total-steps",
            "150",
            "--learning-starts",
            "100",
            "--batch-size",
            "32",
            "--net-arch",
            "32",
            "32",
            "--standardize-steps",
            "50",
            "--eval-every",
            "100",
            "--checkpoint-every",
            "100",
            "--max-episode-steps",
            "40",
            "--randomize",
            '{"distractor_range": [0, 2], "distractor_colors": true}',
            "--n-rollouts",
            "2",
            "--n-envs",
            "1",
            "--no-progress",
            "--out",
            str(out),
        ]
    )
    assert status == 0
    for name in ("model.zip", "rl.json", "learning_curve.csv", "learning_curve.png", "mask.png"):
        assert (out / name).is_file(), name
    assert (out / "checkpoints" / "step_00000100.zip").is_file()
    metadata = json.loads((out / "rl.json").read_text())
    assert [row["steps"] for row in metadata["curve"]] == [0, 0, 100, 100, 150, 150]
    assert set(metadata["final"]) == {"id", "ood"}
    assert metadata["mask"]["auroc"] is None or 0.0 <= metadata["mask"]["auroc"] <= 1.0
    env = gymnasium.make(REACH, distractors=2)
    wrapped = MaskObservation(env, out, mode="soft")
    model = SAC.load(out / "model.zip", device="cpu")
    z, _ = wrapped.reset(seed=0)
    with torch.no_grad():
        expected = acting_extractor(model.policy)(torch.as_tensor(wrapped.last_state)[None])[0]
    np.testing.assert_allclose(z, expected.numpy(), rtol=1e-5, atol=1e-5)
    env.close()


def test_mask_observation_from_a_bc_run_gives_its_features(bc_run: Path) -> None:
    from transmask_gym.training import TrainedPolicy

    extractor = TrainedPolicy.load(bc_run).policy.features_extractor
    env = gymnasium.make(REACH, distractors=2)
    wrapped = MaskObservation(env, bc_run, mode="soft")
    z, _ = wrapped.reset(seed=1)
    with torch.no_grad():
        expected = extractor(torch.as_tensor(wrapped.last_state)[None])[0].numpy()
    np.testing.assert_allclose(z, expected, rtol=1e-5, atol=1e-5)
    env.close()


def test_tensorboard_logs_success_rates_when_installed(tmp_path: Path) -> None:
    pytest.importorskip("tensorboard", reason="the [tensorboard] extra is not installed")
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    config = tiny(tensorboard=True, eval_every=100, standardize_steps=50)
    train_rl(SCENE, config, TINY_EVAL, tmp_path / "run", progress=False)
    events = sorted((tmp_path / "run" / "tensorboard").rglob("events.out.tfevents.*"))
    assert events, "no TensorBoard event file"
    accumulator = EventAccumulator(str(events[0].parent))
    accumulator.Reload()
    tags = set(accumulator.Tags()["scalars"])
    assert {"eval/success_id", "eval/success_ood"} <= tags, tags
    assert any(tag.startswith("train/") for tag in tags), tags


def test_tensorboard_without_the_package_is_a_clear_error() -> None:
    try:
        import tensorboard  # noqa: F401
    except ImportError:
        with pytest.raises(MissingExtraError, match=r"transmask-gym\[tensorboard\]"):
            train_rl(SCENE, tiny(tensorboard=True, standardize_steps=1), TINY_EVAL, progress=False)
    else:
        pytest.skip("tensorboard is installed")


# --- MaskObservation ---------------------------------------------------------------------------


def _sparse_extractor(env: gymnasium.Env) -> TransMask:
    """A sparsemax TransMask whose distractor columns are exactly zero (only relevant ones used)."""
    layout = env.get_wrapper_attr("state_layout")
    obs = np.stack([env.reset(seed=seed)[0] for seed in range(20)])
    from transmask_gym.masking import fit_standardization

    extractor = TransMask(
        env.observation_space,
        normalization="sparsemax",
        standardize="fixed",
        state_layout=layout.to_dict(),
        **fit_standardization(obs),
    )
    relevant = torch.as_tensor(layout.relevant_mask())
    with torch.no_grad():
        logits = torch.randn(
            extractor.rows, extractor.n, generator=torch.Generator().manual_seed(0)
        )
        logits[:, ~relevant] = -1e3
        extractor.mask_logits.weight.copy_(logits / extractor.mask_logits.logit_scale)
    return extractor


def test_soft_mode_equals_the_extractor_features_and_round_trips(tmp_path: Path) -> None:
    env = gymnasium.make(REACH, distractors=2)
    extractor = _sparse_extractor(env)
    wrapped = MaskObservation(env, extractor, mode="soft")
    z, _ = wrapped.reset(seed=3)
    with torch.no_grad():
        expected = extractor(torch.as_tensor(wrapped.last_state)[None])[0].numpy()
    np.testing.assert_allclose(z, expected, rtol=1e-5, atol=1e-5)
    path = tmp_path / "mask.pt"
    extractor.save_mask(path)
    from_file = MaskObservation(env, path, mode="soft")
    np.testing.assert_array_equal(from_file.observation(wrapped.last_state), z)
    other = TransMask(env.observation_space, normalization="sparsemax", standardize="none")
    other.load_mask(path)
    torch.testing.assert_close(other.mask(), extractor.mask())
    env.close()


def test_soft_mode_mlp_with_the_same_head_acts_like_the_masked_policy() -> None:
    env = gymnasium.make(REACH, distractors=2)
    extractor_kwargs = {"normalization": "softmax", "standardize": "none"}
    masked = SAC(
        "MlpPolicy",
        env,
        policy_kwargs={
            "features_extractor_class": TransMask,
            "features_extractor_kwargs": extractor_kwargs,
            "net_arch": [32, 32],
        },
        seed=0,
        device="cpu",
    )
    with torch.no_grad():
        for extractor in policy_extractors(masked.policy):
            extractor.mask_logits.weight.normal_(0.0, 0.1)
    wrapped = MaskObservation(env, acting_extractor(masked.policy), mode="soft")
    plain = SAC("MlpPolicy", wrapped, policy_kwargs={"net_arch": [32, 32]}, seed=1, device="cpu")
    plain.policy.actor.latent_pi.load_state_dict(masked.policy.actor.latent_pi.state_dict())
    plain.policy.actor.mu.load_state_dict(masked.policy.actor.mu.state_dict())
    states = np.stack([env.reset(seed=seed)[0] for seed in range(8)])
    features = np.stack([wrapped.observation(state) for state in states])
    ours, _ = plain.predict(features, deterministic=True)
    theirs, _ = masked.predict(states, deterministic=True)
    np.testing.assert_allclose(ours, theirs, atol=1e-5)
    env.close()


def test_select_mode_passes_check_env_and_gives_the_masked_policy_actions() -> None:
    from gymnasium.utils.env_checker import check_env

    env = gymnasium.make(REACH, distractors=2)
    extractor = _sparse_extractor(env)
    wrapped = MaskObservation(env, extractor, mode="select", threshold=1e-6)
    layout = env.get_wrapper_attr("state_layout")
    assert wrapped.keep.sum() == layout.relevant_mask().sum()
    assert wrapped.state_layout.names == ["robot", "goal"]
    assert wrapped.observation_space.shape == (7,)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(wrapped, skip_render_check=True)
    # A head on z acts the same whether z comes from the full state or from the kept elements.
    head = torch.nn.Sequential(torch.nn.Linear(extractor.features_dim, 16), torch.nn.Tanh())
    selected, _ = wrapped.reset(seed=5)
    with torch.no_grad():
        from_policy = head(extractor(torch.as_tensor(wrapped.last_state)[None]))
        from_selected = head(torch.as_tensor(wrapped.features_of_selected(selected))[None])
    torch.testing.assert_close(from_selected, from_policy, rtol=1e-5, atol=1e-5)
    env.close()


def test_mask_observation_bad_input() -> None:
    env = gymnasium.make(REACH, distractors=2)
    small = TransMask(spaces.Box(-1, 1, shape=(5,), dtype=np.float32))
    with pytest.raises(ValueError, match="n=5 state elements"):
        MaskObservation(env, small)
    extractor = _sparse_extractor(env)
    with pytest.raises(ValueError, match="Unknown mode"):
        MaskObservation(env, extractor, mode="hard")
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        MaskObservation(env, extractor, mode="select", threshold=2.0)
    with pytest.raises(FileNotFoundError, match="No mask file"):
        MaskObservation(env, "/nonexistent/mask.pt")
    env.close()


# --- learning ----------------------------------------------------------------------------------


LEARN_CONFIG = {
    "algorithm": "sac",
    "extractor": "transmask-softmax",
    "total_steps": 8000,
    "max_episode_steps": 60,
    "lr": 1e-3,
    "learning_starts": 1000,
    "net_arch": (64, 64),
    "batch_size": 128,
    "algo_kwargs": {"gamma": 0.9},
    "standardize_steps": 500,
    "eval_every": 0,
}
"""SAC on reach, sized for 2 CPU cores (seen: 0.3 ID success after 5000 steps, random 0.0)."""


class _RandomPolicy:
    """Uniform random actions, evaluated by the same evaluator as the learnt policy."""

    def __init__(self, observation_space: spaces.Space, action_space: spaces.Box) -> None:
        self.observation_space = observation_space
        self.action_space = action_space
        self.rng = np.random.default_rng(0)

    def predict(
        self,
        obs: np.ndarray,
        state: None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, None]:
        shape = (len(obs), *self.action_space.shape)
        return self.rng.uniform(-1.0, 1.0, size=shape).astype(np.float32), None


@pytest.mark.slow
def test_sac_with_transmask_learns_reach_with_distractors() -> None:
    import dataclasses

    from transmask_gym.training import evaluate_policy_success

    scene = SceneConfig(scene=REACH, distractors=4)
    config = RLConfig(**LEARN_CONFIG)  # type: ignore[arg-type]
    evaluation = EvalConfig(n_rollouts=30, n_envs=2, splits=("id",), progress=False)
    run = train_rl(scene, config, evaluation, progress=False)
    learnt = run.final_success()["id"]
    eval_scene = dataclasses.replace(
        scene, scene_kwargs={"max_episode_steps": config.max_episode_steps}
    )
    env = gymnasium.make(REACH, distractors=4)
    random_policy = _RandomPolicy(env.observation_space, env.action_space)
    env.close()
    random = evaluate_policy_success(
        random_policy,  # type: ignore[arg-type]
        eval_scene,
        "id",
        30,
        n_envs=2,
        progress=False,
    )["success_rate"]
    assert learnt >= max(0.3, random + 0.25), (learnt, random, run.curve)
