"""The texture goal per task: shares kept on unseen tables and the image groups' read-out."""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from transmask_gym.sweep.texture_goal import (
    UNSEEN,
    group_readout,
    texture_goal_markdown,
    texture_goal_rows,
)

_GROUPS = [("image_env", False), ("image_ego", False), ("box/target/env", True), ("robot", True)]


def _success(rates: dict[tuple[str, int], tuple[float, float]], task: str = "t") -> pd.DataFrame:
    return pd.DataFrame(
        [
            {
                "task": task,
                "seed": seed,
                "method": method,
                "state_type": "visual",
                "split": split,
                "success_rate": rate,
            }
            for (method, seed), pair in rates.items()
            for split, rate in zip(("id", UNSEEN), pair, strict=True)
        ]
    )


def _importance(values: dict[int, list[float]], relevant: bool = True) -> pd.DataFrame:
    return pd.DataFrame(
        [
            {
                "task": "t",
                "seed": seed,
                "method": "transmask",
                "state_type": "visual",
                "group": group,
                "importance": value,
                "relevant": rel if relevant else None,
            }
            for seed, row in values.items()
            for (group, rel), value in zip(_GROUPS, row, strict=True)
        ]
    )


def test_a_default_that_keeps_its_success_where_bc_collapses_meets_the_goal() -> None:
    success = _success({("bc", 0): (0.4, 0.0), ("transmask", 0): (0.8, 0.7)})
    (row,) = texture_goal_rows(success, _importance({0: [0.0, 0.01, 0.3, 0.2]}))
    assert row.met and row.group_auroc == 1.0 and row.bc_keeps == 0.0
    assert "on 1 of 1 tasks" in texture_goal_markdown(success, _importance({0: [0, 0, 1, 1]}))


def test_each_part_can_fail_the_goal() -> None:
    readout = _importance({0: [0.0, 0.0, 0.3, 0.2]})
    bc_holds = _success({("bc", 0): (0.4, 0.3), ("transmask", 0): (0.8, 0.8)})
    assert not texture_goal_rows(bc_holds, readout)[0].met
    default_falls = _success({("bc", 0): (0.4, 0.0), ("transmask", 0): (0.8, 0.5)})
    assert not texture_goal_rows(default_falls, readout)[0].met
    reads_images = _importance({0: [0.5, 0.4, 0.3, 0.2]})
    good = _success({("bc", 0): (0.4, 0.0), ("transmask", 0): (0.8, 0.8)})
    (row,) = texture_goal_rows(good, reads_images)
    assert row.group_auroc == 0.0 and not row.met


def test_undefined_parts_are_not_met_and_only_common_seeds_count() -> None:
    never = _success({("bc", 0): (0.0, 0.0), ("transmask", 0): (0.8, 0.8)})
    (row,) = texture_goal_rows(never, _importance({0: [0, 0, 1, 1]}))
    assert math.isnan(row.bc_keeps) and not row.met
    no_layout = _success({("bc", 0): (0.4, 0.0), ("transmask", 0): (0.8, 0.8)})
    (row,) = texture_goal_rows(no_layout, _importance({0: [0, 0, 1, 1]}, relevant=False))
    assert math.isnan(row.group_auroc) and not row.met
    extra_seed = _success(
        {("bc", 0): (0.4, 0.0), ("transmask", 0): (0.8, 0.8), ("transmask", 1): (0.0, 0.0)}
    )
    (row,) = texture_goal_rows(extra_seed, _importance({0: [0, 0, 1, 1], 1: [1, 1, 0, 0]}))
    assert row.seeds == 1 and row.default_id == 0.8 and row.group_auroc == 1.0


def test_a_store_without_the_unseen_split_has_no_rows() -> None:
    frame = _success({("bc", 0): (0.4, 0.0), ("transmask", 0): (0.8, 0.8)})
    assert texture_goal_rows(frame[frame["split"] == "id"], _importance({0: [0, 0, 1, 1]})) == []


def test_a_task_where_either_method_rarely_succeeds_in_distribution_is_not_judged() -> None:
    # 0.1 is two successes in 20 rollouts: a share kept of 250 % is noise, not robustness.
    rare = _success({("bc", 0): (0.1, 0.0), ("transmask", 0): (0.1, 0.25)})
    (row,) = texture_goal_rows(rare, _importance({0: [0, 0, 1, 1]}))
    assert row.default_holds and row.bc_falls and row.reads_boxes
    assert not row.judged and not row.met


def test_the_group_readout_ranks_relevant_groups_over_image_groups() -> None:
    importance = {"image_env": 0.02, "image_ego": 0.3, "box/target/env": 0.2, "robot": 0.4}
    image, relevant, auroc = group_readout(importance, {"box/target/env", "robot", "image_ego"})
    assert math.isclose(image, 0.16) and math.isclose(relevant, 0.3) and auroc == 0.75
    assert all(math.isnan(v) for v in group_readout({"robot": 0.4}, {"robot"}))


def test_the_readme_texture_lines_count_the_goal_of_each_texture_store(tmp_path: Path) -> None:
    from transmask_gym.sweep.results import importance_frame, load_results, success_frame
    from transmask_gym.sweep.tables import TEXTURE_STORES, texture_claim_markdown
    from transmask_gym.training.methods import get_method

    root = Path(__file__).resolve().parents[1]
    text = texture_claim_markdown(root)
    stores = [line for line in text.splitlines() if line.startswith("- ")]
    assert len(stores) == len(TEXTURE_STORES)
    for line, (store, _) in zip(stores, TEXTURE_STORES, strict=True):
        if not (root / store / "store.json").is_file():
            assert "no cell yet" in line
            continue
        results = load_results(root / store)
        block = text.split(line, 1)[1].split("\n- ", 1)[0]
        for method in results.spec.grid.methods:
            if not get_method(method).masked:  # bc, oracle: on the store's page only
                assert f"  - `{method}`" not in block
                continue
            rows = texture_goal_rows(
                success_frame(results), importance_frame(results), default=method
            )
            (mine,) = [m for m in block.splitlines() if m.startswith(f"  - `{method}`")]
            if rows:
                met = [row.task for row in rows if row.met]
                assert f"the goal met on {len(met)} of the {sum(r.judged for r in rows)} " in mine
                assert all(task in mine for task in met)
            else:
                assert "no task has it" in mine
    assert all("no cell yet" in line for line in texture_claim_markdown(tmp_path).splitlines())
