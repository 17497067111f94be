"""CLASS's pre-training: a supervised contrastive loss with DTW pair weights.

- :class:`ContrastiveConfig`: steps, batch, temperature, chunk horizon, positive quantile.
- :func:`weighted_supcon_loss`: the loss of one batch of embeddings and its pair weights.
- :func:`train_class_encoder`: pre-trains an :class:`~.encoders.MLPEncoder` on the
  demonstrations (pair weights from :func:`~.dtw_pairs.pair_weights`).

The loss (sean1295/CLASS, ``pretrain_model_step``): embeddings are L2-normalised (no
projection head), logits ``z_i . z_j / temperature``; each anchor's log-softmax runs over the
other batch members (``j != i``), and ``loss_i = - sum_j w_ij log p_ij / sum_j w_ij``, averaged
over the anchors that have a positive in the batch (the others are skipped). Batches are drawn
uniformly without replacement; CLASS's defaults are batch 160 and temperature 0.05.

Example:
    >>> z = torch.tensor([[1.0, 0.0], [1.0, 0.1], [0.0, 1.0]])
    >>> w = torch.tensor([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    >>> bool(weighted_supcon_loss(z, w) < weighted_supcon_loss(z, w.flip(1).flip(0)))
    True
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import torch
import torch.nn.functional as F

from transmask_gym.baselines.dtw_pairs import PairWeights, pair_weights
from transmask_gym.baselines.encoders import MLPEncoder, encoder_config

__all__ = ["ContrastiveConfig", "train_class_encoder", "weighted_supcon_loss"]


@dataclass
class ContrastiveConfig:
    """CLASS's contrastive pre-training.

    Attributes:
        steps: Gradient steps.
        batch_size: Observations per batch (CLASS: 160); capped at the number of transitions.
        lr: Adam learning rate.
        temperature: Logit temperature (CLASS: 0.05).
        horizon: Future actions per chunk compared by DTW (CLASS: 16).
        quantile: Fraction of all pairs that are positives (CLASS: 0.01 to 0.025).
        hidden: Hidden widths of the encoder.
        embed_dim: Embedding size.
    """

    steps: int = field(default=2000, metadata={"help": "Contrastive gradient steps."})
    batch_size: int = field(default=160, metadata={"help": "Observations per batch (CLASS 160)."})
    lr: float = field(default=3e-4, metadata={"help": "Adam learning rate."})
    temperature: float = field(default=0.05, metadata={"help": "Logit temperature (CLASS 0.05)."})
    horizon: int = field(default=16, metadata={"help": "Actions per DTW chunk (CLASS 16)."})
    quantile: float = field(default=0.025, metadata={"help": "Fraction of pairs positive."})
    hidden: tuple[int, ...] = field(default=(256, 256), metadata={"help": "Encoder widths."})
    embed_dim: int = field(default=64, metadata={"help": "Embedding size."})

    def __post_init__(self) -> None:
        self.hidden = tuple(int(w) for w in self.hidden)
        for name in ("steps", "horizon", "embed_dim"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"CLASS {name} must be >= 1, got {getattr(self, name)!r}.")
        if int(self.batch_size) < 2:
            raise ValueError(f"CLASS batch_size must be >= 2, got {self.batch_size!r}.")
        if not 0.0 < self.quantile <= 1.0:
            raise ValueError(f"CLASS quantile must lie in (0, 1], got {self.quantile!r}.")
        if not self.temperature > 0 or not self.lr > 0:
            raise ValueError(
                f"temperature and lr must be positive, got {self.temperature!r}, {self.lr!r}."
            )


def weighted_supcon_loss(
    embeddings: torch.Tensor, weights: torch.Tensor, temperature: float = 0.05
) -> torch.Tensor:
    """CLASS's weighted supervised contrastive loss of a batch.

    Args:
        embeddings: ``(B, d)`` (normalised here).
        weights: ``(B, B)`` pair weights, zero on the diagonal.
        temperature: Logit temperature.

    Returns:
        The mean loss over anchors with a positive; ``0`` (with a gradient) if none has one.
    """
    unit = F.normalize(embeddings, dim=1)
    logits = unit @ unit.T / temperature
    self_mask = torch.eye(len(unit), dtype=torch.bool, device=unit.device)
    logits = logits.masked_fill(self_mask, float("-inf"))
    log_prob = logits - torch.logsumexp(logits, dim=1, keepdim=True)
    log_prob = log_prob.masked_fill(self_mask, 0.0)
    denominator = weights.sum(dim=1)
    valid = denominator > 1e-6
    if not bool(valid.any()):
        return (embeddings * 0.0).sum()
    numerator = (weights[valid] * log_prob[valid]).sum(dim=1)
    return -(numerator / denominator[valid]).mean()


def train_class_encoder(
    observations: np.ndarray,
    actions: Sequence[np.ndarray],
    config: ContrastiveConfig,
    seed: int = 0,
    weights: PairWeights | None = None,
) -> tuple[MLPEncoder, list[float]]:
    """Pre-trains an encoder with CLASS's loss.

    Args:
        observations: ``(N, n)`` states of every transition, episode after episode.
        actions: One ``(T_i, m)`` action array per episode (``sum T_i == N``).
        config: The pre-training.
        seed: Seed of the initialisation and the batches.
        weights: Pair weights computed before (default: from ``actions`` and ``config``).

    Returns:
        The encoder (eval mode) and the loss of every step.
    """
    array = np.asarray(observations, dtype=np.float32)
    if sum(len(a) for a in actions) != len(array):
        raise ValueError(
            f"{len(array)} observations but {sum(len(a) for a in actions)} actions; pass one "
            "observation per transition."
        )
    if weights is None:
        weights = pair_weights(actions, config.horizon, config.quantile)
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    encoder = MLPEncoder(**encoder_config(array, config.hidden, config.embed_dim))
    optimizer = torch.optim.Adam(encoder.parameters(), lr=config.lr)
    data = torch.as_tensor(array)
    batch_size = min(int(config.batch_size), len(array))
    curve: list[float] = []
    encoder.train()
    for _ in range(config.steps):
        index = rng.choice(len(array), size=batch_size, replace=False)
        loss = weighted_supcon_loss(
            encoder(data[index]), torch.as_tensor(weights.batch(index)), config.temperature
        )
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        curve.append(float(loss.detach()))
    encoder.eval()
    return encoder, curve
