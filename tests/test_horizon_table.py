"""The horizons table: rows from the success-time measurements, and its refusals."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from transmask_gym.sweep.horizon_table import HORIZON_HEADER, horizon_rows, horizons_markdown

ROOT = Path(__file__).resolve().parents[1]
MEASURED = sorted((ROOT / "benchmarks" / "results" / "speed").glob("success_horizons*.json"))


def _file(keep: float = 0.995, **entry: object) -> dict[str, object]:
    scene = {
        "current_horizon": 300,
        "stored_policy_episodes": 40,
        "stored_steps_saved_at_that_horizon": 0.1,
        "all": {
            "successes": 12,
            "max": 290,
            f"horizon_keeping_{keep:g}": 288,
            "quantiles": {"p50": 90.0, "p90": 150.0},
        },
        **entry,
    }
    return {
        "keep": keep,
        "episodes_per_split": 50,
        "splits": ["id", "ood"],
        "scenes": {
            "TransMask/robosuite-push-v0": scene,
            "TransMask/robosuite-lift-v0": {**scene, "all": {"successes": 0}},
        },
    }


def test_a_row_names_the_horizon_the_successes_and_what_a_shorter_one_saves() -> None:
    (row,) = horizon_rows(_file())  # a scene without successes has no row
    assert row == [
        "robosuite-push",
        "300",
        "12 (100 expert + 40 stored episodes)",
        "90 / 150 / 290",
        "288",
        "10%",
    ]
    (unmeasured,) = horizon_rows(_file(stored_steps_saved_at_that_horizon=None))
    assert unmeasured[-1] == "–"


def test_a_file_with_another_share_kept_is_refused() -> None:
    with pytest.raises(ValueError, match=r"99\.5 % horizon; this file keeps 0\.99"):
        horizon_rows(_file(keep=0.99))


def test_the_table_covers_every_measured_scene_with_a_success() -> None:
    assert MEASURED, "benchmarks/results/speed/success_horizons*.json are tracked"
    text = horizons_markdown(MEASURED)
    lines = [line for line in text.splitlines() if line.startswith("| ")]
    assert lines[0] == "| " + " | ".join(HORIZON_HEADER) + " |"
    scenes = [
        scene
        for path in MEASURED
        for scene, entry in json.loads(path.read_text())["scenes"].items()
        if entry["all"].get("successes")
    ]
    assert len(lines) - 1 == len(scenes)
    for line, scene in zip(lines[1:], scenes, strict=True):
        cells = [cell.strip() for cell in line.strip("|").split("|")]
        assert scene.endswith(f"{cells[0]}-v0")
        assert int(cells[4]) <= int(cells[1])  # the horizon that keeps 99.5 % fits the horizon
