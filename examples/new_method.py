"""A new method in one file: an extractor, its options, and an entry in the methods registry.

The method scales each standardised state element by a learned weight, with an L1 penalty on
the weights (``auxiliary_loss``, added to the imitation loss by every head's trainer); the
weights' magnitudes are its ``importance()``, so the read-out (AUROC, heat map, report) works
for it as for TransMask. Once registered, the pipeline, the CLI's trainer and a sweep take it
by name; nothing in the library branches on it.

Run it with ``uv run python examples/new_method.py``; ``TRANSMASK_TINY=1`` runs it at a tiny
size (what ``tests/test_examples.py`` does).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from torch import nn

from transmask_gym import register_method
from transmask_gym.data import CollectConfig, SceneConfig, load_or_collect
from transmask_gym.masking.flatten import StandardizedStateExtractor
from transmask_gym.masking.spaces import flat_layout_of_space
from transmask_gym.training import (
    MethodSpec,
    TrainConfig,
    evaluate_splits,
    mask_summary,
    train_policy,
)

TINY = os.environ.get("TRANSMASK_TINY") == "1"


@dataclass(frozen=True)
class ScaledOptions:
    """The method's options (``method_kwargs``), checked once.

    Attributes:
        strength: Weight of the L1 penalty on the per-element scales.
    """

    strength: float = 1e-3

    def __post_init__(self) -> None:
        if not self.strength >= 0:
            raise ValueError(f"strength must be >= 0, got {self.strength!r}.")


class ScaledExtractor(StandardizedStateExtractor):
    """Each standardised element times a learned weight: ``z = w * standardize(s)``."""

    def __init__(
        self, observation_space: gym.Space, strength: float = 1e-3, **standardization: Any
    ) -> None:
        self.options = ScaledOptions(strength)
        n, _ = flat_layout_of_space(observation_space)
        super().__init__(observation_space, features_dim=n, **standardization)
        self.weight = nn.Parameter(torch.ones(n))

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        """The scaled, standardised state."""
        return self.standardized(observations) * self.weight

    def auxiliary_loss(self) -> torch.Tensor:
        """The L1 penalty the trainers add to the imitation loss."""
        return self.options.strength * self.weight.abs().sum()

    def importance(self) -> np.ndarray:
        """``|w|`` over its largest, per element, in ``[0, 1]``."""
        weight = self.weight.detach().abs().cpu().numpy()
        return weight / max(float(weight.max()), 1e-12)


# The methods registry names classes by "module:attribute" and imports them lazily;
# register_method also registers the extractor's class, so a saved policy names it.
register_method(
    MethodSpec(
        name="scaled",
        extractor=f"{__name__}:ScaledExtractor",
        options=f"{__name__}:ScaledOptions",
        description="a learned per-element scale with an L1 penalty",
    ),
    replace=True,
)

scene = SceneConfig(scene="TransMask/metaworld-pick-place-v0", distractors=4)
demos, _ = load_or_collect(
    CollectConfig(scene=scene.scene, distractors=4, n_demos=2 if TINY else 50, progress=False)
)
trained = train_policy(
    TrainConfig(
        method="scaled",
        method_kwargs={"strength": 1e-3},
        epochs=1 if TINY else 300,
        progress=False,
    ),
    demos,
)
layout = gym.make(scene.scene).get_wrapper_attr("state_layout")
summary = mask_summary(trained.policy, layout)
print("importance per group:", summary["importance"] if summary else None)
results = evaluate_splits(
    trained.policy, scene, ["id", "ood"], n_rollouts=1 if TINY else 50, n_envs=1, progress=False
)
print({split: result["success_rate"] for split, result in results.items()})
