"""The README's demo: BC vs TransMASK on ID and OOD, a table, and the mask heat-map.

- :class:`DemoConfig`: scene, methods, sizes, seeds, output directory.
- :func:`run_demo`: one :func:`~transmask_gym.training.experiment.run_experiment` cell per method
  and seed, then ``demo.json``, ``mask.png`` and a printed table (method x split).
- :func:`summarize`: pools the cells of each method into success counts per split.
- :func:`results_table`: the rich table.

The default size (Meta-World pick-place, 4 distractors, privileged state) is chosen to finish
within about ten minutes on two CPU cores; the options make it larger.
"""

from __future__ import annotations

import dataclasses
import shutil
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from rich.console import Console
from rich.table import Table

from transmask_gym.atomic import atomic_write_json
from transmask_gym.training.experiment import ExperimentConfig, run_experiment
from transmask_gym.training.methods import METHODS, get_method

__all__ = ["DemoConfig", "results_table", "run_demo", "summarize"]


@dataclass
class DemoConfig:
    """What the demo runs.

    Attributes:
        scene: Scene id.
        distractors: Number of distractors.
        methods: Methods to compare.
        n_demos: Demonstrations.
        epochs: Training epochs.
        n_rollouts: Evaluation episodes per split.
        seeds: Seeds (one cell per method and seed).
        n_envs: Evaluation environments stepped together.
        vec_env: ``dummy``, ``subproc`` or ``auto`` (subproc where it pays off; see
            :func:`~transmask_gym.training.vec_env.choose_vec_env`).
        out_dir: Output directory.
        cache_dir: Demonstration cache.
        progress: Show progress bars.
    """

    scene: str = field(
        default="TransMask/metaworld-pick-place-v0", metadata={"help": "Gymnasium id of the scene."}
    )
    distractors: int = field(default=4, metadata={"help": "Number of distractor objects."})
    methods: tuple[str, ...] = field(
        default=("bc", "transmask"),
        metadata={"help": f"Methods to compare, from {', '.join(sorted(METHODS))}."},
    )
    n_demos: int = field(default=50, metadata={"help": "Demonstrations to train on."})
    epochs: int = field(default=300, metadata={"help": "Training epochs."})
    n_rollouts: int = field(default=50, metadata={"help": "Evaluation episodes per split."})
    seeds: tuple[int, ...] = field(default=(0,), metadata={"help": "Seeds, one cell per seed."})
    n_envs: int = field(default=4, metadata={"help": "Evaluation environments stepped together."})
    vec_env: str = field(
        default="dummy", metadata={"help": "dummy, subproc or auto (subproc where it pays off)."}
    )
    out_dir: str = field(default="results/demo", metadata={"help": "Output directory."})
    cache_dir: str | None = field(default=None, metadata={"help": "Demonstration cache directory."})
    progress: bool = field(default=True, metadata={"help": "Show progress bars."})

    def __post_init__(self) -> None:
        self.methods = tuple(self.methods)
        self.seeds = tuple(int(seed) for seed in self.seeds)
        for method in self.methods:
            get_method(method)
        if not self.methods or not self.seeds:
            raise ValueError("The demo needs at least one method and one seed.")

    def cells(self) -> list[ExperimentConfig]:
        """One experiment cell per method and seed."""
        return [
            ExperimentConfig(
                scene=self.scene,
                distractors=self.distractors,
                method=method,
                n_demos=self.n_demos,
                seed=seed,
                epochs=self.epochs,
                n_rollouts=self.n_rollouts,
                n_envs=self.n_envs,
                vec_env=self.vec_env,
                cache_dir=self.cache_dir,
                progress=self.progress,
            )
            for method in self.methods
            for seed in self.seeds
        ]


def summarize(results: Sequence[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Pools cells by method: per split the summed successes and episodes, and the seeds' rates.

    Returns:
        ``{method: {"splits": {split: {"successes", "episodes", "success_rate", "rate_std"}},
        "auroc": mean or None}}``.
    """
    by_method: dict[str, list[dict[str, Any]]] = {}
    for result in results:
        by_method.setdefault(result["config"]["method"], []).append(result)
    summary: dict[str, dict[str, Any]] = {}
    for method, cells in by_method.items():
        splits: dict[str, Any] = {}
        for split in cells[0]["splits"]:
            rates = [cell["splits"][split]["success_rate"] for cell in cells]
            successes = sum(cell["splits"][split]["successes"] for cell in cells)
            episodes = sum(cell["splits"][split]["episodes"] for cell in cells)
            splits[split] = {
                "successes": successes,
                "episodes": episodes,
                "success_rate": successes / episodes,
                "rate_std": float(np.std(rates)),
            }
        aurocs = [cell["auroc"] for cell in cells if cell["auroc"] is not None]
        summary[method] = {"splits": splits, "auroc": float(np.mean(aurocs)) if aurocs else None}
    return summary


def results_table(summary: dict[str, dict[str, Any]], title: str) -> Table:
    """A rich table: one row per method, one column per split (rate and counts), and AUROC."""
    table = Table(title=title)
    table.add_column("method")
    splits = list(next(iter(summary.values()))["splits"])
    for split in splits:
        table.add_column(f"{split} success", justify="right")
    table.add_column("mask AUROC", justify="right")
    for method, row in summary.items():
        cells = []
        for split in splits:
            numbers = row["splits"][split]
            cells.append(
                f"{numbers['success_rate']:.2f} ({numbers['successes']}/{numbers['episodes']})"
            )
        auroc = "-" if row["auroc"] is None else f"{row['auroc']:.2f}"
        table.add_row(method, *cells, auroc)
    return table


def run_demo(config: DemoConfig, console: Console | None = None) -> dict[str, Any]:
    """Runs every cell, prints the table and writes ``demo.json`` and ``mask.png``.

    Args:
        config: What to run.
        console: Where the table is printed (default: standard output).

    Returns:
        ``{"config", "summary", "cells": [result, ...], "heatmap"}``, also in ``demo.json``.
    """
    out = Path(config.out_dir)
    results = []
    heatmap = None
    for cell in config.cells():
        cell_dir = out / f"{cell.method}__seed{cell.seed}"
        result = run_experiment(cell, cell_dir)
        results.append(result)
        if heatmap is None and result["heatmap"]:
            heatmap = out / "mask.png"
            shutil.copyfile(cell_dir / result["heatmap"], heatmap)
    summary = summarize(results)
    scene_name = config.scene.split("/")[-1]
    title = (
        f"{scene_name}, {config.distractors} distractors, {config.n_demos} demos, "
        f"{config.epochs} epochs, {len(config.seeds)} seed(s)"
    )
    document = {
        "config": dataclasses.asdict(config),
        "summary": summary,
        "cells": results,
        "heatmap": str(heatmap) if heatmap else None,
    }
    atomic_write_json(out / "demo.json", document)
    console = console or Console()
    console.print(results_table(summary, title))
    if heatmap:
        console.print(f"mask heat-map: {heatmap}")
    console.print(f"results: {out / 'demo.json'}")
    return document
