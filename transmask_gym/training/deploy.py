"""A trained policy as a plain controller: ``reset()`` per episode, ``act(obs)`` per step.

- :func:`load_policy`: reads a run directory (``transmask-gym train --out DIR``) of any method and
  head and returns a :class:`DeployedPolicy` on the CPU or a CUDA device.
- :class:`DeployedPolicy`: one environment's controller; no SB3 knowledge needed to use it.

What happens inside ``act``: the observation is checked against the state the policy was trained
on (its size, finite values), standardised with the demonstrations' statistics and masked
(``z = M s``) by the method's extractor, and the head picks the action: the MLP head its
tanh-bounded mean, rescaled to the action bounds; the diffusion head (``dp``) keeps the last
``obs_horizon`` observations, plans ``pred_horizon`` actions from seeded noise and executes
``action_horizon`` of them before it plans again; ``reset()`` forgets that history and plan. The
action is deterministic: the same episode gives the same actions.

A control loop::

    import gymnasium, transmask_gym
    from transmask_gym import load_policy

    policy = load_policy("results/train")          # or load_policy(run_dir, device="cuda")
    env = gymnasium.make(policy.scene, **policy.scene_keywords)
    observation, _ = env.reset(seed=0)
    policy.reset()
    for _ in range(500):
        observation, reward, terminated, truncated, info = env.step(policy.act(observation))
        if terminated or truncated or info.get("success"):
            break

On a robot, ``observation`` is the state vector in the order of ``policy.layout`` (for a policy
trained on a LeRobot dataset: the ``observation.state`` it was trained on).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.policies import BasePolicy

from transmask_gym.layout import StateLayout
from transmask_gym.training.bc_train import TrainedPolicy

__all__ = ["DeployedPolicy", "load_policy"]


class DeployedPolicy:
    """One environment's controller around a trained policy (see the module docs).

    Args:
        trained: A trained policy with its metadata (``TrainedPolicy.load(run_dir)``).
        device: Torch device to act on (``"cpu"``, ``"cuda"``, ``"cuda:1"``, ``"auto"``).

    Raises:
        ValueError: If the policy's observation space is not a flat vector.
    """

    def __init__(self, trained: TrainedPolicy, device: str | torch.device = "cpu") -> None:
        space = trained.policy.observation_space
        if not isinstance(space, spaces.Box) or len(space.shape) != 1:
            raise ValueError(
                f"load_policy serves policies of a flat state vector; this one observes {space}."
            )
        self.trained = trained
        self.policy: BasePolicy = trained.policy
        if str(device) == "auto":
            device = "cuda" if torch.cuda.is_available() else "cpu"
        self.policy.to(torch.device(device))
        self.policy.set_training_mode(False)
        self._start = True

    @property
    def observation_size(self) -> int:
        """Length of the state vector ``act`` takes."""
        return int(np.prod(self.policy.observation_space.shape or (0,)))

    @property
    def action_space(self) -> spaces.Space:
        """The action bounds the policy acts within."""
        return self.policy.action_space

    @property
    def layout(self) -> StateLayout:
        """The state layout (named groups) of the observations the policy was trained on."""
        return self.trained.layout

    @property
    def scene(self) -> str:
        """The scene (gymnasium id) or dataset (``lerobot:...``) the policy was trained on."""
        return str(self.trained.metadata["scene"])

    @property
    def scene_keywords(self) -> dict[str, Any]:
        """The scene's ``gymnasium.make`` keywords the policy was trained with."""
        return dict(self.trained.metadata.get("keywords") or {})

    @property
    def device(self) -> torch.device:
        """The torch device the policy acts on."""
        return self.policy.device

    def reset(self) -> None:
        """Starts a new episode: forgets the observation history and any planned actions."""
        self._start = True

    def act(self, observation: Any) -> np.ndarray:
        """The action for the current observation of the episode.

        Args:
            observation: The state vector, shape ``(observation_size,)``.

        Returns:
            The action, float32, of the action space's shape, within its bounds.

        Raises:
            ValueError: If the observation has another shape or holds NaN / inf.
        """
        obs = np.asarray(observation, dtype=np.float32)
        if obs.shape != (self.observation_size,):
            raise ValueError(
                f"Expected an observation of shape ({self.observation_size},) in the order of "
                f"policy.layout ({', '.join(self.layout.names)}), got shape {obs.shape}."
            )
        if not np.isfinite(obs).all():
            bad = [self.layout.element_names()[i] for i in np.flatnonzero(~np.isfinite(obs))]
            raise ValueError(f"The observation holds NaN or inf at {bad[:5]}.")
        start = np.array([self._start])
        self._start = False
        with torch.no_grad():
            actions, _ = self.policy.predict(obs[None], episode_start=start, deterministic=True)
        return np.asarray(actions, dtype=np.float32)[0]


def load_policy(run_dir: Path | str, device: str | torch.device = "cpu") -> DeployedPolicy:
    """The policy of a run directory as a :class:`DeployedPolicy`, any method and head.

    Args:
        run_dir: What ``transmask-gym train --out DIR`` (or ``train_policy(..., out_dir)``) wrote.
        device: ``"cpu"`` (default), ``"cuda"``, or ``"auto"`` (CUDA where available).

    Raises:
        FileNotFoundError: If ``run_dir`` is not a run directory.
    """
    return DeployedPolicy(TrainedPolicy.load(run_dir), device=device)
