"""BYOL (Grill et al. 2020) for state vectors: VINN's pre-training when there are no images.

- :class:`BYOLConfig`: sizes and optimiser of a BYOL pre-training (shared with the image BYOL of
  :mod:`.byol_images`).
- :class:`StateBYOL`: online encoder + projector + predictor, and an EMA target encoder +
  projector; the augmentation is Gaussian noise in standardised units.
- :func:`train_state_byol`: pre-trains an :class:`~.encoders.MLPEncoder` on observations and
  returns it with the per-epoch loss.

Why a BYOL of our own: ``byol-pytorch``'s constructor sends a mock ``(2, 3, H, W)`` image through
the network, so it only takes image networks. This one follows the same recipe (and the same
loss, ``2 - 2 cos``, symmetrised over the two views): the target's weights are an exponential
moving average of the online ones (decay ``ema_decay``), the target takes no gradient, and the
projector and predictor are ``Linear - BatchNorm - ReLU - Linear``.

Example:
    >>> import numpy as np
    >>> observations = np.random.default_rng(0).normal(size=(64, 5)).astype(np.float32)
    >>> config = BYOLConfig(epochs=2, batch_size=32, hidden=(16,), embed_dim=8,
    ...                     projection_size=8, projection_hidden=16)
    >>> encoder, curve = train_state_byol(observations, config, seed=0)
    >>> encoder.embed_dim, len(curve)
    (8, 2)
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from transmask_gym.baselines.encoders import MLPEncoder, encoder_config

__all__ = ["BYOLConfig", "StateBYOL", "byol_loss", "train_state_byol"]


@dataclass
class BYOLConfig:
    """A BYOL pre-training.

    Attributes:
        epochs: Passes over the observations.
        batch_size: Observations per step (at least 2: the projector has batch normalisation).
        lr: Adam learning rate (VINN: 3e-4).
        ema_decay: Decay of the target's moving average (byol-pytorch's default 0.99).
        noise_std: Std of the Gaussian noise of a view, in standardised units (state BYOL).
        hidden: Hidden widths of the state encoder.
        embed_dim: Embedding size of the state encoder.
        projection_size: Output size of projector and predictor (byol-pytorch: 256).
        projection_hidden: Hidden width of projector and predictor (byol-pytorch: 4096).
    """

    epochs: int = field(default=50, metadata={"help": "BYOL passes over the observations."})
    batch_size: int = field(default=128, metadata={"help": "Observations per BYOL step."})
    lr: float = field(default=3e-4, metadata={"help": "Adam learning rate of BYOL (VINN: 3e-4)."})
    ema_decay: float = field(default=0.99, metadata={"help": "Target moving-average decay."})
    noise_std: float = field(default=0.1, metadata={"help": "View noise in standardised units."})
    hidden: tuple[int, ...] = field(default=(256, 256), metadata={"help": "Encoder widths."})
    embed_dim: int = field(default=64, metadata={"help": "Embedding size."})
    projection_size: int = field(default=64, metadata={"help": "Projector output size."})
    projection_hidden: int = field(default=256, metadata={"help": "Projector hidden width."})

    def __post_init__(self) -> None:
        self.hidden = tuple(int(w) for w in self.hidden)
        for name in ("epochs", "embed_dim", "projection_size", "projection_hidden"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"BYOL {name} must be >= 1, got {getattr(self, name)!r}.")
        if int(self.batch_size) < 2:
            raise ValueError(
                f"BYOL batch_size must be >= 2 (its projector uses batch norm), got "
                f"{self.batch_size!r}."
            )
        if not 0.0 <= self.ema_decay < 1.0:
            raise ValueError(f"ema_decay must lie in [0, 1), got {self.ema_decay!r}.")
        if not self.lr > 0 or not self.noise_std >= 0:
            raise ValueError(
                f"lr must be positive and noise_std >= 0, got {self.lr!r}, {self.noise_std!r}."
            )


def _mlp(width_in: int, hidden: int, width_out: int) -> nn.Sequential:
    return nn.Sequential(
        nn.Linear(width_in, hidden), nn.BatchNorm1d(hidden), nn.ReLU(), nn.Linear(hidden, width_out)
    )


def byol_loss(prediction: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """``2 - 2 cos(prediction, target)`` per row (BYOL's normalised MSE)."""
    return 2 - 2 * (F.normalize(prediction, dim=-1) * F.normalize(target, dim=-1)).sum(dim=-1)


class StateBYOL(nn.Module):
    """BYOL around an :class:`~.encoders.MLPEncoder`, with Gaussian-noise views.

    Args:
        encoder: The online encoder (pre-trained in place).
        config: Projector sizes, EMA decay and view noise.
    """

    def __init__(self, encoder: MLPEncoder, config: BYOLConfig) -> None:
        super().__init__()
        self.encoder = encoder
        self.projector = _mlp(encoder.embed_dim, config.projection_hidden, config.projection_size)
        self.predictor = _mlp(
            config.projection_size, config.projection_hidden, config.projection_size
        )
        self.target = copy.deepcopy(nn.Sequential(self.encoder, self.projector))
        self.target.requires_grad_(False)
        self.ema_decay = float(config.ema_decay)
        self.noise_std = float(config.noise_std)
        self.input_std: torch.Tensor
        self.register_buffer("input_std", torch.as_tensor(encoder.standardizer.var).sqrt())

    def view(self, observations: torch.Tensor) -> torch.Tensor:
        """One augmented view: ``s + noise_std * std * N(0, 1)`` (noise in standardised units)."""
        noise = torch.randn_like(observations) * self.input_std
        return observations + self.noise_std * noise

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        """The symmetrised BYOL loss of a batch (mean over the batch)."""
        views = torch.cat([self.view(observations), self.view(observations)])
        online = self.predictor(self.projector(self.encoder(views)))
        with torch.no_grad():
            target = self.target(views)
        first, second = online.chunk(2)
        target_first, target_second = target.chunk(2)
        return (byol_loss(first, target_second) + byol_loss(second, target_first)).mean()

    @torch.no_grad()
    def update_target(self) -> None:
        """Moves the target's weights towards the online ones (exponential moving average)."""
        online = nn.Sequential(self.encoder, self.projector)
        for target, current in zip(self.target.parameters(), online.parameters(), strict=True):
            target.mul_(self.ema_decay).add_(current, alpha=1 - self.ema_decay)


def train_state_byol(
    observations: np.ndarray, config: BYOLConfig, seed: int = 0
) -> tuple[MLPEncoder, list[float]]:
    """Pre-trains an encoder with BYOL on ``(samples, n)`` observations.

    Args:
        observations: The demonstrations' states.
        config: The pre-training.
        seed: Seed of the initialisation, the batch order and the view noise.

    Returns:
        The online encoder (eval mode) and the mean loss of every epoch.

    Raises:
        ValueError: If there are fewer observations than one batch.
    """
    array = np.asarray(observations, dtype=np.float32)
    if len(array) < config.batch_size:
        raise ValueError(
            f"BYOL needs at least one batch of observations: got {len(array)}, "
            f"batch_size={config.batch_size}; collect more demos or lower byol batch_size."
        )
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    encoder = MLPEncoder(**encoder_config(array, config.hidden, config.embed_dim))
    learner = StateBYOL(encoder, config)
    optimizer = torch.optim.Adam([p for p in learner.parameters() if p.requires_grad], lr=config.lr)
    data = torch.as_tensor(array)
    curve: list[float] = []
    learner.train()
    for _ in range(config.epochs):
        losses = []
        for batch in _batches(rng, len(array), config.batch_size):
            loss = learner(data[batch])
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            learner.update_target()
            losses.append(float(loss.detach()))
        curve.append(float(np.mean(losses)))
    encoder.eval()
    return encoder, curve


def _batches(rng: np.random.Generator, n: int, batch_size: int) -> Sequence[np.ndarray]:
    """Shuffled index batches of ``batch_size`` (the ragged last one dropped)."""
    order = rng.permutation(n)
    return [order[i : i + batch_size] for i in range(0, n - batch_size + 1, batch_size)]
