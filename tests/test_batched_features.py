"""Image features batched across a vectorised env equal the single env's (real scenes, OSMesa)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import transmask_gym
from transmask_gym.data import SceneConfig, make_scene_env
from transmask_gym.observations import find_visual_wrapper
from transmask_gym.observations.batched import BatchedFeatures
from transmask_gym.training.evaluate import evaluate_policy_success
from transmask_gym.training.vec_env import VecBatchedFeatures, choose_vec_env, make_vec_env

MW = "TransMask/metaworld-pick-place-v0"
KWARGS: dict[str, Any] = {"image_size": 32, "image_weights": "random", "max_episode_steps": 3}


def scene_config(obs_mode: str = "visual") -> SceneConfig:
    return SceneConfig(MW, distractors=1, obs_mode=obs_mode, scene_kwargs=dict(KWARGS))


def test_batched_features_equal_the_single_envs_features_terminal_states_included() -> None:
    scene = scene_config()
    venv = make_vec_env([lambda: make_scene_env(scene, "id")] * 2, "dummy")
    singles = [make_scene_env(scene, "id") for _ in range(2)]
    try:
        assert isinstance(venv, VecBatchedFeatures)
        layout = venv.get_attr("state_layout")[0]
        assert venv.observation_space.shape == (layout.size,)
        assert venv.observation_space == singles[0].observation_space
        venv.seed(7)
        batched = venv.reset()
        inline = np.stack([env.reset(seed=7 + j)[0] for j, env in enumerate(singles)])
        features = layout.group("image_env").slice
        assert np.abs(inline[:, features]).max() > 1e-3  # real features, not an empty slot
        np.testing.assert_allclose(batched, inline, rtol=1e-4, atol=1e-4)
        space = venv.action_space
        actions = np.random.default_rng(0).uniform(space.low, space.high, (4, 2, *space.shape))
        for step, action in enumerate(actions):
            batched, _, dones, infos = venv.step(action.astype(np.float32))
            rows = [env.step(a) for env, a in zip(singles, action, strict=True)]
            inline = np.stack([row[0] for row in rows])
            if step == 2:  # the time limit: SB3 reset the envs, the terminal states are in infos
                assert dones.all()
                terminal = np.stack([info["terminal_observation"] for info in infos])
                np.testing.assert_allclose(terminal, inline, rtol=1e-4, atol=1e-4)
                inline = np.stack([env.reset()[0] for env in singles])
            np.testing.assert_allclose(batched, inline, rtol=1e-4, atol=1e-4)
    finally:
        venv.close()
        for env in singles:
            env.close()


def test_a_single_visual_env_stays_inline_and_boxes_scenes_are_not_wrapped() -> None:
    env = transmask_gym.make_scene(MW, obs_mode="visual", distractors=1, **KWARGS)
    try:
        wrapper = find_visual_wrapper(env)
        assert wrapper is not None and wrapper.deferred is None
        obs, _ = env.reset(seed=0)
        assert obs.shape == (wrapper.state_layout.size,)
        spec = wrapper.defer_features()
        transport, _ = env.reset(seed=0)
        assert transport.shape == (spec.transport.size,) == env.observation_space.shape
        np.testing.assert_allclose(BatchedFeatures(spec)(transport), obs, rtol=1e-4, atol=1e-4)
    finally:
        env.close()
    boxes = scene_config("boxes")
    venv = make_vec_env([lambda: make_scene_env(boxes, "id")], "dummy")
    try:
        assert not isinstance(venv, VecBatchedFeatures)
    finally:
        venv.close()


def test_bad_batches_get_clear_errors() -> None:
    env = transmask_gym.make_scene(MW, obs_mode="visual", distractors=1, **KWARGS)
    try:
        spec = find_visual_wrapper(env).defer_features()  # type: ignore[union-attr]
        features = BatchedFeatures(spec)
        with pytest.raises(ValueError, match="transport observations of"):
            features(np.zeros((2, 5), np.float32))
        with pytest.raises(ValueError, match="max_images"):
            BatchedFeatures(spec, max_images=0)
    finally:
        env.close()
    with pytest.raises(ValueError, match="Unknown vec_env"):
        make_vec_env([], "threads")


@pytest.mark.slow  # two spawned processes that import torch and MuJoCo: about a minute
def test_subprocess_envs_send_their_images_and_get_the_same_states() -> None:
    scene = scene_config()
    factories = [lambda: make_scene_env(scene, "id")] * 2
    subproc, dummy = make_vec_env(factories, "subproc"), make_vec_env(factories, "dummy")
    try:
        assert isinstance(subproc, VecBatchedFeatures)
        subproc.seed(3)
        dummy.seed(3)
        np.testing.assert_allclose(subproc.reset(), dummy.reset(), rtol=1e-5, atol=1e-5)
        action = np.zeros((2, *subproc.action_space.shape), np.float32)  # type: ignore[misc]
        np.testing.assert_allclose(
            subproc.step(action)[0], dummy.step(action)[0], rtol=1e-5, atol=1e-5
        )
    finally:
        subproc.close()
        dummy.close()


class ZeroPolicy:
    """Zero actions, for evaluation plumbing."""

    def __init__(self, env: Any) -> None:
        self.observation_space = env.observation_space
        self.shape = env.action_space.shape

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, None]:
        return np.zeros((len(observation), *self.shape), np.float32), None


def test_auto_vec_env_evaluates_and_the_rule_needs_steps_and_an_idle_core() -> None:
    scene = SceneConfig(MW, distractors=1, scene_kwargs={"max_episode_steps": 3})
    env = make_scene_env(scene, "id")
    policy = ZeroPolicy(env)
    env.close()
    result = evaluate_policy_success(
        policy, scene, "id", 2, n_envs=2, vec_env="auto", progress=False
    )
    assert [o["steps"] for o in result["outcomes"]] == [3, 3]  # 6 steps: dummy, whatever the load
    assert choose_vec_env(2, 3, 2, idle=2.0, min_steps=100) == "dummy"
    assert choose_vec_env(100, 500, 4, idle=1.5, min_steps=100) == "subproc"
    assert choose_vec_env(100, 500, 4, idle=0.5, min_steps=100) == "dummy"
    assert choose_vec_env(100, 500, 1, idle=2.0, min_steps=100) == "dummy"
