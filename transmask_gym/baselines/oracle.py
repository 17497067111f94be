"""The oracle: the head sees only the state elements the layout marks relevant.

- :class:`OracleExtractor`: standardise (as BC does), then keep the relevant elements.

The upper bound a perfect mask reaches: the irrelevant elements (distractors, ...) never reach
the head, so nothing about them can be learned. It needs the scene's layout, which the methods
registry passes (``needs_layout``). It has no importance read-out: it learns no ranking.

Example:
    >>> import gymnasium as gym, numpy as np, torch
    >>> from transmask_gym.layout import StateLayout
    >>> layout = StateLayout.from_sizes([("robot", 2, True), ("distractor", 3, False)])
    >>> space = gym.spaces.Box(-1.0, 1.0, shape=(5,), dtype=np.float32)
    >>> extractor = OracleExtractor(space, state_layout=layout.to_dict(), standardize="none")
    >>> extractor.features_dim
    2
    >>> extractor(torch.arange(5.0)[None]).tolist()
    [[0.0, 1.0]]
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import torch
from gymnasium import spaces

from transmask_gym.baselines.common import layout_of
from transmask_gym.masking.flatten import StandardizedStateExtractor
from transmask_gym.masking.spaces import flat_layout_of_space

__all__ = ["OracleExtractor"]


class OracleExtractor(StandardizedStateExtractor):
    """The standardised relevant elements only; ``features_dim`` = their number.

    Args:
        observation_space: A flat ``Box`` of floats (or a ``Dict`` of such ``Box`` es).
        state_layout: ``StateLayout.to_dict()`` of the scene: its ``relevant`` flags choose.
        **standardization: ``standardize``, ``input_mean``, ``input_std``, ``clip`` and
            ``nonfinite``, as for :class:`~transmask_gym.masking.StandardizedStateExtractor`.

    Raises:
        ValueError: Without a layout, for one of another size, or one with no relevant element.
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        state_layout: Mapping[str, Any] | None = None,
        **standardization: Any,
    ) -> None:
        n, _ = flat_layout_of_space(observation_space)
        layout = layout_of(state_layout, n, "oracle")
        if layout is None:
            raise ValueError(
                "The oracle extractor needs state_layout (which elements are relevant); pass "
                "state_layout=layout.to_dict() in its keywords."
            )
        relevant = np.flatnonzero(layout.relevant_mask())
        if relevant.size == 0:
            raise ValueError("The oracle extractor's state_layout marks no element relevant.")
        super().__init__(
            observation_space,
            features_dim=int(relevant.size),
            **standardization,
        )
        self.layout = layout
        self.register_buffer("relevant_index", torch.as_tensor(relevant, dtype=torch.long))

    relevant_index: torch.Tensor

    def forward(self, observations: torch.Tensor | Mapping[str, torch.Tensor]) -> torch.Tensor:
        """The standardised relevant elements, shape ``(batch, features_dim)``."""
        return self.standardized(observations).index_select(-1, self.relevant_index)
