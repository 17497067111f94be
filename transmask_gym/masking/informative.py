"""Scoring a mask against the elements that carry information in the demonstrations.

- :data:`CONSTANT_STD`: a demonstration standard deviation at or below which an element counts
  as constant.
- :func:`constant_elements`: the elements that are (nearly) constant in the demonstrations.
- :class:`InformativeScores` / :func:`informative_scores`: the AUROC over the informative
  elements only, the group-level AUROC, and which elements were left out.

An element that never changes in the demonstrations (an unrotated block's quaternion, a fixed
goal height) gives the mask no gradient signal either way, so where its column ends up says
nothing about whether the mask found the relevant elements; scoring it only adds noise to the
element AUROC. The layout stays the ground truth: such elements are marked in the read-out and
left out of the score, never relabelled. The group score ranks whole groups (importance averaged
over a group's informative elements) and leaves out groups with no informative element.

Example:
    >>> import numpy as np
    >>> from transmask_gym.layout import StateLayout
    >>> layout = StateLayout.from_sizes([("robot", 2, True), ("block", 2, False)])
    >>> importance = np.array([1.0, 0.1, 0.0, 0.5])   # block[1] is constant: its 0.5 is noise
    >>> scores = informative_scores(importance, layout, np.array([0.3, 0.2, 0.1, 0.0]))
    >>> scores.auroc, scores.constant, scores.group_auroc
    (1.0, ('block[1]',), 1.0)
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from transmask_gym.layout import StateLayout
from transmask_gym.masking.readout import auroc_undefined_reason, importance_auroc

__all__ = ["CONSTANT_STD", "InformativeScores", "constant_elements", "informative_scores"]

CONSTANT_STD = 1e-4


def constant_elements(std: np.ndarray, tol: float = CONSTANT_STD) -> np.ndarray:
    """``True`` where the demonstrations' standard deviation is at most ``tol``.

    Raises:
        ValueError: For a negative tolerance.
    """
    if tol < 0:
        raise ValueError(f"tol must be >= 0, got {tol}.")
    return np.asarray(std, dtype=np.float64) <= tol


@dataclass(frozen=True)
class InformativeScores:
    """The mask's scores over the informative elements.

    Attributes:
        auroc: Element AUROC over the informative elements; ``None`` when undefined.
        auroc_undefined: Why ``auroc`` is ``None`` (else ``None``).
        group_auroc: AUROC of the groups' mean importance against their relevance.
        group_auroc_undefined: Why ``group_auroc`` is ``None``.
        n_constant: How many elements were left out as constant.
        constant: Their names (``"group[i]"``).
        tol: The standard-deviation threshold used.
    """

    auroc: float | None
    auroc_undefined: str | None
    group_auroc: float | None
    group_auroc_undefined: str | None
    n_constant: int
    constant: tuple[str, ...]
    tol: float

    def to_dict(self) -> dict[str, Any]:
        """Plain data for results JSON."""
        data = asdict(self)
        data["constant"] = list(self.constant)
        return data


def _auroc(scores: np.ndarray, labels: np.ndarray) -> tuple[float | None, str | None]:
    reason = auroc_undefined_reason(labels)
    if reason is not None:
        return None, reason
    return float(importance_auroc(scores, labels)), None


def informative_scores(
    importance: np.ndarray, layout: StateLayout, demo_std: np.ndarray, tol: float = CONSTANT_STD
) -> InformativeScores:
    """Element and group AUROC of ``importance``, leaving out elements constant in the demos.

    Args:
        importance: Per-element importance (e.g. :func:`~.readout.column_importance`).
        layout: The state layout (ground-truth relevance).
        demo_std: Per-element standard deviation over the demonstrations (not floored).
        tol: See :func:`constant_elements`.

    Raises:
        ValueError: When the shapes disagree with the layout.
    """
    scores = np.asarray(importance, dtype=np.float64)
    std = np.asarray(demo_std, dtype=np.float64)
    if scores.shape != (layout.size,) or std.shape != (layout.size,):
        raise ValueError(
            f"Expected importance and demo_std of shape ({layout.size},), got {scores.shape} and "
            f"{std.shape}."
        )
    constant = constant_elements(std, tol)
    informative = ~constant
    relevant = layout.relevant_mask()
    auroc, undefined = _auroc(scores[informative], relevant[informative])
    group_scores, group_labels = [], []
    for group in layout.groups:
        keep = informative[group.slice]
        if keep.any():
            group_scores.append(float(scores[group.slice][keep].mean()))
            group_labels.append(group.relevant)
    group_auroc, group_undefined = _auroc(np.array(group_scores), np.array(group_labels, bool))
    names = layout.element_names()
    return InformativeScores(
        auroc=auroc,
        auroc_undefined=undefined,
        group_auroc=group_auroc,
        group_auroc_undefined=group_undefined,
        n_constant=int(constant.sum()),
        constant=tuple(names[i] for i in np.flatnonzero(constant)),
        tol=float(tol),
    )
