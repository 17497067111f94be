"""The trainable pixel encoder (obs_mode="pixels"), end to end through BC on CPU at 32 x 32."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
import pytest
import torch
from imitation.algorithms import bc
from imitation.data.types import Transitions
from stable_baselines3.common.policies import ActorCriticPolicy

import transmask_gym
from transmask_gym.experts import make_expert
from transmask_gym.masking import PixelFlattenExtractor, PixelTransMask
from transmask_gym.observations import find_visual_wrapper

MW = "TransMask/metaworld-pick-place-v0"
SIZE = 32
DIM = 8


@pytest.fixture(autouse=True)
def one_torch_thread() -> Any:
    """ResNet backward on a shared 2-core machine: one thread is many times faster than two."""
    previous = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(previous)


@pytest.fixture(scope="module")
def pixel_steps() -> dict[str, Any]:
    """Ten expert steps of a real pixels scene: observations, actions, the layout and images."""
    env = transmask_gym.make_scene(MW, obs_mode="pixels", distractors=1, image_size=SIZE)
    try:
        expert = make_expert(env)
        obs, _ = env.reset(seed=0)
        wrapper = find_visual_wrapper(env)
        assert wrapper is not None
        images = wrapper.camera_images()
        observations, actions = [], []
        for _ in range(10):
            action = np.clip(expert(obs), -1.0, 1.0).astype(np.float32)
            observations.append(obs)
            actions.append(action)
            obs, *_ = env.step(action)
        return {
            "obs": np.stack(observations),
            "acts": np.stack(actions),
            "layout": env.get_wrapper_attr("state_layout"),
            "space": env.observation_space,
            "action_space": env.action_space,
            "first_images": images,
        }
    finally:
        env.close()


def test_the_pixels_observation_holds_the_camera_images(pixel_steps: dict[str, Any]) -> None:
    layout = pixel_steps["layout"]
    assert layout.names[:2] == ["image_env", "image_ego"]
    assert layout.group("image_env").size == SIZE * SIZE * 3
    assert not layout.group("image_ego").relevant and layout.group("robot").relevant
    first = pixel_steps["obs"][0]
    for k, name in enumerate(("image_env", "image_ego")):
        pixels = first[layout.group(name).slice].reshape(SIZE, SIZE, 3)
        np.testing.assert_array_equal(pixels, pixel_steps["first_images"][k])
    assert pixel_steps["space"].contains(first)


def _policy(pixel_steps: dict[str, Any], extractor: type, **kwargs: Any) -> ActorCriticPolicy:
    torch.manual_seed(0)
    return ActorCriticPolicy(
        pixel_steps["space"],
        pixel_steps["action_space"],
        lambda _: 1e-3,
        net_arch=[16],
        features_extractor_class=extractor,
        features_extractor_kwargs=dict(
            state_layout=pixel_steps["layout"].to_dict(), image_dim=DIM, **kwargs
        ),
    )


def test_bc_trains_the_encoder_end_to_end_and_the_policy_round_trips(
    pixel_steps: dict[str, Any], tmp_path: Path
) -> None:
    policy = _policy(pixel_steps, PixelTransMask, normalization="sparsemax")
    extractor = policy.features_extractor
    assert isinstance(extractor, PixelTransMask)
    assert extractor.layout is not None
    assert extractor.layout.names[:3] == ["image_env", "image_ego", "box/robot/env"]
    assert extractor.features_dim == extractor.rows_per_element * extractor.layout.size
    conv = extractor.encoder.trunk("image_env").conv1.weight
    projection = extractor.encoder.projections["image_ego"].weight
    # Gradients of the policy loss reach the encoder's weights, the projection and the mask.
    obs = torch.as_tensor(pixel_steps["obs"])
    acts = torch.as_tensor(pixel_steps["acts"])
    policy.set_training_mode(True)
    _, log_prob, _ = policy.evaluate_actions(obs, acts)
    (-log_prob.mean()).backward()
    for name, parameter in [("conv1", conv), ("projection", projection)] + [
        ("mask", p) for p in extractor.mask_logits.parameters()
    ]:
        assert parameter.grad is not None and float(parameter.grad.abs().sum()) > 0, name
    policy.zero_grad()
    before = {name: p.detach().clone() for name, p in extractor.named_parameters()}
    n = len(obs)
    trainer = bc.BC(
        observation_space=pixel_steps["space"],
        action_space=pixel_steps["action_space"],
        rng=np.random.default_rng(0),
        policy=policy,
        demonstrations=Transitions(
            obs=pixel_steps["obs"][:-1],
            acts=pixel_steps["acts"][:-1],
            infos=np.array([{}] * (n - 1)),
            next_obs=pixel_steps["obs"][1:],
            dones=np.zeros(n - 1, dtype=bool),
        ),
        batch_size=4,
        device="cpu",
    )
    trainer.train(n_batches=2)
    after = dict(extractor.named_parameters())
    for name in (
        "encoder.trunks.image_env.conv1.weight",
        "encoder.trunks.image_ego.layer4.1.conv2.weight",
        "encoder.projections.image_env.weight",
    ):
        assert not torch.equal(before[name], after[name]), f"{name} did not change"
    importance = extractor.importance_by_group()
    assert {"image_env", "image_ego", "box/target/ego", "robot"} <= set(importance)

    policy.set_training_mode(False)
    expected, _ = policy.predict(pixel_steps["obs"], deterministic=True)
    policy.save(tmp_path / "policy.pt")
    loaded = ActorCriticPolicy.load(tmp_path / "policy.pt", device="cpu")
    actions, _ = loaded.predict(pixel_steps["obs"], deterministic=True)
    np.testing.assert_allclose(actions, expected, rtol=1e-5, atol=1e-6)
    assert isinstance(loaded.features_extractor, PixelTransMask)
    torch.testing.assert_close(
        loaded.features_extractor.mask(), extractor.mask().detach(), rtol=0, atol=0
    )


def test_sb3_takes_the_unmasked_encoder_in_one_line(pixel_steps: dict[str, Any]) -> None:
    from stable_baselines3 import PPO

    env = transmask_gym.make_scene(MW, obs_mode="pixels", distractors=1, image_size=SIZE)
    try:
        layout = env.get_wrapper_attr("state_layout").to_dict()
        model = PPO(
            "MlpPolicy",
            env,
            n_steps=4,
            batch_size=4,
            n_epochs=1,
            seed=0,
            device="cpu",
            policy_kwargs=dict(
                features_extractor_class=PixelFlattenExtractor,
                features_extractor_kwargs=dict(state_layout=layout, image_dim=DIM),
            ),
        )
        trunk = model.policy.features_extractor.encoder.trunk("image_ego")
        before = trunk.conv1.weight.detach().clone()
        model.learn(total_timesteps=4)
        assert not torch.equal(before, trunk.conv1.weight)
    finally:
        env.close()


def test_the_pixel_extractors_refuse_a_layout_without_raw_images() -> None:
    env = transmask_gym.make_scene(
        MW, obs_mode="visual", distractors=1, image_size=SIZE, image_weights="random"
    )
    try:
        space: gymnasium.spaces.Box = env.observation_space  # type: ignore[assignment]
        layout = env.get_wrapper_attr("state_layout").to_dict()
        with pytest.raises(ValueError, match="obs_mode='pixels'"):
            PixelTransMask(space, state_layout=layout)
        wrong = gymnasium.spaces.Box(0.0, 1.0, shape=(space.shape[0] + 1,), dtype=np.float32)
        with pytest.raises(ValueError, match="state_layout describes"):
            PixelFlattenExtractor(wrong, state_layout=layout)
    finally:
        env.close()


@pytest.fixture(scope="module")
def pixel_demos(tmp_path_factory: pytest.TempPathFactory) -> Any:
    from transmask_gym.data import CollectConfig, load_or_collect

    config = CollectConfig(
        scene=MW,
        n_demos=1,
        distractors=1,
        obs_mode="pixels",
        scene_kwargs={"image_size": SIZE, "max_episode_steps": 80},
        cache_dir=str(tmp_path_factory.mktemp("pixel-cache")),
        progress=False,
    )
    return load_or_collect(config)[0]


@pytest.mark.parametrize(
    "method", ["transmask-sparsemax-pixels", pytest.param("bc-pixels", marks=pytest.mark.slow)]
)
def test_the_pixel_methods_train_through_the_pipeline(
    method: str, pixel_demos: Any, tmp_path: Path
) -> None:
    from transmask_gym.training import TrainConfig, TrainedPolicy, mask_summary, train_policy

    demos = pixel_demos
    assert demos.manifest["visual"]["mode"] == "pixels"
    config = TrainConfig(method=method, epochs=1, batch_size=16, progress=False, net_arch=(16,))
    trained = train_policy(config, demos, tmp_path / "run")
    summary = mask_summary(trained.policy, demos.layout, demos.observations().std(axis=0))
    loaded = TrainedPolicy.load(tmp_path / "run")
    obs = demos.trajectories[0].obs[:4]
    expected, _ = trained.policy.predict(obs, deterministic=True)
    np.testing.assert_allclose(
        loaded.policy.predict(obs, deterministic=True)[0], expected, atol=1e-6
    )
    if method == "bc-pixels":
        assert summary is None
        return
    assert summary is not None
    assert summary["importance"]["image_env"] >= 0 and "box/target/env" in summary["importance"]
    assert summary["informative"] is None  # the demos' pixel spread is not the masked state's
