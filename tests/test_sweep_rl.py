"""RL cells in the sweep: spec, warm start from the sweep's BC cell, resume, report curves.

The end-to-end test runs ``benchmarks/sweeps/rl_reach.yaml`` at a tiny size (real Meta-World,
real BC, real SAC): one BC cell (2 demos, 1 epoch) and three SAC cells of 150 steps.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import torch
from conftest import SHORT_EPISODES
from matplotlib import image
from stable_baselines3 import SAC

from transmask_gym.sweep.cells import RESULT_FILE, CellState
from transmask_gym.sweep.report import write_report
from transmask_gym.sweep.rl_cells import RLCell
from transmask_gym.sweep.runner import plan_sweep, run_sweep
from transmask_gym.sweep.spec import SweepSpecError, expand_rl_cells, load_sweep, parse_sweep

pytestmark = pytest.mark.filterwarnings("ignore:Constant\\(s\\) may be too high")

RL_REACH = Path(__file__).resolve().parents[1] / "benchmarks" / "sweeps" / "rl_reach.yaml"
TINY_RL = (
    "rl.settings={total_steps: 150, learning_starts: 100, batch_size: 32, net_arch: [32, 32], "
    "standardize_steps: 100, eval_every: 100, max_episode_steps: 50}"
)


def tiny_rl_spec(cache: Path, *overrides: str):
    return load_sweep(
        RL_REACH,
        [
            "grid.n_demos=[2]",
            "grid.seeds=[0]",
            "rl.seeds=[0]",
            "settings.epochs=1",
            "settings.n_rollouts=2",
            "settings.scene_kwargs.distractors=2",
            SHORT_EPISODES,  # the BC cell's evaluation; RL sets its own time limit
            f"settings.experiment={{n_envs: 1, cache_dir: {cache}}}",
            "rl.evaluation={n_envs: 1}",
            TINY_RL,
            *overrides,
        ],
    )


@pytest.fixture(scope="module")
def rl_sweep(tmp_path_factory: pytest.TempPathFactory):
    """The tiny RL sweep run once, then run again (everything skipped)."""
    cache = tmp_path_factory.mktemp("rl-sweep-cache")
    out = tmp_path_factory.mktemp("rl-sweep")
    spec = tiny_rl_spec(cache)
    first = run_sweep(spec, out, progress=False)
    results = sorted((out / "cells").glob(f"*/{RESULT_FILE}"))
    snapshot = {path: path.stat().st_mtime_ns for path in results}
    second = run_sweep(spec, out, progress=False)
    return {
        "out": out,
        "spec": spec,
        "cache": cache,
        "first": first,
        "second": second,
        "snapshot": snapshot,
    }


def test_rl_cells_run_after_their_bc_cell_and_resume(rl_sweep) -> None:
    first, second = rl_sweep["first"], rl_sweep["second"]
    ids = [outcome.cell_id for outcome in first.outcomes]
    assert first.total == 4 and first.succeeded == 4, [o.error for o in first.outcomes]
    assert ids[0] == "metaworld-reach-v0__transmask__mlp__n2__seed0"  # BC first
    assert set(ids[1:]) == {
        f"metaworld-reach-v0__rl-{m}__sac__seed0"
        for m in ("flatten", "transmask", "transmask-bc-frozen")
    }
    assert second.skipped == 4 and not second.outcomes
    for path, mtime in rl_sweep["snapshot"].items():
        assert path.stat().st_mtime_ns == mtime, f"{path} was recomputed"


def test_rl_cell_result_and_run_directory(rl_sweep) -> None:
    cells = rl_sweep["out"] / "cells"
    directory = cells / "metaworld-reach-v0__rl-transmask-bc-frozen__sac__seed0"
    result = json.loads((directory / RESULT_FILE).read_text())
    assert result["kind"] == "rl"
    assert [row["steps"] for row in result["curve"]] == [0, 0, 100, 100, 150, 150]
    for split in ("id", "ood"):
        assert result["splits"][split]["episodes"] == 2
        assert (
            result["splits"][split]["success_rate"]
            == result["curve"][-2 if split == "id" else -1]["success_rate"]
        )
    assert result["config"]["warm_start"] == "cell:metaworld-reach-v0__transmask__mlp__n2__seed0"
    for name in ("model.zip", "rl.json", "learning_curve.png", "mask.png"):
        assert (directory / name).is_file(), name
    # The frozen mask is the BC cell's, bit for bit, after the SAC updates.
    from transmask_gym.rl import acting_extractor
    from transmask_gym.training import TrainedPolicy

    bc = TrainedPolicy.load(cells / "metaworld-reach-v0__transmask__mlp__n2__seed0" / "policy")
    model = SAC.load(directory / "model.zip", device="cpu")
    assert torch.equal(acting_extractor(model.policy).mask(), bc.policy.features_extractor.mask())
    fresh = SAC.load(cells / "metaworld-reach-v0__rl-transmask__sac__seed0" / "model.zip")
    assert not torch.equal(
        acting_extractor(fresh.policy).mask(), bc.policy.features_extractor.mask()
    )


def test_changed_rl_settings_rerun_only_the_rl_cells(rl_sweep) -> None:
    spec = tiny_rl_spec(rl_sweep["cache"], "rl.settings.total_steps=200")
    states = {s.cell.cell_id: s for s in plan_sweep(spec, rl_sweep["out"])}
    bc = states.pop("metaworld-reach-v0__transmask__mlp__n2__seed0")
    assert bc.state is CellState.DONE
    assert {s.state for s in states.values()} == {CellState.CORRUPT}
    assert all("total_steps" in s.reason for s in states.values())


def test_a_changed_bc_cell_reruns_the_rl_cells_warm_started_from_it(rl_sweep) -> None:
    spec = tiny_rl_spec(rl_sweep["cache"], "settings.epochs=2")
    states = {s.cell.cell_id: s.state for s in plan_sweep(spec, rl_sweep["out"])}
    assert states == {
        "metaworld-reach-v0__transmask__mlp__n2__seed0": CellState.CORRUPT,
        "metaworld-reach-v0__rl-flatten__sac__seed0": CellState.DONE,
        "metaworld-reach-v0__rl-transmask__sac__seed0": CellState.DONE,
        "metaworld-reach-v0__rl-transmask-bc-frozen__sac__seed0": CellState.CORRUPT,
    }


def test_report_has_the_rl_curves(rl_sweep, tmp_path: Path) -> None:
    files = write_report(rl_sweep["out"], tmp_path)
    text = files.markdown.read_text()
    assert "## RL: success rate vs environment steps" in text
    for method in ("flatten", "transmask", "transmask-bc-frozen"):
        assert f"| {method} | 150 |" in text, method
    curves = pd.read_csv(tmp_path / "rl_curves.csv")
    assert len(curves) == 3 * 3 * 2  # cells x evaluations x splits
    assert set(curves["steps"]) == {0, 100, 150}
    png = tmp_path / "rl_curves__metaworld-reach__privileged__sac.png"
    assert png in files.figures
    pixels = image.imread(png)
    assert pixels.shape[0] > 100 and np.std(pixels) > 0.01
    # The BC cell is reported as before.
    assert "## Table 1" in text and (tmp_path / "cells.csv").is_file()


@pytest.mark.slow
def test_ray_backend_ships_the_warm_start_bc_cell(tmp_path: Path) -> None:
    import importlib.util

    if importlib.util.find_spec("ray") is None:
        pytest.skip('Ray is not installed (an optional extra: pip install "transmask-gym[ray]")')
    spec = tiny_rl_spec(
        tmp_path / "cache", "rl.methods={bc: {mask: frozen, warm_start: {method: transmask}}}"
    )
    out = tmp_path / "sweep"
    ray_options = {"num_cpus": 1, "include_dashboard": False}
    summary = run_sweep(spec, out, backend="ray", ray_options=ray_options, progress=False)
    assert (summary.succeeded, summary.failed) == (2, 0), [o.error for o in summary.outcomes]
    assert (out / "cells" / "metaworld-reach-v0__rl-bc__sac__seed0" / "model.zip").is_file()
    assert run_sweep(spec, out, progress=False).skipped == 2


def test_rl_cell_without_its_bc_cell_says_so(tmp_path: Path) -> None:
    spec = tiny_rl_spec(tmp_path / "cache")
    warm = next(cell for cell in expand_rl_cells(spec) if cell.warm_cell)
    assert isinstance(warm, RLCell)
    with pytest.raises(FileNotFoundError, match="has not finished"):
        warm.run(tmp_path / "cells" / warm.cell_id)


def _with_rl(**rl: object) -> dict[str, object]:
    section: dict[str, object] = {
        "algorithms": ["sac"],
        "seeds": [0],
        "methods": {"flatten": {"extractor": "flatten"}},
    }
    section.update(rl)
    return {
        "grid": {
            "scenes": ["TransMask/metaworld-reach-v0"],
            "methods": ["bc", "transmask"],
            "heads": ["mlp"],
            "n_demos": [2],
            "seeds": [0],
        },
        "settings": {"epochs": 1, "n_rollouts": 2},
        "rl": section,
    }


@pytest.mark.parametrize(
    ("rl", "message"),
    [
        ({"algorithms": ["dqn"]}, r"rl\.algorithms\[0\]: unknown algorithm 'dqn'"),
        ({"methods": {}}, r"rl\.methods: expected a non-empty mapping"),
        ({"methods": {"a b": {}}}, r"rl\.methods\.a b: a method name must be"),
        ({"methods": {"x": {"rl_seed": 3}}}, r"rl\.methods\.x\.rl_seed: set by rl\.seeds,"),
        ({"methods": {"x": {"gamma": 0.9}}}, r"rl\.methods\.x: unknown key 'gamma'"),
        ({"methods": {"x": {"mask": "frozen"}}}, r"rl\.methods\.x: mask='frozen' loads a BC mask"),
        (
            {"methods": {"x": {"mask": "frozen", "warm_start": {"method": "vae"}}}},
            r"warm_start\.method: unknown BC method of grid\.methods 'vae'",
        ),
        (
            {"methods": {"x": {"mask": "frozen", "warm_start": {"method": "bc"}}}},
            r"warm_start\.method: 'bc' has no mask",
        ),
        (
            {
                "seeds": [0, 1],
                "methods": {"x": {"mask": "frozen", "warm_start": {"method": "transmask"}}},
            },
            r"RL seeds \[1\] have no BC cell of the same seed",
        ),
        ({"evaluation": {"n_rollouts": 3}}, r"rl\.evaluation: unknown key 'n_rollouts'"),
        ({"settings": {"total_steps": 0}}, r"total_steps must be >= 1"),
    ],
)
def test_bad_rl_sections_say_what_is_wrong(rl: dict[str, object], message: str) -> None:
    with pytest.raises(SweepSpecError, match=message):
        parse_sweep(_with_rl(**rl))


def test_warm_start_names_its_bc_cell_where_the_grid_has_several() -> None:
    data = _with_rl(
        methods={"x": {"mask": "frozen", "warm_start": {"method": "transmask", "seed": 0}}}
    )
    data["grid"]["n_demos"] = [2, 4]  # type: ignore[index]
    with pytest.raises(SweepSpecError, match=r"warm_start\.n_demos: the grid has several"):
        parse_sweep(data)
    data["rl"]["methods"]["x"]["warm_start"]["n_demos"] = 4  # type: ignore[index]
    data["rl"]["seeds"] = [0, 1]  # type: ignore[index]
    (first, second) = expand_rl_cells(parse_sweep(data))
    assert first.warm_cell == second.warm_cell == "metaworld-reach-v0__transmask__mlp__n4__seed0"


def test_rl_section_round_trips_and_names_warm_cells() -> None:
    spec = load_sweep(RL_REACH)
    assert parse_sweep(spec.to_dict()) == spec
    cells = expand_rl_cells(spec)
    assert len(cells) == 3 * 3
    warm = {cell.seed: cell.warm_cell for cell in cells if cell.method == "transmask-bc-frozen"}
    assert warm == {s: f"metaworld-reach-v0__transmask__mlp__n20__seed{s}" for s in (0, 1, 2)}
    assert parse_sweep({**_with_rl(), "rl": None}).rl is None
