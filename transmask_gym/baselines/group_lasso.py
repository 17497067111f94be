"""Group lasso on the first layer: a linear layer whose input columns are penalised per group.

- :class:`GroupLassoOptions`: ``strength`` and ``groups`` (``"element"`` or ``"layout"``).
- :class:`GroupLassoExtractor`: standardise (as BC does), then ``z = W s + b``; its auxiliary
  loss is ``strength * sum_g sqrt(|g|) ||W[:, g]||_F`` and its importance the column norms.
- :data:`GROUPINGS`.

The standard sparse feature selector for neural networks: the penalty drives whole input
columns of the first layer towards zero, so the state elements whose column survives are the
ones the policy uses. With ``groups="element"`` each state element is its own group (the
importance ranks elements); with ``groups="layout"`` the groups are the layout's (a distractor's
pose is kept or dropped as a whole), weighted by the square root of their size as usual.

Example:
    >>> import gymnasium as gym, numpy as np, torch
    >>> space = gym.spaces.Box(-1.0, 1.0, shape=(4,), dtype=np.float32)
    >>> extractor = GroupLassoExtractor(space, strength=0.1, standardize="none")
    >>> extractor(torch.zeros(2, 4)).shape, extractor.importance().shape
    (torch.Size([2, 4]), (4,))
    >>> bool(extractor.auxiliary_loss() > 0)
    True
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from gymnasium import spaces
from torch import nn

from transmask_gym.baselines.common import layout_of
from transmask_gym.checks import check_number
from transmask_gym.masking.flatten import StandardizedStateExtractor
from transmask_gym.masking.spaces import flat_layout_of_space

__all__ = ["GROUPINGS", "GroupLassoExtractor", "GroupLassoOptions"]

GROUPINGS = ("element", "layout")


@dataclass(frozen=True)
class GroupLassoOptions:
    """Options of ``group-lasso`` (``method_kwargs``).

    Attributes:
        strength: Weight of the group-lasso penalty (``>= 0``; 0 is plain BC through a linear
            first layer).
        groups: ``"element"`` (one group per state element) or ``"layout"`` (the layout's
            groups).
        width: Outputs of the first layer (``None``: the state size ``n``).
    """

    strength: float = 1e-3
    groups: str = "element"
    width: int | None = None

    def __post_init__(self) -> None:
        check_number("strength", self.strength, minimum=0.0)
        if self.groups not in GROUPINGS:
            raise ValueError(f"Unknown groups {self.groups!r}; choose one of {list(GROUPINGS)}.")
        if self.width is not None and (
            isinstance(self.width, bool) or not isinstance(self.width, int) or self.width < 1
        ):
            raise ValueError(f"width must be an int >= 1 or None, got {self.width!r}.")


class GroupLassoExtractor(StandardizedStateExtractor):
    """A linear first layer behind the standardisation, with a group-lasso penalty.

    Args:
        observation_space: A flat ``Box`` of floats (or a ``Dict`` of such ``Box`` es).
        strength: See :class:`GroupLassoOptions`.
        groups: See :class:`GroupLassoOptions`; ``"layout"`` needs ``state_layout``.
        width: See :class:`GroupLassoOptions`.
        state_layout: ``StateLayout.to_dict()`` of the scene.
        **standardization: ``standardize``, ``input_mean``, ``input_std``, ``clip`` and
            ``nonfinite``, as for :class:`~transmask_gym.masking.StandardizedStateExtractor`.

    Raises:
        ValueError: For bad options, or ``groups="layout"`` without a layout.
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        strength: float = 1e-3,
        groups: str = "element",
        width: int | None = None,
        state_layout: Mapping[str, Any] | None = None,
        **standardization: Any,
    ) -> None:
        self.options = GroupLassoOptions(strength=strength, groups=groups, width=width)
        n, _ = flat_layout_of_space(observation_space)
        layout = layout_of(state_layout, n, "group-lasso")
        if groups == "layout" and layout is None:
            raise ValueError(
                "group-lasso with groups='layout' needs state_layout; use groups='element' "
                "for a state without one."
            )
        super().__init__(
            observation_space,
            features_dim=width or n,
            **standardization,
        )
        self.layout = layout
        self.first_layer = nn.Linear(n, width or n)
        group_of = np.arange(n)
        if groups == "layout" and layout is not None:
            for index, group in enumerate(layout.groups):
                group_of[group.slice] = index
        self.register_buffer("group_of", torch.as_tensor(group_of, dtype=torch.long))
        sizes = np.bincount(group_of)
        self.register_buffer("group_weight", torch.as_tensor(np.sqrt(sizes), dtype=torch.float32))

    group_of: torch.Tensor
    group_weight: torch.Tensor

    def forward(self, observations: torch.Tensor | Mapping[str, torch.Tensor]) -> torch.Tensor:
        """``W s + b`` of the standardised state, shape ``(batch, features_dim)``."""
        return self.first_layer(self.standardized(observations))

    def group_norms(self) -> torch.Tensor:
        """``||W[:, g]||_F`` per group (differentiable)."""
        squares = self.first_layer.weight.pow(2).sum(dim=0)
        per_group = torch.zeros_like(self.group_weight).index_add(0, self.group_of, squares)
        return per_group.clamp_min(1e-12).sqrt()

    def auxiliary_loss(self) -> torch.Tensor:
        """``strength * sum_g sqrt(|g|) ||W[:, g]||_F``."""
        return self.options.strength * (self.group_weight * self.group_norms()).sum()

    def importance(self) -> np.ndarray:
        """Column norms ``||W[:, j]||`` divided by the largest, shape ``(n,)``."""
        with torch.no_grad():
            norms = torch.linalg.vector_norm(self.first_layer.weight, dim=0).double().numpy()
        top = float(norms.max())
        return norms / top if top > 0 else np.zeros_like(norms)
