"""Cached compiled models: rebuilt scenes behave exactly as freshly compiled ones."""

from __future__ import annotations

import numpy as np
import pytest

import transmask_gym
from transmask_gym.data.scene_config import SceneConfig, make_scene_env
from transmask_gym.scenes.model_cache import (
    MODEL_CACHE_ENV_VAR,
    clear_model_cache,
    model_cache_info,
)
from transmask_gym.training.ceiling import evaluate_expert_success

MW = "TransMask/metaworld-pick-place-v0"
RS = "TransMask/robosuite-lift-v0"


def test_evaluation_on_cached_models_equals_fresh_builds(monkeypatch: pytest.MonkeyPatch) -> None:
    scene = SceneConfig(scene=MW, distractors=2, scene_kwargs={"max_episode_steps": 120})
    splits = ("ood-target", "ood-lookalike")
    monkeypatch.setenv(MODEL_CACHE_ENV_VAR, "0")
    clear_model_cache()
    fresh = [evaluate_expert_success(scene, split, 2, seed=3, n_envs=2) for split in splits]
    assert model_cache_info()["misses"] == 0  # nothing was cached: every env compiled
    monkeypatch.setenv(MODEL_CACHE_ENV_VAR, "1")
    cached = [evaluate_expert_success(scene, split, 2, seed=3, n_envs=2) for split in splits]
    info = model_cache_info()
    assert info["misses"] == 2 and info["hits"] > 0  # one model per look-alike setting
    assert cached == fresh
    assert any(result["successes"] for result in fresh)


def test_each_scene_gets_its_own_copy_of_a_cached_model() -> None:
    clear_model_cache()
    first = transmask_gym.make_scene(MW, distractors=1)
    second = transmask_gym.make_scene(MW, distractors=1)
    try:
        a, b = first.unwrapped.model, second.unwrapped.model  # type: ignore[attr-defined]
        assert a is not b and model_cache_info()["hits"] >= 1
        before = b.geom_rgba.copy()
        a.geom_rgba[:] = 0.0
        np.testing.assert_array_equal(b.geom_rgba, before)
        third = transmask_gym.make_scene(MW, distractors=1)
        np.testing.assert_array_equal(third.unwrapped.model.geom_rgba, before)  # type: ignore[attr-defined]
        third.close()
    finally:
        first.close()
        second.close()


def _observations(monkeypatch: pytest.MonkeyPatch, enabled: str) -> np.ndarray:
    monkeypatch.setenv(MODEL_CACHE_ENV_VAR, enabled)
    env = make_scene_env(SceneConfig(scene=RS, distractors=2), "id")
    try:
        rng = np.random.default_rng(0)
        obs, _ = env.reset(seed=5)
        rows = [obs]
        for _ in range(8):
            action = rng.uniform(env.action_space.low, env.action_space.high)  # type: ignore[attr-defined]
            rows.append(env.step(action.astype(np.float32))[0])
        return np.stack(rows)
    finally:
        env.close()


@pytest.mark.slow
def test_robosuite_compiles_once_and_steps_identically(monkeypatch: pytest.MonkeyPatch) -> None:
    clear_model_cache()
    fresh = _observations(monkeypatch, "0")
    warm = _observations(monkeypatch, "1")  # compiles the robot's and the scene's model
    hit = _observations(monkeypatch, "1")  # both from the cache
    assert model_cache_info()["misses"] == 2 and model_cache_info()["hits"] == 2
    np.testing.assert_array_equal(warm, fresh)
    np.testing.assert_array_equal(hit, fresh)
