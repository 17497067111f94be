"""CLASS's pair weights: observations are alike when their future action chunks are, under DTW.

- :func:`future_action_chunks`: for every transition, the next ``horizon`` actions of its
  episode (the last action repeated past the episode's end), min-max normalised to ``[0, 1]``.
- :func:`dtw_distances`: condensed (upper-triangle, row-major) DTW distances between chunks,
  with ``dtaidistance``'s C implementation.
- :class:`PairWeights`: the positive pairs ``(i, j, w)`` (both orders) and the dense batch
  sub-matrix of any index set.
- :func:`rank_weights`: distances to weights, CLASS's rule; :func:`pair_weights` does it all.

The rule (sean1295/CLASS, ``get_cdf_dist``): over the pairs ``i < j``, the ``quantile`` fraction
of smallest DTW distance are positives, weighted linearly by rank from 1 (the closest pair) down
to 0 (the last one at the quantile); every other pair, and every ``(i, i)``, weighs 0. Only the
ranks matter, so the weights do not depend on the scale of the distances.

Example:
    >>> import numpy as np
    >>> chunk = np.linspace(0, 1, 8)[:, None]
    >>> chunks = np.stack([chunk, chunk, chunk[::-1], chunk * 0.5])
    >>> weights = rank_weights(dtw_distances(chunks), 4, quantile=0.5)
    >>> float(weights.dense()[0, 1]), float(weights.dense()[0, 2])
    (1.0, 0.0)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from transmask_gym._optional import import_optional

__all__ = ["PairWeights", "dtw_distances", "future_action_chunks", "pair_weights", "rank_weights"]


def future_action_chunks(
    actions: Sequence[np.ndarray], horizon: int = 16, normalize: bool = True
) -> np.ndarray:
    """The future action chunk of every transition, episode after episode.

    Args:
        actions: One ``(T_i, m)`` array per episode.
        horizon: Actions per chunk (CLASS: 16).
        normalize: Min-max normalise each action dimension to ``[0, 1]`` over all episodes.

    Returns:
        ``(sum T_i, horizon, m)`` float64 chunks; chunk ``t`` of an episode is
        ``actions[t : t + horizon]``, padded by repeating the episode's last action.

    Example:
        >>> future_action_chunks([np.array([[0.0], [1.0], [2.0]])], horizon=2)[:, :, 0]
        array([[0. , 0.5],
               [0.5, 1. ],
               [1. , 1. ]])
    """
    if int(horizon) < 1:
        raise ValueError(f"horizon must be >= 1, got {horizon!r}.")
    episodes = [np.asarray(a, dtype=np.float64) for a in actions]
    if not episodes or any(a.ndim != 2 or len(a) == 0 for a in episodes):
        raise ValueError("future_action_chunks needs at least one (T, m) episode with T >= 1.")
    if normalize:
        stacked = np.concatenate(episodes)
        low, span = stacked.min(axis=0), np.ptp(stacked, axis=0)
        span = np.where(span > 0, span, 1.0)
        episodes = [(a - low) / span for a in episodes]
    chunks = []
    for episode in episodes:
        padded = np.concatenate([episode, np.repeat(episode[-1:], horizon - 1, axis=0)])
        index = np.arange(len(episode))[:, None] + np.arange(horizon)[None, :]
        chunks.append(padded[index])
    return np.ascontiguousarray(np.concatenate(chunks))


def dtw_distances(chunks: np.ndarray) -> np.ndarray:
    """DTW distance of every pair ``i < j`` of ``(N, horizon, m)`` chunks, condensed.

    Uses ``dtaidistance.dtw_ndim.distance_matrix_fast`` (C, multi-dimensional DTW with the
    Euclidean distance between the per-step action vectors).

    Returns:
        ``N (N - 1) / 2`` float64 distances in scipy's condensed order (row-major upper triangle).
    """
    dtw_ndim = import_optional("dtaidistance.dtw_ndim", extra="baselines", purpose="DTW pairs")

    array = np.ascontiguousarray(np.asarray(chunks, dtype=np.float64))
    if array.ndim != 3 or len(array) < 2:
        raise ValueError(f"dtw_distances needs (N >= 2, horizon, m) chunks, got {array.shape}.")
    condensed = dtw_ndim.distance_matrix_fast(array, ndim=array.shape[2], compact=True)
    return np.asarray(condensed, dtype=np.float64)


@dataclass(frozen=True)
class PairWeights:
    """Sparse symmetric pair weights over ``n`` observations.

    Attributes:
        n: Number of observations.
        rows: First index of each positive pair (both orders are stored).
        cols: Second index.
        weights: The pair's weight in ``(0, 1]`` (pairs at the quantile's end weigh 0 and are
            dropped).
    """

    n: int
    rows: np.ndarray
    cols: np.ndarray
    weights: np.ndarray

    def batch(self, index: np.ndarray) -> np.ndarray:
        """The ``(B, B)`` weights among the distinct observations ``index``."""
        index = np.asarray(index, dtype=np.int64)
        position = np.full(self.n, -1, dtype=np.int64)
        position[index] = np.arange(len(index))
        if len(np.unique(index)) != len(index):
            raise ValueError("PairWeights.batch needs distinct indices (draw without replacement).")
        keep = (position[self.rows] >= 0) & (position[self.cols] >= 0)
        out = np.zeros((len(index), len(index)), dtype=np.float32)
        out[position[self.rows[keep]], position[self.cols[keep]]] = self.weights[keep]
        return out

    def dense(self) -> np.ndarray:
        """The full ``(n, n)`` matrix (small ``n`` only)."""
        return self.batch(np.arange(self.n))


def rank_weights(condensed: np.ndarray, n: int, quantile: float = 0.025) -> PairWeights:
    """CLASS's linear rank weights of the ``quantile`` closest pairs.

    Args:
        condensed: ``dtw_distances`` of ``n`` chunks.
        n: Number of chunks.
        quantile: Fraction of the ``n (n - 1) / 2`` pairs that are positives (CLASS: 0.01 to
            0.025); at least one pair is.

    Raises:
        ValueError: For a quantile outside ``(0, 1]`` or a condensed array of the wrong length.
    """
    condensed = np.asarray(condensed, dtype=np.float64)
    if len(condensed) != n * (n - 1) // 2:
        raise ValueError(f"{len(condensed)} condensed distances do not belong to n={n} chunks.")
    if not 0.0 < quantile <= 1.0:
        raise ValueError(f"quantile must lie in (0, 1], got {quantile!r}.")
    k = max(1, int(quantile * len(condensed)))
    order = np.argsort(condensed, kind="stable")[:k]
    values = np.linspace(1.0, 0.0, num=k) if k > 1 else np.ones(1)
    keep = values > 0
    order, values = order[keep], values[keep]
    i, j = _condensed_to_pairs(order, n)
    return PairWeights(
        n=int(n),
        rows=np.concatenate([i, j]),
        cols=np.concatenate([j, i]),
        weights=np.concatenate([values, values]).astype(np.float32),
    )


def _condensed_to_pairs(index: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Row and column ``(i < j)`` of condensed positions (without the ``O(n^2)`` index arrays)."""
    rows = np.arange(n, dtype=np.int64)
    offsets = rows * n - rows * (rows + 1) // 2  # condensed position of (i, i + 1)
    i = np.searchsorted(offsets, index, side="right") - 1
    j = index - offsets[i] + i + 1
    return i.astype(np.int64), j.astype(np.int64)


def pair_weights(
    actions: Sequence[np.ndarray], horizon: int = 16, quantile: float = 0.025
) -> PairWeights:
    """:func:`rank_weights` of the DTW distances of every transition's future action chunk."""
    chunks = future_action_chunks(actions, horizon)
    return rank_weights(dtw_distances(chunks), len(chunks), quantile)
