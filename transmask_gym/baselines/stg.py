"""Stochastic gates (Yamada et al. 2020): one clipped Gaussian-relaxed Bernoulli gate per element.

- :class:`StgOptions`: ``strength``, ``sigma`` and the gates' initial mean.
- :class:`StgExtractor`: standardise (as BC does), then ``z_j = g_j s_j`` with
  ``g_j = clip(mu_j + eps_j, 0, 1)``, ``eps_j ~ N(0, sigma^2)`` in training and ``eps = 0`` at
  evaluation; auxiliary loss ``strength * sum_j Phi(mu_j / sigma)`` (the expected number of
  open gates); importance ``Phi(mu_j / sigma)`` (each gate's probability to be open).

The noise is drawn from torch's global generator, which the trainers seed
(``torch.manual_seed(train_seed)``), so training is reproducible; evaluation
(``policy.set_training_mode(False)``) uses the deterministic gates ``clip(mu, 0, 1)``.

Example:
    >>> import gymnasium as gym, numpy as np, torch
    >>> space = gym.spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)
    >>> gates = StgExtractor(space, standardize="none").eval()
    >>> gates(torch.ones(1, 3)).tolist()
    [[0.5, 0.5, 0.5]]
    >>> round(float(gates.auxiliary_loss()), 4)  # 0.01 * 3 * Phi(1)
    0.0252
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from gymnasium import spaces
from torch import nn

from transmask_gym.checks import check_number
from transmask_gym.masking.flatten import StandardizedStateExtractor
from transmask_gym.masking.spaces import flat_layout_of_space

__all__ = ["StgExtractor", "StgOptions"]


@dataclass(frozen=True)
class StgOptions:
    """Options of ``stg`` (``method_kwargs``).

    Attributes:
        strength: Weight of the expected number of open gates (``>= 0``), against the
            imitation loss (half the squared action error per transition).
        sigma: Standard deviation of the gates' noise in training (``> 0``; the paper's 0.5).
        init_mean: Initial ``mu`` of every gate (the paper's 0.5: half open).
    """

    strength: float = 0.01
    sigma: float = 0.5
    init_mean: float = 0.5

    def __post_init__(self) -> None:
        check_number("strength", self.strength, minimum=0.0)
        check_number("sigma", self.sigma, minimum=0.0, strict=True)
        check_number("init_mean", self.init_mean)


class StgExtractor(StandardizedStateExtractor):
    """Stochastic gates on the standardised state; ``features_dim == n``.

    Args:
        observation_space: A flat ``Box`` of floats (or a ``Dict`` of such ``Box`` es).
        strength: See :class:`StgOptions`.
        sigma: See :class:`StgOptions`.
        init_mean: See :class:`StgOptions`.
        **standardization: ``standardize``, ``input_mean``, ``input_std``, ``clip`` and
            ``nonfinite``, as for :class:`~transmask_gym.masking.StandardizedStateExtractor`.

    Raises:
        ValueError: For bad options.
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        strength: float = 0.01,
        sigma: float = 0.5,
        init_mean: float = 0.5,
        **standardization: Any,
    ) -> None:
        self.options = StgOptions(strength=strength, sigma=sigma, init_mean=init_mean)
        n, _ = flat_layout_of_space(observation_space)
        super().__init__(
            observation_space,
            features_dim=n,
            **standardization,
        )
        self.mu = nn.Parameter(torch.full((n,), float(init_mean)))

    def gates(self) -> torch.Tensor:
        """``clip(mu + eps, 0, 1)`` in training (fresh noise), ``clip(mu, 0, 1)`` otherwise."""
        if self.training:
            noise = torch.randn_like(self.mu) * self.options.sigma
            return (self.mu + noise).clamp(0.0, 1.0)
        return self.mu.clamp(0.0, 1.0)

    def open_probability(self) -> torch.Tensor:
        """``P(g_j > 0) = Phi(mu_j / sigma)`` per element (differentiable)."""
        return 0.5 * (1.0 + torch.erf(self.mu / (self.options.sigma * math.sqrt(2.0))))

    def forward(self, observations: torch.Tensor | Mapping[str, torch.Tensor]) -> torch.Tensor:
        """The gated standardised state, shape ``(batch, n)`` (one gate draw per batch)."""
        return self.standardized(observations) * self.gates()

    def auxiliary_loss(self) -> torch.Tensor:
        """``strength`` times the expected number of open gates."""
        return self.options.strength * self.open_probability().sum()

    def importance(self) -> np.ndarray:
        """Each gate's probability to be open, shape ``(n,)``, in ``[0, 1]``."""
        with torch.no_grad():
            return self.open_probability().double().numpy()
