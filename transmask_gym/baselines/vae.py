"""The VAE baseline: an encoder to a latent bottleneck with a KL term; the head decodes actions.

- :class:`VaeOptions`: ``latent_dim``, ``beta`` and the encoder's hidden widths.
- :class:`VaeExtractor`: standardise (as BC does), encode to ``N(m(s), diag(exp(v(s))))`` and
  return ``z = m + exp(v / 2) * eps`` in training, the mean ``m`` at evaluation; auxiliary loss
  ``beta * mean_batch KL(N(m, exp(v)) || N(0, I))`` of the last forward pass in training.

As the paper describes it, the policy head is the decoder: it maps the latent to the expert
action, so the imitation loss is the reconstruction term and the KL term squeezes the state
through the bottleneck. The noise is drawn from torch's global generator, which the trainers
seed, so training is reproducible.

Example:
    >>> import gymnasium as gym, numpy as np, torch
    >>> space = gym.spaces.Box(-1.0, 1.0, shape=(6,), dtype=np.float32)
    >>> vae = VaeExtractor(space, latent_dim=2, hidden=(8,), standardize="none")
    >>> vae(torch.zeros(3, 6)).shape
    torch.Size([3, 2])
    >>> bool(vae.auxiliary_loss() >= 0)
    True
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import torch
from gymnasium import spaces
from torch import nn

from transmask_gym.checks import check_number
from transmask_gym.masking.flatten import StandardizedStateExtractor
from transmask_gym.masking.spaces import flat_layout_of_space

__all__ = ["VaeExtractor", "VaeOptions"]


@dataclass(frozen=True)
class VaeOptions:
    """Options of ``vae`` (``method_kwargs``).

    Attributes:
        latent_dim: Size of the latent bottleneck (``>= 1``).
        beta: Weight of the KL term (``>= 0``).
        hidden: Hidden widths of the encoder MLP (ReLU).
    """

    latent_dim: int = 16
    beta: float = 1e-3
    hidden: tuple[int, ...] = field(default=(256,))

    def __post_init__(self) -> None:
        if isinstance(self.latent_dim, bool) or not isinstance(self.latent_dim, int):
            raise ValueError(f"latent_dim must be an int >= 1, got {self.latent_dim!r}.")
        if self.latent_dim < 1:
            raise ValueError(f"latent_dim must be an int >= 1, got {self.latent_dim!r}.")
        check_number("beta", self.beta, minimum=0.0)
        widths = tuple(self.hidden)
        if any(isinstance(w, bool) or not isinstance(w, int) or w < 1 for w in widths):
            raise ValueError(f"hidden must be widths >= 1, got {self.hidden!r}.")
        object.__setattr__(self, "hidden", widths)


class VaeExtractor(StandardizedStateExtractor):
    """A variational encoder of the standardised state; ``features_dim == latent_dim``.

    Args:
        observation_space: A flat ``Box`` of floats (or a ``Dict`` of such ``Box`` es).
        latent_dim: See :class:`VaeOptions`.
        beta: See :class:`VaeOptions`.
        hidden: See :class:`VaeOptions`.
        **standardization: ``standardize``, ``input_mean``, ``input_std``, ``clip`` and
            ``nonfinite``, as for :class:`~transmask_gym.masking.StandardizedStateExtractor`.

    Raises:
        ValueError: For bad options.
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        latent_dim: int = 16,
        beta: float = 1e-3,
        hidden: Sequence[int] = (256,),
        **standardization: Any,
    ) -> None:
        self.options = VaeOptions(latent_dim=latent_dim, beta=beta, hidden=tuple(hidden))
        n, _ = flat_layout_of_space(observation_space)
        super().__init__(
            observation_space,
            features_dim=latent_dim,
            **standardization,
        )
        layers: list[nn.Module] = []
        width = n
        for size in self.options.hidden:
            layers += [nn.Linear(width, size), nn.ReLU()]
            width = size
        self.encoder = nn.Sequential(*layers)
        self.mean_head = nn.Linear(width, latent_dim)
        self.log_var_head = nn.Linear(width, latent_dim)
        self._kl: torch.Tensor | None = None

    def encode(
        self, observations: torch.Tensor | Mapping[str, torch.Tensor]
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """The latent's mean and log-variance, each ``(batch, latent_dim)``."""
        hidden = self.encoder(self.standardized(observations))
        return self.mean_head(hidden), self.log_var_head(hidden).clamp(-10.0, 10.0)

    def forward(self, observations: torch.Tensor | Mapping[str, torch.Tensor]) -> torch.Tensor:
        """A latent sample in training (keeping its KL term), the mean otherwise."""
        mean, log_var = self.encode(observations)
        if not self.training:
            self._kl = None
            return mean
        kl = 0.5 * (mean.pow(2) + log_var.exp() - 1.0 - log_var).sum(dim=-1).mean()
        self._kl = kl if torch.is_grad_enabled() else None
        return mean + (0.5 * log_var).exp() * torch.randn_like(mean)

    def auxiliary_loss(self) -> torch.Tensor | None:
        """``beta`` times the KL term of the last training forward pass (``None`` before one)."""
        if self._kl is None:
            return None
        return self.options.beta * self._kl
