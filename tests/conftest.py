"""Shared test set-up: headless rendering and small BC trainers on in-memory data."""

from __future__ import annotations

import os
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "osmesa")
os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch
from imitation.algorithms import bc
from stable_baselines3.common.policies import ActorCriticPolicy

from transmask_gym.data.arrays import transitions_from_arrays
from transmask_gym.masking import MSELossCalculator

#: A sweep override that ends the tiny sweeps' episodes after 100 steps instead of Meta-World's
#: 500: a policy trained for one epoch fails and so runs the whole horizon, while the scripted
#: pick-place expert finishes in 43-57 steps (seeds 0-3, two distractors).
SHORT_EPISODES = "settings.scene_kwargs.max_episode_steps=100"
TINY_SWEEP = Path(__file__).resolve().parents[1] / "benchmarks" / "sweeps" / "tiny.yaml"


def tiny_spec(cache: Path, *overrides: str) -> Any:
    """``benchmarks/sweeps/tiny.yaml`` with its demonstrations cached in ``cache``, short
    episodes, and ``overrides`` (``--set`` strings)."""
    from transmask_gym.sweep.spec import load_sweep

    return load_sweep(
        TINY_SWEEP, [f"settings.experiment.cache_dir={cache}", SHORT_EPISODES, *overrides]
    )


@pytest.fixture(scope="module")
def demo_cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A demonstration cache shared by one test module's tiny sweeps."""
    return tmp_path_factory.mktemp("demo-cache")


def box(n: int, low: float = -np.inf, high: float = np.inf) -> gym.spaces.Box:
    return gym.spaces.Box(low, high, shape=(n,), dtype=np.float32)


def bc_trainer(
    obs: np.ndarray,
    acts: np.ndarray,
    extractor_class: type,
    extractor_kwargs: dict[str, Any] | None = None,
    *,
    seed: int = 0,
    lr: float = 1e-3,
    net_arch: tuple[int, ...] = (64, 64),
) -> bc.BC:
    """imitation's BC with an ActorCriticPolicy and the paper's MSE loss."""
    torch.manual_seed(seed)
    observation_space, action_space = box(obs.shape[1]), box(acts.shape[1], -1.0, 1.0)
    policy = ActorCriticPolicy(
        observation_space,
        action_space,
        lambda _: lr,
        net_arch=list(net_arch),
        features_extractor_class=extractor_class,
        features_extractor_kwargs=extractor_kwargs or {},
    )
    transitions = transitions_from_arrays(obs, acts)
    trainer = bc.BC(
        observation_space=observation_space,
        action_space=action_space,
        rng=np.random.default_rng(seed),
        policy=policy,
        demonstrations=transitions,
        batch_size=64,
        optimizer_kwargs={"lr": lr},
    )
    trainer.loss_calculator = MSELossCalculator()
    return trainer


def deterministic_actions(policy: ActorCriticPolicy, obs: np.ndarray) -> np.ndarray:
    policy.set_training_mode(False)
    with torch.no_grad():
        return policy.get_distribution(torch.as_tensor(obs)).mode().cpu().numpy()
