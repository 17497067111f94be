"""The paper-sweep estimate of ``benchmarks/cell_phases.py`` reads its sizes from the sweep file."""

from __future__ import annotations

from pathlib import Path

import pytest

from benchmarks.cell_phases import estimate_paper_sweep, paper_sweep_sizes

SWEEPS = Path(__file__).resolve().parent.parent / "benchmarks" / "sweeps"


def _bench(seconds_per_unit: float, ratio: float) -> dict:
    phase = {"ratio": ratio}
    return {
        "per_unit": {
            "collect_s_per_demo": seconds_per_unit,
            "train_s_per_batch": seconds_per_unit,
            "evaluate_s_per_rollout": {"id": seconds_per_unit},
            "transitions_per_demo": 64.0,  # one batch of 64 per demo
        },
        "phases": {"collect": phase, "train": phase, "evaluate": phase},
    }


def test_sizes_follow_the_sweep_file_and_its_search() -> None:
    sizes = paper_sweep_sizes(SWEEPS / "paper_privileged.yaml")
    assert sizes["scenes_per_simulator"] == {"metaworld": 3, "robosuite": 3}
    assert (sizes["methods"], sizes["seeds"], sizes["demos"], sizes["rollouts"]) == (3, 3, 100, 100)
    # One search run per lr (3) to 300 epochs on 80 % of the demos, plus the final 300.
    assert sizes["epochs"] == pytest.approx(300 + 0.8 * 3 * 300)
    assert sizes["splits"] == ("id", "ood")


def test_estimate_scales_each_simulator_and_names_what_it_did_not_measure() -> None:
    sizes = {
        "scenes_per_simulator": {"metaworld": 2, "robosuite": 1},
        "methods": 2,
        "seeds": 3,
        "demos": 10,
        "epochs": 5.0,
        "rollouts": 4,
        "splits": ("id", "ood"),
    }
    # Two benched Meta-World scenes share its 2 sweep scenes; robosuite has none benched.
    per_scene = {
        "TransMask/metaworld-push-v0": _bench(1.0, 2.0),
        "TransMask/metaworld-pick-place-v0": _bench(3.0, 2.0),
    }
    estimate = estimate_paper_sweep(per_scene, sizes)
    # Per seed and scene: collect 10 demos + 2 methods x (5 epochs x 10 batches + 4 rollouts x 2
    # splits, "ood" costed like "id"), at 1 s and 3 s per unit: (10 + 2 * 58) * (1 + 3) * 3.
    assert estimate["one_worker_s"] == pytest.approx((10 + 2 * 58) * (1 + 3) * 3)
    assert estimate["floor_one_worker_s"] == pytest.approx(estimate["one_worker_s"] / 2)
    assert estimate["splits_not_measured"] == ["ood"]
    assert estimate["simulators_not_measured"] == ["robosuite"]
