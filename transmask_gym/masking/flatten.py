"""The plain-BC baseline extractor, and the standardised-state base every baseline builds on.

- :class:`StandardizedStateExtractor`: flatten, then standardise exactly as BC does; a subclass
  sets ``features_dim`` and maps :meth:`~StandardizedStateExtractor.standardized` onwards.
- :class:`NormalizedFlattenExtractor`: flatten, then standardise; no mask (``features_dim == n``).

Comparing BC with this extractor against :class:`~transmask_gym.TransMask` isolates the mask:
both see the same z-scored state. The baselines of :mod:`transmask_gym.baselines` subclass
:class:`StandardizedStateExtractor`, so they see it too.

Example:
    >>> import gymnasium as gym, numpy as np, torch
    >>> space = gym.spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)
    >>> stats = {"input_mean": (1.0, 1.0, 1.0), "input_std": (2.0, 2.0, 2.0)}
    >>> extractor = NormalizedFlattenExtractor(space, **stats)
    >>> extractor(torch.ones(1, 3)).tolist()
    [[0.0, 0.0, 0.0]]
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import torch
from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

from transmask_gym.masking.spaces import flat_layout_of_space, flatten_observation
from transmask_gym.masking.standardize import Standardizer

__all__ = ["NormalizedFlattenExtractor", "StandardizedStateExtractor"]


class StandardizedStateExtractor(BaseFeaturesExtractor):
    """Flattens and standardises the observation; subclasses say what follows.

    Args:
        observation_space: A flat ``Box`` of floats, or a ``Dict`` of such ``Box`` es.
        features_dim: Size of the features the subclass's ``forward`` returns (worked out by
            the subclass before it calls this constructor).
        standardize: ``"fixed"`` when ``input_mean``/``input_std`` are given, else ``"running"``
            by default; ``"none"`` leaves the state as it is.
        input_mean: Per-element means.
        input_std: Per-element standard deviations.
        clip: If given, standardised values are clipped to ``[-clip, clip]`` (default: no clip).
        nonfinite: ``"raise"`` or ``"zero"``, as for :class:`~transmask_gym.TransMask`.

    Attributes:
        n: The flattened state size.
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        features_dim: int,
        standardize: str | None = None,
        input_mean: Sequence[float] | None = None,
        input_std: Sequence[float] | None = None,
        clip: float | None = None,
        nonfinite: str = "raise",
    ) -> None:
        n, _ = flat_layout_of_space(observation_space)
        super().__init__(observation_space, features_dim=features_dim)
        self.n = n
        mode = standardize or (
            "fixed" if input_mean is not None and input_std is not None else "running"
        )
        self._keys: tuple[str, ...] = (
            tuple(observation_space.spaces) if isinstance(observation_space, spaces.Dict) else ()
        )
        self.standardizer = Standardizer(
            n, mode=mode, mean=input_mean, std=input_std, clip=clip, nonfinite=nonfinite
        )

    def standardized(self, observations: torch.Tensor | Mapping[str, torch.Tensor]) -> torch.Tensor:
        """The standardised flat state, shape ``(batch, n)``."""
        return self.standardizer(flatten_observation(observations, self._keys))


class NormalizedFlattenExtractor(StandardizedStateExtractor):
    """Flattens and standardises the observation; ``features_dim == n``.

    Args:
        observation_space: A flat ``Box`` of floats, or a ``Dict`` of such ``Box`` es.
        standardize: ``"fixed"`` when ``input_mean``/``input_std`` are given, else ``"running"``
            by default; ``"none"`` makes it SB3's ``FlattenExtractor``.
        input_mean: Per-element means.
        input_std: Per-element standard deviations.
        clip: If given, standardised values are clipped to ``[-clip, clip]`` (default: no clip).
        nonfinite: ``"raise"`` or ``"zero"``, as for :class:`TransMask`.
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        standardize: str | None = None,
        input_mean: Sequence[float] | None = None,
        input_std: Sequence[float] | None = None,
        clip: float | None = None,
        nonfinite: str = "raise",
    ) -> None:
        n, _ = flat_layout_of_space(observation_space)
        super().__init__(
            observation_space,
            features_dim=n,
            standardize=standardize,
            input_mean=input_mean,
            input_std=input_std,
            clip=clip,
            nonfinite=nonfinite,
        )

    def forward(self, observations: torch.Tensor | Mapping[str, torch.Tensor]) -> torch.Tensor:
        """Returns the standardised flat state, shape ``(batch, n)``."""
        return self.standardized(observations)
