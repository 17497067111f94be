"""The report's account of the training budget: fixed, or chosen per cell by a validation search.

- :func:`search_grid`: the sweep's validation-search grid (learning rates, epoch counts, held-out
  fraction), or ``None`` when its cells train with the fixed ``lr`` and ``epochs``.
- :func:`training_budget_sentence`: the phrase the report's tables use for the budget.
- :func:`tuning_markdown`: per method, how often each (lr, epochs) point was chosen, with the
  final training loss of those cells.

Example:
    >>> grid = search_grid({"tune_lr": [1e-4, 1e-3], "tune_epochs": [100]}, epochs=300)
    >>> grid
    SearchGrid(lrs=(0.0001, 0.001), epochs=(100,), holdout=0.2)
    >>> training_budget_sentence(grid, 300)
    'lr x epochs chosen per cell by a validation search over lr {0.0001, 0.001} x epochs {100} \
on 20 % of the ID demonstrations held out from training'
    >>> training_budget_sentence(None, 300)
    '300 epochs'
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import pandas as pd

from transmask_gym.sweep.markdown import markdown_table
from transmask_gym.training.experiment import ExperimentConfig
from transmask_gym.training.tune import search_axes

__all__ = ["SearchGrid", "search_grid", "training_budget_sentence", "tuning_markdown"]


@dataclass(frozen=True)
class SearchGrid:
    """The validation search every cell of a sweep ran.

    Attributes:
        lrs: The learning rates tried.
        epochs: The epoch counts tried.
        holdout: The fraction of the ID training demonstrations held out to score them.
    """

    lrs: tuple[float, ...]
    epochs: tuple[int, ...]
    holdout: float


def search_grid(experiment: Mapping[str, Any], epochs: int) -> SearchGrid | None:
    """The sweep's search grid from its ``settings.experiment``; ``None`` without a search.

    An empty ``tune_lr`` (or ``tune_epochs``) searches the other axis only, at the fixed ``lr``
    (or ``epochs``), as the experiment itself does; a key left out takes
    :class:`~transmask_gym.training.experiment.ExperimentConfig`'s default.
    """
    defaults = {f.name: f.default for f in dataclasses.fields(ExperimentConfig)}
    tune_lr, tune_epochs = experiment.get("tune_lr", ()), experiment.get("tune_epochs", ())
    if not tune_lr and not tune_epochs:
        return None
    lrs, counts = search_axes(
        tune_lr, tune_epochs, lr=experiment.get("lr", defaults["lr"]), n_epochs=epochs
    )
    return SearchGrid(
        lrs=lrs,
        epochs=counts,
        holdout=float(experiment.get("tune_holdout", defaults["tune_holdout"])),
    )


def training_budget_sentence(
    grid: SearchGrid | None,
    epochs: int,
    overrides: Mapping[str, Mapping[str, Any]] | None = None,
) -> str:
    """``"300 epochs"``, or the validation search the cells' lr and epochs came from.

    ``overrides``: the sweep's ``method_overrides`` of the methods reported, named after it
    (``"300 epochs; except `bc`: epochs 100, lr 0.001"``).
    """
    if grid is None:
        sentence = f"{epochs} epochs"
    else:
        lrs = ", ".join(f"{v:g}" for v in grid.lrs)
        counts = ", ".join(str(v) for v in grid.epochs)
        sentence = (
            f"lr x epochs chosen per cell by a validation search over lr {{{lrs}}} x epochs "
            f"{{{counts}}} on {grid.holdout * 100:g} % of the ID demonstrations held out from "
            "training"
        )
    if overrides:
        sentence += "; except " + "; ".join(
            f"`{method}`: " + ", ".join(f"{key} {_plain_number(v)}" for key, v in fields.items())
            for method, fields in overrides.items()
        )
    return sentence


def _plain_number(value: Any) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def tuning_markdown(frame: pd.DataFrame, methods: Sequence[str]) -> str:
    """Per method and chosen (lr, epochs): the cells that chose it and their final loss.

    Args:
        frame: :func:`~transmask_gym.sweep.results.success_frame` (one row per cell and split);
            needs its ``train.lr``, ``train.epochs`` and ``train.final_loss`` columns.
        methods: The methods in report order.
    """
    needed = ["train.lr", "train.epochs", "train.final_loss"]
    missing = [c for c in needed if c not in frame.columns]
    if missing:
        raise ValueError(
            f"The cells' results lack {missing}: they were written before the training budget "
            "was recorded; rerun those cells."
        )
    cells = frame.drop_duplicates("cell_id")
    rows = []
    for method in methods:
        chosen = cells[cells["method"] == method].groupby(["train.lr", "train.epochs"])
        for (lr, epochs), group in chosen:
            rows.append(
                [
                    method,
                    f"{lr:g}",
                    str(int(epochs)),
                    str(len(group)),
                    f"{group['train.final_loss'].mean():.4f}",
                ]
            )
    header = ["method", "lr", "epochs", "cells", "final training loss (mean)"]
    return markdown_table(header, rows)
