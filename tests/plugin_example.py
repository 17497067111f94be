"""A user's own package, outside transmask_gym: a method and a head plugged in by registration.

- ``ScaledExtractor`` / ``ScaledOptions``: a learned per-element scale with an L1 penalty
  (the example in :mod:`transmask_gym.training.methods`).
- ``LinearPolicy``: a head that maps ``z`` through one linear layer and ``tanh``, trained by
  ``train_linear`` (a plain Adam loop on the MSE of the action).
- ``register()``: what the package would run on import; returns the names it registered.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from gymnasium import spaces
from imitation.data import rollout
from stable_baselines3.common.policies import BasePolicy

from transmask_gym import register_head, register_method
from transmask_gym.baselines.protocol import auxiliary_loss, training_extractor
from transmask_gym.masking import StandardizedStateExtractor, fit_standardization
from transmask_gym.policies import HeadCheckpointMixin
from transmask_gym.training import TrainedPolicy, build_policy, get_method
from transmask_gym.training.bc_train import training_metadata
from transmask_gym.training.policy import prepare_representation

METHOD, HEAD = "plugin-scaled", "plugin-linear"


@dataclass(frozen=True)
class ScaledOptions:
    strength: float = 1e-3

    def __post_init__(self) -> None:
        if not self.strength >= 0:
            raise ValueError(f"strength must be >= 0, got {self.strength!r}.")


class ScaledExtractor(StandardizedStateExtractor):
    def __init__(self, observation_space: spaces.Space, strength: float = 1e-3, **standardization):
        self.options = ScaledOptions(strength)
        n = int(np.prod(observation_space.shape))
        super().__init__(observation_space, features_dim=n, **standardization)
        self.weight = torch.nn.Parameter(torch.ones(n))

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        return self.standardized(observations) * self.weight

    def auxiliary_loss(self) -> torch.Tensor:
        return self.options.strength * self.weight.abs().sum()

    def importance(self) -> np.ndarray:
        weight = self.weight.detach().abs().numpy()
        return weight / max(float(weight.max()), 1e-12)


class LinearPolicy(HeadCheckpointMixin, BasePolicy):
    head_name = HEAD

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        features_extractor_class: type,
        features_extractor_kwargs: Mapping[str, Any] | None = None,
        normalize_images: bool = False,
    ) -> None:
        super().__init__(
            observation_space,
            action_space,
            features_extractor_class=features_extractor_class,
            features_extractor_kwargs=dict(features_extractor_kwargs or {}),
            normalize_images=normalize_images,
            squash_output=True,
        )
        self.features_extractor = self.make_features_extractor()
        n_actions = int(np.prod(action_space.shape))
        self.action_net = torch.nn.Linear(self.features_extractor.features_dim, n_actions)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(
            features_extractor_class=self.features_extractor_class,
            features_extractor_kwargs=self.features_extractor_kwargs,
        )
        return data

    def forward(self, obs: torch.Tensor) -> torch.Tensor:  # type: ignore[override]
        return torch.tanh(self.action_net(self.features_extractor(obs)))

    def _predict(self, observation: Any, deterministic: bool = True) -> torch.Tensor:
        return self(observation)


def build_linear(
    extractor_class: type,
    extractor_kwargs: Mapping[str, Any],
    observation_space: spaces.Space,
    action_space: spaces.Space,
    options: Mapping[str, Any],
) -> LinearPolicy:
    return LinearPolicy(observation_space, action_space, extractor_class, extractor_kwargs)


def train_linear(config: Any, demos: Any, out_dir: Path | str | None = None) -> TrainedPolicy:
    start = time.perf_counter()
    torch.manual_seed(config.train_seed)
    method = get_method(config.method)
    observation_space, action_space = demos.spaces()
    policy = build_policy(
        method,
        config.head,
        observation_space,
        action_space,
        fit_standardization(demos.observations()),
        state_layout=demos.manifest["state_layout"],
        method_kwargs=config.method_kwargs,
    )
    prepare_representation(method, policy, demos, config)
    transitions = rollout.flatten_trajectories(demos.trajectories)
    obs = torch.as_tensor(np.array(transitions.obs, dtype=np.float32))
    acts = torch.as_tensor(policy.scale_action(transitions.acts), dtype=torch.float32)
    optimizer = torch.optim.Adam(policy.parameters(), lr=config.lr)
    generator = torch.Generator().manual_seed(config.train_seed)
    curve = []
    for epoch in range(1, config.epochs + 1):
        losses = []
        for batch in torch.randperm(len(obs), generator=generator).split(config.batch_size):
            loss = torch.nn.functional.mse_loss(policy(obs[batch]), acts[batch])
            extra = auxiliary_loss(training_extractor(policy))
            loss = loss if extra is None else loss + extra
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            losses.append(float(loss.detach()))
        curve.append(
            {"epoch": epoch, "loss": float(np.mean(losses)), "batches": len(losses), "seconds": 0.0}
        )
    policy.set_training_mode(False)
    trained = TrainedPolicy(policy, training_metadata(config, demos, curve, start), curve)
    if out_dir is not None:
        trained.save(out_dir)
    return trained


def register() -> tuple[str, str]:
    register_method(
        METHOD,
        extractor="plugin_example:ScaledExtractor",
        options="plugin_example:ScaledOptions",
        description="a learned per-element scale with an L1 penalty (a plug-in)",
    )
    register_head(
        HEAD,
        policy="plugin_example:LinearPolicy",
        build="plugin_example:build_linear",
        trainer="plugin_example:train_linear",
        acts="tanh(W z) per step (a plug-in)",
        description="one linear layer over z (a plug-in)",
    )
    return METHOD, HEAD
