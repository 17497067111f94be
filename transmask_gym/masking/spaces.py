"""Which observation spaces the extractor takes, and how they are flattened.

- :func:`flat_layout_of_space`: validates a ``Box`` or ``Dict`` of ``Box`` es and returns the
  flattened size and default element names.
- :func:`flatten_observation`: flattens an SB3-preprocessed observation batch in that order.

A ``Dict`` space is flattened key by key in the space's own key order (gymnasium sorts the keys
of a plain ``dict`` alphabetically), each ``Box`` in C order; element names are ``"key[i]"``.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.preprocessing import is_image_space

__all__ = ["flat_layout_of_space", "flatten_observation"]

_SUPPORTED = "a flat Box of floats, or a Dict of such Boxes"


def _check_box(space: spaces.Space, where: str) -> spaces.Box:
    if not isinstance(space, spaces.Box):
        raise TypeError(
            f"TransMask supports {_SUPPORTED}; {where} is a {type(space).__name__}. Encode "
            "discrete or binary parts as floats in a Box (e.g. one-hot) before the mask."
        )
    if is_image_space(space, check_channels=False) or np.issubdtype(space.dtype, np.integer):
        raise TypeError(
            f"TransMask supports {_SUPPORTED}; {where} looks like an image "
            f"(dtype {space.dtype}, shape {space.shape}). Encode images to a feature vector "
            "first (e.g. a CNN) and put the mask on the features."
        )
    return space


def flat_layout_of_space(observation_space: spaces.Space) -> tuple[int, list[str]]:
    """Validates the space; returns the flattened size ``n`` and one name per element.

    Raises:
        TypeError: For Discrete, MultiBinary, MultiDiscrete, image or nested spaces.
    """
    if isinstance(observation_space, spaces.Dict):
        names: list[str] = []
        for key, subspace in observation_space.spaces.items():
            box = _check_box(subspace, f"Dict key {key!r}")
            names += [f"{key}[{i}]" for i in range(int(np.prod(box.shape)))]
        if not names:
            raise ValueError("The Dict observation space has no elements.")
        return len(names), names
    box = _check_box(observation_space, "the observation space")
    size = int(np.prod(box.shape))
    return size, [f"s[{i}]" for i in range(size)]


def flatten_observation(
    observations: torch.Tensor | Mapping[str, torch.Tensor], keys: tuple[str, ...]
) -> torch.Tensor:
    """Flattens a batch to ``(batch, n)``; ``keys`` gives the Dict order (empty for a Box)."""
    if isinstance(observations, Mapping):
        return torch.cat([observations[key].flatten(start_dim=1) for key in keys], dim=1)
    return observations.flatten(start_dim=1)
