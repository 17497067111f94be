"""The report names the training budget: fixed epochs, or each method's validation-search choice."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest
from conftest import SHORT_EPISODES

from transmask_gym.sweep.report import write_report
from transmask_gym.sweep.runner import run_sweep
from transmask_gym.sweep.spec import load_sweep
from transmask_gym.sweep.tuning import (
    SearchGrid,
    search_grid,
    training_budget_sentence,
    tuning_markdown,
)

TINY = Path(__file__).resolve().parents[1] / "benchmarks" / "sweeps" / "tiny.yaml"


def test_search_grid_fills_a_missing_axis_from_the_fixed_value() -> None:
    assert search_grid({}, epochs=300) is None
    assert search_grid({"tune_lr": [], "tune_epochs": []}, epochs=300) is None
    assert search_grid({"tune_epochs": [5, 9], "lr": 0.003}, epochs=300) == SearchGrid(
        lrs=(0.003,), epochs=(5, 9), holdout=0.2
    )
    assert search_grid({"tune_lr": [0.01], "tune_holdout": 0.4}, epochs=7) == SearchGrid(
        lrs=(0.01,), epochs=(7,), holdout=0.4
    )


def test_the_budget_sentence_names_each_methods_own_budget() -> None:
    assert training_budget_sentence(None, 300) == "300 epochs"
    sentence = training_budget_sentence(None, 300, {"bc": {"lr": 1e-3, "epochs": 100}})
    assert sentence == "300 epochs; except `bc`: lr 0.001, epochs 100"
    grid = SearchGrid(lrs=(1e-4,), epochs=(100,), holdout=0.2)
    assert training_budget_sentence(grid, 300, {}).endswith("held out from training")


def test_tuning_table_counts_each_methods_choices() -> None:
    frame = pd.DataFrame(
        {
            "cell_id": ["a", "a", "b", "c"],
            "method": ["bc", "bc", "bc", "transmask"],
            "train.lr": [1e-3, 1e-3, 1e-3, 1e-4],
            "train.epochs": [100, 100, 100, 300],
            "train.final_loss": [0.01, 0.01, 0.03, 0.02],
        }
    )
    lines = tuning_markdown(frame, ["bc", "transmask"]).splitlines()
    assert lines[2:] == [
        "| bc | 0.001 | 100 | 2 | 0.0200 |",  # cell a counted once, not once per split
        "| transmask | 0.0001 | 300 | 1 | 0.0200 |",
    ]
    with pytest.raises(ValueError, match=r"lack \['train.lr'"):
        tuning_markdown(frame.drop(columns="train.lr"), ["bc"])


@pytest.mark.slow
def test_report_of_a_tuned_sweep_names_the_search_and_each_cells_choice(tmp_path: Path) -> None:
    overrides = [
        f"settings.experiment.cache_dir={tmp_path / 'cache'}",
        "grid.n_demos=[5]",
        SHORT_EPISODES,
        "settings.experiment.tune_lr=[0.001, 0.0001]",
        "settings.experiment.tune_epochs=[1, 2]",
        "settings.experiment.tune_holdout=0.4",
    ]
    out = tmp_path / "sweep"
    run_sweep(load_sweep(TINY, overrides), out, progress=False)
    text = write_report(out).markdown.read_text()
    assert (
        "Training: lr x epochs chosen per cell by a validation search over lr {0.001, 0.0001} x "
        "epochs {1, 2} on 40 % of the ID demonstrations held out from training; 2 rollouts"
    ) in text
    assert "## Validation search" in text
    for method in ("bc", "transmask"):
        result = json.loads(next((out / "cells").glob(f"*__{method}__*/result.json")).read_text())
        chosen = result["tuning"]
        line = f"| {method} | {chosen['lr']:g} | {chosen['epochs']} | 1 |"
        assert any(row.startswith(line) for row in text.splitlines()), line
    untuned = tmp_path / "untuned"
    run_sweep(load_sweep(TINY, overrides[:3]), untuned, progress=False)
    text = write_report(untuned).markdown.read_text()
    assert "Training: 1 epochs; 2 rollouts per split" in text
    assert "## Validation search" not in text
