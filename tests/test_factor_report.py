"""Factor-wise evaluation end to end: the expert ceiling, the per-factor and power tables."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from conftest import SHORT_EPISODES
from scipy import stats

from transmask_gym.data.scene_config import SceneConfig
from transmask_gym.sweep.power import paired_mdd, subjects_needed, two_proportion_mdd
from transmask_gym.sweep.report import write_report
from transmask_gym.sweep.runner import run_sweep
from transmask_gym.sweep.spec import load_sweep
from transmask_gym.training.ceiling import CEILING_DIR, expert_ceiling

TINY = Path(__file__).resolve().parents[1] / "benchmarks" / "sweeps" / "tiny.yaml"
SPLITS = ["id", "ood-target", "ood-lookalike"]


def test_two_proportion_mdd_has_the_stated_power() -> None:
    rng = np.random.default_rng(0)
    n, p = 200, 0.5
    delta = two_proportion_mdd(n, p)
    a = rng.binomial(n, p, size=4000) / n
    b = rng.binomial(n, p + delta, size=4000) / n
    pooled = (a + b) / 2
    z = (b - a) / np.sqrt(2 * pooled * (1 - pooled) / n)
    assert abs(np.mean(np.abs(z) > stats.norm.ppf(0.975)) - 0.8) < 0.04


def test_paired_mdd_has_the_stated_power_and_sizes_agree() -> None:
    rng = np.random.default_rng(1)
    n, sd = 10, 0.1
    delta = paired_mdd(sd, n)
    diffs = rng.normal(delta, sd, size=(4000, n))
    p_values = stats.ttest_1samp(diffs, 0.0, axis=1).pvalue
    assert abs(np.mean(p_values < 0.05) - 0.8) < 0.04
    needed = subjects_needed(delta, sd)
    assert needed == n and paired_mdd(sd, n - 1) > delta
    with pytest.raises(ValueError, match="delta must be a positive"):
        subjects_needed(0.0, sd)


def test_expert_ceiling_is_cached_per_split(tmp_path: Path) -> None:
    scene = SceneConfig(scene="TransMask/metaworld-push-v0", distractors=1)
    first = expert_ceiling(scene, ["id", "ood-target"], 4, seed=3, n_envs=2, cache_dir=tmp_path)
    assert set(first) == {"id", "ood-target"} and not first["id"]["cache_hit"]
    assert all(entry["episodes"] == 4 for entry in first.values())
    assert len(list((tmp_path / CEILING_DIR).iterdir())) == 2
    again = expert_ceiling(scene, ["id"], 4, seed=3, n_envs=1, cache_dir=tmp_path)
    assert again["id"]["cache_hit"] and again["id"]["successes"] == first["id"]["successes"]


def test_factor_sweep_report(tmp_path: Path) -> None:
    cache = tmp_path / "cache"
    spec = load_sweep(
        TINY,
        [
            f"settings.experiment.cache_dir={cache}",
            f"settings.splits={json.dumps(SPLITS)}",
            SHORT_EPISODES,
        ],
    )
    out = tmp_path / "sweep"
    run_sweep(spec, out, progress=False)
    result = json.loads(next((out / "cells").glob("*__bc__*/result.json")).read_text())
    assert set(result["splits"]) == set(SPLITS) == set(result["expert"])
    files = write_report(out)
    text = files.markdown.read_text()
    assert "## Per factor" in text
    assert "| method | ID | OOD-TARGET | OOD-LOOKALIKE |" in text
    expert_line = next(line for line in text.splitlines() if line.startswith("| expert (ceiling)"))
    rate = result["expert"]["ood-target"]["success_rate"]
    assert f"{rate:.2f}" in expert_line.split("|")[3]
    assert "## Power" in text and "transmask − bc" in text
    masked = json.loads(next((out / "cells").glob("*__transmask__*/result.json")).read_text())
    informative = masked["informative"]
    assert informative["n_constant"] == len(informative["constant"])
    assert "## Mask read-out over the informative elements" in text
    assert "Group AUROC" in text


@pytest.mark.parametrize("name", ["lift_fair", "paper_privileged_powered", "extrapolation_0d"])
def test_the_new_sweep_files_validate(name: str) -> None:
    spec = load_sweep(TINY.with_name(f"{name}.yaml"))
    assert "id" in spec.settings.splits and len(spec.settings.splits) >= 2
    if name == "lift_fair":
        assert spec.settings.experiment["tune_lr"] and spec.settings.experiment["tune_epochs"]


def test_sweep_files_name_known_splits_only() -> None:
    from transmask_gym.sweep.spec import SweepSpecError

    with pytest.raises(SweepSpecError, match=r"settings.splits\[1\]: unknown split 'ood-tabel'"):
        load_sweep(TINY, ["settings.splits=[id, ood-tabel]"])


def test_the_power_table_of_a_store_without_the_reference_compares_nothing() -> None:
    # A twin store runs one method alone (e.g. the default without its column scale).
    import pandas as pd

    from transmask_gym.sweep.power import power_markdown

    frame = pd.DataFrame(
        {
            "method": "transmask",
            "task": "t",
            "seed": [0, 1],
            "split": "id",
            "success_rate": [0.5, 0.6],
            "successes": [5, 6],
            "episodes": 10,
            "state_type": "privileged",
            "head": "mlp",
            "n_demos": 10,
        }
    )
    lines = power_markdown(frame, ["bc", "transmask"]).splitlines()
    assert "comparison" in lines[0] and len(lines) == 2  # the header alone, no row, no error
    frame = pd.concat([frame, frame.assign(method="bc", success_rate=[0.4, 0.4])])
    assert "transmask − bc" in power_markdown(frame, ["bc", "transmask"])
