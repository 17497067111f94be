"""What a trained policy's representation says: importance per group, AUROC, collapse, figures.

- :func:`mask_extractor`: the policy's TransMask extractor, or ``None`` for unmasked methods.
- :func:`mask_summary`: importance per state group, AUROC against the layout's ground truth
  (also over the informative elements alone, and per group) and, for a mask, the collapse
  diagnostics (plain data, for results JSON); for any method whose extractor has an
  ``importance()`` (:mod:`transmask_gym.baselines.protocol`).
- :func:`write_mask_heatmap`: the mask heat-map and importance bars as a PNG (the bars alone for
  a method with importance but no mask).
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.policies import BasePolicy

from transmask_gym.baselines.protocol import importance as extractor_importance
from transmask_gym.layout import StateLayout
from transmask_gym.masking import (
    MaskCollapseWarning,
    TransMask,
    auroc_undefined_reason,
    collapse_diagnostics,
    column_importance,
    importance_auroc,
    importance_by_group,
)
from transmask_gym.masking.informative import informative_scores
from transmask_gym.masking.plotting import plot_importance, plot_mask

__all__ = ["mask_extractor", "mask_summary", "write_mask_heatmap"]


def mask_extractor(policy: BasePolicy) -> TransMask | None:
    """The policy's :class:`~transmask_gym.TransMask`, or ``None`` when it has no mask.

    Every head exposes the extractor that acts as ``features_extractor`` (the diffusion head:
    its EMA copy's), so the read-out never asks which head it is.
    """
    extractor = getattr(policy, "features_extractor", None)
    return extractor if isinstance(extractor, TransMask) else None


def _importance_and_collapse(policy: BasePolicy) -> tuple[np.ndarray, dict[str, Any] | None] | None:
    """Per-element importance and (for a mask) its collapse diagnostics; ``None`` without."""
    extractor = mask_extractor(policy)
    if extractor is not None:
        mask = extractor.mask().detach()
        diagnostics = collapse_diagnostics(mask)
        if diagnostics.collapsed:
            warnings.warn(
                f"The mask collapsed (effective rank {diagnostics.effective_rank:.2f}).",
                MaskCollapseWarning,
                stacklevel=3,
            )
        return column_importance(mask), diagnostics.to_dict()
    values = extractor_importance(getattr(policy, "features_extractor", None))
    return None if values is None else (values, None)


def mask_summary(
    policy: BasePolicy, layout: StateLayout, demo_std: np.ndarray | None = None
) -> dict[str, Any] | None:
    """Importance per group, AUROC and (for a mask) collapse diagnostics of the policy.

    Args:
        policy: A trained policy.
        layout: The scene's state layout (its ``relevant`` flags are the ground truth).
        demo_std: The demonstrations' per-element standard deviation; when given, the summary
            also has ``"informative"``: the AUROC over the elements that vary in the demos and
            the group-level AUROC (:func:`~transmask_gym.masking.informative.informative_scores`).

    Returns:
        ``{"importance": {group: value}, "auroc": float | None, "auroc_undefined": str | None,
        "collapse": {...} | None}``, or ``None`` for a policy whose extractor has no importance.
        Importance is the paper's column read-out for a mask, the extractor's ``importance()``
        otherwise, averaged per group. Where the layout has no irrelevant (or no relevant)
        element, e.g. a scene without distractors, ``auroc`` is ``None`` and ``auroc_undefined``
        says why; otherwise ``auroc_undefined`` is ``None``. ``collapse`` is ``None`` for a
        method without a mask.
    """
    found = _importance_and_collapse(policy)
    if found is None:
        return None
    importance, collapse = found
    extractor = mask_extractor(policy)
    if extractor is not None:
        layout, demo_std = _mask_layout(extractor, layout, demo_std)
    if importance.shape != (layout.size,):
        raise ValueError(
            f"The extractor's importance has shape {importance.shape}, but the layout describes "
            f"{layout.size} elements."
        )
    relevant = layout.relevant_mask()
    undefined = auroc_undefined_reason(relevant)
    return {
        "importance": importance_by_group(importance, layout),
        "auroc": None if undefined else float(importance_auroc(importance, relevant)),
        "auroc_undefined": undefined,
        "collapse": collapse,
        "informative": (
            None
            if demo_std is None
            else informative_scores(importance, layout, np.asarray(demo_std)).to_dict()
        ),
    }


def _mask_layout(
    extractor: TransMask, layout: StateLayout, demo_std: np.ndarray | None
) -> tuple[StateLayout, np.ndarray | None]:
    """The layout the mask reads: the extractor's own where it encodes the observation first.

    A pixel extractor masks the state it encodes from the images (``image_env`` as 64 features,
    not the raw pixels); the demonstrations' per-element spread then does not apply.
    """
    own = extractor.layout
    if own is not None and own.size != layout.size:
        return own, None
    return layout, demo_std


def write_mask_heatmap(
    policy: BasePolicy, layout: StateLayout, path: Path | str, title: str = "TransMask"
) -> Path | None:
    """Writes the mask heat-map PNG (the importance bars alone for a method without a mask).

    Returns:
        The path, or ``None`` for a policy whose extractor has no importance.
    """
    extractor = mask_extractor(policy)
    if extractor is not None:
        layout, _ = _mask_layout(extractor, layout, None)
        return plot_mask(extractor, path, layout=layout, title=title)
    values = extractor_importance(getattr(policy, "features_extractor", None))
    if values is None:
        return None
    return plot_importance(values, path, layout=layout, title=title)
