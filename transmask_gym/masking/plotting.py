"""Figures of a learned mask: the heat-map of ``M`` and the bar chart of column importance.

- :func:`plot_mask`: writes both panels to one PNG, labelled by state group when a layout is given.
- :func:`plot_importance`: the bar chart alone, for a method that ranks the state elements
  without a mask (group lasso's column norms, the stochastic gates' open probabilities).
- :func:`write_figure_atomically`: saves a matplotlib figure via a temporary file and a rename.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import torch
from matplotlib.figure import Figure

from transmask_gym.atomic import atomic_path
from transmask_gym.layout import StateLayout
from transmask_gym.masking.readout import column_importance

if TYPE_CHECKING:
    from transmask_gym.masking.extractor import TransMask

__all__ = ["plot_importance", "plot_mask", "write_figure_atomically"]


def write_figure_atomically(figure: Figure, path: str | Path, dpi: int = 120) -> Path:
    """Saves ``figure`` as PNG at ``path`` through a temporary file and a rename.

    Figures are built with :class:`matplotlib.figure.Figure` directly (no pyplot), so no global
    backend is touched and nothing needs closing.
    """
    with atomic_path(path) as temporary:
        figure.savefig(temporary, dpi=dpi, format="png", bbox_inches="tight")
    return Path(path)


def plot_mask(
    source: TransMask | torch.Tensor | np.ndarray,
    path: str | Path,
    layout: StateLayout | None = None,
    title: str = "TransMask",
) -> Path:
    """Draws the mask heat-map and the column-importance bars to a PNG.

    Args:
        source: A :class:`~transmask_gym.TransMask` or an ``(n, n)`` mask.
        path: Output PNG path (written atomically).
        layout: Groups to label; taken from the extractor when it has one.
        title: Figure title.

    Returns:
        The path written.
    """
    if isinstance(source, (torch.Tensor, np.ndarray)):
        mask = (
            source.detach().cpu().numpy()
            if isinstance(source, torch.Tensor)
            else np.asarray(source)
        )
    else:
        with torch.no_grad():
            mask = source.mask().cpu().numpy()
        layout = layout or source.layout
    rows, n = mask.shape
    if layout is not None and layout.size != n:
        raise ValueError(f"layout describes {layout.size} elements but the mask has n={n}.")
    # (rows + n) * 0.11 is the square mask's n * 0.22 as before, taller with more rows.
    figure = Figure(figsize=(max(6.0, n * 0.18), max(7.0, (rows + n) * 0.11)), layout="constrained")
    heat_axis, bar_axis = figure.subplots(2, 1, height_ratios=(3, 1))
    image = heat_axis.imshow(mask, cmap="viridis", aspect="auto", interpolation="nearest")
    figure.colorbar(image, ax=heat_axis, fraction=0.03, label="M[i, j]")
    heat_axis.set_title(f"{title}: mask M (rows: z, columns: state)")
    heat_axis.set_ylabel("row i of z")
    _draw_importance(bar_axis, column_importance(mask), layout, heat_axis)
    return write_figure_atomically(figure, path)


def plot_importance(
    importance: np.ndarray,
    path: str | Path,
    layout: StateLayout | None = None,
    title: str = "importance",
) -> Path:
    """Draws the per-element importance bars (values in ``[0, 1]``) to a PNG.

    Args:
        importance: One value per state element.
        path: Output PNG path (written atomically).
        layout: Groups to label (and relevant elements to colour).
        title: Figure title.

    Returns:
        The path written.
    """
    values = np.asarray(importance, dtype=np.float64).reshape(-1)
    n = len(values)
    if layout is not None and layout.size != n:
        raise ValueError(f"layout describes {layout.size} elements but the importance has {n}.")
    figure = Figure(figsize=(max(6.0, n * 0.18), 2.8), layout="constrained")
    bar_axis = figure.subplots(1, 1)
    figure.suptitle(f"{title}: importance per state element")
    _draw_importance(bar_axis, values, layout)
    return write_figure_atomically(figure, path)


def _draw_importance(
    bar_axis: Any, importance: np.ndarray, layout: StateLayout | None, heat_axis: Any = None
) -> None:
    """The importance bars, coloured and labelled by the layout (group lines on the heat-map)."""
    n = len(importance)
    axes = [bar_axis] if heat_axis is None else [heat_axis, bar_axis]
    colors = ["tab:blue"] * n
    if layout is not None:
        centers, names = [], []
        relevant = layout.relevant_mask()
        colors = ["tab:green" if flag else "tab:red" for flag in relevant]
        for group in layout.groups:
            if heat_axis is not None:
                heat_axis.axvline(group.slice.stop - 0.5, color="white", linewidth=0.6)
            bar_axis.axvline(group.slice.stop - 0.5, color="grey", linewidth=0.5)
            centers.append((group.slice.start + group.slice.stop - 1) / 2)
            names.append(group.name)
        for axis in axes:
            axis.set_xticks(centers)
            axis.set_xticklabels(names, rotation=45, ha="right", fontsize=8)
    bar_axis.bar(np.arange(n), importance, color=colors, width=0.85)
    bar_axis.set_xlim(-0.5, n - 0.5)
    bar_axis.set_ylim(0.0, 1.05)
    bar_axis.set_ylabel("importance")
    if layout is not None:
        bar_axis.set_title("column importance (green: relevant, red: irrelevant)", fontsize=9)
