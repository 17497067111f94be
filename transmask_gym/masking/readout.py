"""Reading a learned mask: column importance, importance per group, scores and collapse checks.

- :func:`column_importance`: the paper's read-out, column sums of ``M`` rescaled to ``[0, 1]``.
- :func:`importance_by_group`: one value per named group of a :class:`~transmask_gym.StateLayout`.
- :func:`importance_auroc`: how well the importance ranks the truly relevant elements first.
- :func:`auroc_undefined_reason`: why no AUROC exists for a labelling (``None`` when it does).
- :class:`UndefinedAUROCError`: raised by :func:`importance_auroc` when one class is empty.
- :class:`CollapseDiagnostics` / :func:`collapse_diagnostics`: effective rank of ``M`` and how many
  distinct columns its rows use; a collapsed mask feeds the policy a single feature.
- :class:`MaskCollapseWarning`.

Example:
    >>> import numpy as np
    >>> mask = np.array([[0.5, 0.5, 0.0], [0.5, 0.5, 0.0], [1.0, 0.0, 0.0]])
    >>> column_importance(mask).tolist()
    [1.0, 0.5, 0.0]
    >>> importance_auroc(column_importance(mask), np.array([True, True, False]))
    1.0
    >>> auroc_undefined_reason(np.array([True, True, True]))
    'every state element is relevant (no irrelevant element to rank below them)'
    >>> collapse_diagnostics(np.tile([1.0, 0.0, 0.0], (3, 1))).collapsed
    True
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import torch

from transmask_gym.layout import StateLayout

__all__ = [
    "CollapseDiagnostics",
    "MaskCollapseWarning",
    "UndefinedAUROCError",
    "auroc_undefined_reason",
    "collapse_diagnostics",
    "column_importance",
    "importance_auroc",
    "importance_by_group",
]


class MaskCollapseWarning(UserWarning):
    """The mask's rows all select (nearly) the same column."""


class UndefinedAUROCError(ValueError):
    """AUROC was asked for a labelling without a relevant or without an irrelevant element."""


def _as_array(mask: np.ndarray | torch.Tensor) -> np.ndarray:
    if isinstance(mask, torch.Tensor):
        return mask.detach().cpu().double().numpy()
    return np.asarray(mask, dtype=np.float64)


def column_importance(mask: np.ndarray | torch.Tensor) -> np.ndarray:
    """Column sums of ``M`` divided by the largest one: 1 for the most used element, 0 for unused.

    Args:
        mask: Row-normalised ``(m, n)`` mask (``m`` rows over ``n`` state elements).

    Returns:
        Array of shape ``(n,)`` in ``[0, 1]``.
    """
    array = _as_array(mask)
    if array.ndim != 2 or array.shape[0] < 1:
        raise ValueError(f"Expected an (m, n) mask, got shape {array.shape}.")
    sums = array.sum(axis=0)
    top = sums.max()
    return sums / top if top > 0 else np.zeros_like(sums)


def importance_by_group(
    importance: np.ndarray, layout: StateLayout, how: str = "mean"
) -> dict[str, float]:
    """Aggregates element importance per group of ``layout`` (``"mean"``, ``"max"``, ``"sum"``)."""
    return layout.aggregate(importance, how=how)


def importance_auroc(importance: np.ndarray, relevant: np.ndarray) -> float:
    """Area under the ROC curve of importance as a score for the relevant elements.

    1.0 means every relevant element has a higher importance than every irrelevant one; 0.5 is
    chance. Ties count one half (the Mann-Whitney statistic).

    Args:
        importance: Shape ``(n,)``.
        relevant: Boolean shape ``(n,)``; needs at least one relevant and one irrelevant element.

    Raises:
        UndefinedAUROCError: When every element is relevant, or none is (e.g. a scene without
            distractors); :func:`auroc_undefined_reason` says which without raising.
    """
    scores = np.asarray(importance, dtype=np.float64)
    labels = np.asarray(relevant, dtype=bool)
    if scores.shape != labels.shape:
        raise ValueError(f"importance {scores.shape} and relevant {labels.shape} differ in shape.")
    reason = auroc_undefined_reason(labels)
    if reason is not None:
        raise UndefinedAUROCError(
            f"AUROC needs at least one relevant and one irrelevant element, but {reason}."
        )
    positives, negatives = scores[labels], scores[~labels]
    greater = (positives[:, None] > negatives[None, :]).sum()
    ties = (positives[:, None] == negatives[None, :]).sum()
    return float((greater + 0.5 * ties) / (positives.size * negatives.size))


def auroc_undefined_reason(relevant: np.ndarray) -> str | None:
    """Why the AUROC of ``relevant`` is undefined, or ``None`` when it is defined.

    Args:
        relevant: Boolean shape ``(n,)``: the ground-truth relevant elements.
    """
    labels = np.asarray(relevant, dtype=bool)
    if labels.size == 0:
        return "the state has no elements"
    if labels.all():
        return "every state element is relevant (no irrelevant element to rank below them)"
    if not labels.any():
        return "no state element is relevant"
    return None


@dataclass(frozen=True)
class CollapseDiagnostics:
    """How much of the state a mask lets through.

    Attributes:
        effective_rank: ``exp`` of the entropy of the normalised singular values of ``M``
            (Roy and Vetterli, 2007): 1 when ``z`` carries one feature, up to ``n``.
        distinct_columns: Number of different columns that rows put their largest weight on.
        dominant_column_share: Largest fraction of rows whose top column is the same column.
        collapsed: ``True`` when every row effectively picks one and the same column.
    """

    effective_rank: float
    distinct_columns: int
    dominant_column_share: float
    collapsed: bool

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form, for JSON results."""
        return asdict(self)


def collapse_diagnostics(
    mask: np.ndarray | torch.Tensor, rank_threshold: float = 1.5
) -> CollapseDiagnostics:
    """Diagnoses whether a mask has collapsed onto a single column.

    Args:
        mask: Row-normalised ``(m, n)`` mask.
        rank_threshold: An effective rank below this, with one distinct top column, is a collapse.
    """
    array = _as_array(mask)
    singular = np.linalg.svd(array, compute_uv=False)
    total = singular.sum()
    if total <= 0:
        effective_rank = 0.0
    else:
        p = singular / total
        p = p[p > 0]
        effective_rank = float(np.exp(-(p * np.log(p)).sum()))
    top_columns = array.argmax(axis=1)
    counts = np.bincount(top_columns, minlength=array.shape[1])
    distinct = int((counts > 0).sum())
    share = float(counts.max() / array.shape[0])
    collapsed = effective_rank < rank_threshold and (distinct == 1 or share > 0.9)
    return CollapseDiagnostics(effective_rank, distinct, share, bool(collapsed))
