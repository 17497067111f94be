"""Training windows of a diffusion policy, cut from episodes without crossing their boundaries.

- :func:`window_indices`: for every window, the indices of its ``obs_horizon`` observations and
  ``pred_horizon`` actions into the episodes' concatenated transitions.

As in Chi et al.'s sequence sampler, a window may start up to ``obs_horizon - 1`` steps before
an episode (padded by repeating its first observation and action) and end up to
``action_horizon - 1`` steps after it (padded by repeating its last action); indices are
clamped into the episode, so no window mixes two episodes.

Example:
    >>> obs_index, act_index = window_indices([3], obs_horizon=2, pred_horizon=4, action_horizon=2)
    >>> obs_index.tolist()
    [[0, 0], [0, 1]]
    >>> act_index.tolist()
    [[0, 0, 1, 2], [0, 1, 2, 2]]
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["window_indices"]


def window_indices(
    lengths: Sequence[int], obs_horizon: int, pred_horizon: int, action_horizon: int
) -> tuple[np.ndarray, np.ndarray]:
    """Observation and action indices of every window of every episode.

    Args:
        lengths: Transitions (actions) per episode, in the order they are concatenated.
        obs_horizon: ``T_o``.
        pred_horizon: ``T_p``.
        action_horizon: ``T_a`` (sets the padding after an episode's end).

    Returns:
        ``(obs_index, act_index)`` of shapes ``(windows, T_o)`` and ``(windows, T_p)``.

    Raises:
        ValueError: If an episode is empty.
    """
    obs_rows, act_rows = [], []
    offset = 0
    for length in (int(value) for value in lengths):
        if length < 1:
            raise ValueError("Every episode needs at least one transition to cut windows from.")
        first = -(obs_horizon - 1)
        last = max(length - pred_horizon + action_horizon - 1, first)
        starts = np.arange(first, last + 1)[:, None]
        obs_rows.append(offset + np.clip(starts + np.arange(obs_horizon), 0, length - 1))
        act_rows.append(offset + np.clip(starts + np.arange(pred_horizon), 0, length - 1))
        offset += length
    return np.concatenate(obs_rows), np.concatenate(act_rows)
