"""State encoders of the pre-trained baselines (VINN, CLASS), and the extractor that carries one.

- :class:`MLPEncoder`: standardise the state, then an MLP to an embedding (no output
  activation); built from plain data (:meth:`MLPEncoder.config`), so SB3 saves it.
- :class:`EncoderExtractor`: an SB3 ``BaseFeaturesExtractor`` around an :class:`MLPEncoder`,
  frozen by default (a pre-trained representation in front of any head).
- :class:`PretrainedEncoderExtractor`: the same, built from the methods registry's keywords
  (the demonstrations' statistics, the encoder's sizes and the method's pre-training options,
  which it keeps as :attr:`~PretrainedEncoderExtractor.pretraining` for the ``pretrain`` hook).
- :func:`encoder_config`: the plain-data keywords of an :class:`MLPEncoder` for a demonstration
  set's observations.
- :func:`embed`: the embeddings of an array of observations, in batches, without gradients.

The encoder has no batch normalisation or dropout, so it computes the same function in
training and in evaluation mode (a frozen encoder stays frozen inside a head's training loop).

Example:
    >>> import numpy as np
    >>> config = encoder_config(np.random.default_rng(0).normal(size=(10, 3)), hidden=(8,),
    ...                         embed_dim=4)
    >>> MLPEncoder(**config)(torch.zeros(2, 3)).shape
    torch.Size([2, 4])
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

from transmask_gym.masking.standardize import Standardizer, fit_standardization

__all__ = [
    "EncoderExtractor",
    "MLPEncoder",
    "PretrainedEncoderExtractor",
    "embed",
    "encoder_config",
]


class MLPEncoder(nn.Module):
    """``embedding = MLP((s - mean) / std)``.

    Args:
        input_dim: State size ``n``.
        input_mean: Per-element means (of the demonstrations).
        input_std: Per-element standard deviations.
        hidden: Hidden widths (ReLU between layers).
        embed_dim: Embedding size.
    """

    def __init__(
        self,
        *,
        input_dim: int,
        input_mean: Sequence[float],
        input_std: Sequence[float],
        hidden: Sequence[int] = (256, 256),
        embed_dim: int = 64,
    ) -> None:
        super().__init__()
        if int(input_dim) < 1 or int(embed_dim) < 1 or any(int(w) < 1 for w in hidden):
            raise ValueError(
                f"input_dim, embed_dim and hidden widths must be >= 1, got input_dim={input_dim}, "
                f"embed_dim={embed_dim}, hidden={tuple(hidden)}."
            )
        self._config: dict[str, Any] = {
            "input_dim": int(input_dim),
            "input_mean": tuple(float(v) for v in input_mean),
            "input_std": tuple(float(v) for v in input_std),
            "hidden": tuple(int(w) for w in hidden),
            "embed_dim": int(embed_dim),
        }
        self.standardizer = Standardizer(
            int(input_dim), mode="fixed", mean=input_mean, std=input_std
        )
        layers: list[nn.Module] = []
        width = int(input_dim)
        for size in hidden:
            layers += [nn.Linear(width, int(size)), nn.ReLU()]
            width = int(size)
        layers.append(nn.Linear(width, int(embed_dim)))
        self.net = nn.Sequential(*layers)

    @property
    def embed_dim(self) -> int:
        """The embedding size."""
        return int(self._config["embed_dim"])

    def config(self) -> dict[str, Any]:
        """The constructor keywords (plain data): ``MLPEncoder(**encoder.config())`` rebuilds it."""
        return dict(self._config)

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        """``(batch, n)`` states to ``(batch, embed_dim)`` embeddings."""
        return self.net(self.standardizer(observations.float()))


def encoder_config(
    observations: np.ndarray, hidden: Sequence[int] = (256, 256), embed_dim: int = 64
) -> dict[str, Any]:
    """:class:`MLPEncoder` keywords, standardising like the ``(samples, n)`` ``observations``."""
    observations = np.asarray(observations, dtype=np.float32)
    stats = fit_standardization(observations)
    return {
        "input_dim": int(observations.shape[1]),
        **stats,
        "hidden": tuple(int(w) for w in hidden),
        "embed_dim": int(embed_dim),
    }


@torch.no_grad()
def embed(encoder: nn.Module, observations: np.ndarray, batch_size: int = 4096) -> np.ndarray:
    """``encoder`` applied to ``(samples, n)`` observations in batches: ``(samples, d)`` float32."""
    array = torch.as_tensor(np.asarray(observations, dtype=np.float32))
    was_training = encoder.training
    encoder.eval()
    try:
        parts = [encoder(array[i : i + batch_size]) for i in range(0, len(array), batch_size)]
    finally:
        encoder.train(was_training)
    return torch.cat(parts).numpy().astype(np.float32)


class EncoderExtractor(BaseFeaturesExtractor):
    """A (pre-trained) :class:`MLPEncoder` as an SB3 features extractor; ``z`` is its embedding.

    The weights come from the policy's ``state_dict`` (a trainer copies the pre-trained
    encoder in with :meth:`load_encoder`); the constructor takes plain data only.

    Args:
        observation_space: A flat ``Box``.
        encoder: :meth:`MLPEncoder.config` of the encoder.
        frozen: Whether the encoder's weights take no gradient (the pre-trained representation
            stays as it was pre-trained while a head trains on it).
    """

    def __init__(
        self, observation_space: spaces.Space, encoder: dict[str, Any], frozen: bool = True
    ) -> None:
        if not isinstance(observation_space, spaces.Box) or len(observation_space.shape) != 1:
            raise TypeError(
                f"EncoderExtractor needs a flat Box observation space, got {observation_space}."
            )
        if int(encoder["input_dim"]) != int(observation_space.shape[0]):
            raise ValueError(
                f"The encoder takes states of {encoder['input_dim']} elements, the observation "
                f"space has {observation_space.shape[0]}; pre-train it on this scene's states."
            )
        super().__init__(observation_space, features_dim=int(encoder["embed_dim"]))
        self.encoder = MLPEncoder(**encoder)
        self.frozen = bool(frozen)
        if self.frozen:
            self.encoder.requires_grad_(False)

    def load_encoder(self, encoder: MLPEncoder) -> None:
        """Copies the weights of a pre-trained ``encoder`` of the same configuration."""
        self.encoder.load_state_dict(encoder.state_dict())
        if self.frozen:
            self.encoder.requires_grad_(False)

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        """The embedding of each state."""
        return self.encoder(observations)


class PretrainedEncoderExtractor(EncoderExtractor):
    """An :class:`EncoderExtractor` built from a method's registry keywords.

    The methods registry builds the extractor from the demonstrations' statistics and the
    method's options; the options that only the pre-training reads are kept, as plain data, in
    :attr:`pretraining` (saved with the policy like every keyword).

    Args:
        observation_space: A flat ``Box``.
        input_mean: Per-element means of the demonstrations.
        input_std: Their standard deviations.
        hidden: Hidden widths of the encoder.
        embed_dim: Embedding size (``z``).
        frozen: Whether the head's training leaves the encoder unchanged.
        **pretraining: The method's pre-training options (e.g. CLASS's ``steps``, ``quantile``).
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        input_mean: Sequence[float],
        input_std: Sequence[float],
        hidden: Sequence[int] = (256, 256),
        embed_dim: int = 64,
        frozen: bool = True,
        **pretraining: Any,
    ) -> None:
        n = int(np.prod(observation_space.shape or (0,)))
        config = {
            "input_dim": n,
            "input_mean": tuple(float(v) for v in input_mean),
            "input_std": tuple(float(v) for v in input_std),
            "hidden": tuple(int(w) for w in hidden),
            "embed_dim": int(embed_dim),
        }
        super().__init__(observation_space, config, frozen=frozen)
        self.pretraining: dict[str, Any] = {"hidden": config["hidden"], "embed_dim": embed_dim}
        self.pretraining.update(pretraining)
