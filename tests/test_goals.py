"""The held-out goal per task: the default mask against plain BC."""

from __future__ import annotations

import math

import pandas as pd

from transmask_gym.sweep.goals import goal_markdown, goal_rows

_SPLITS = ("id", "ood-distractors", "ood-target")


def _frame(tasks: dict[str, dict[str, tuple[float, float, float]]], auroc: float) -> pd.DataFrame:
    rows = []
    for task, methods in tasks.items():
        for method, rates in methods.items():
            for seed in (0, 1):
                for split, rate in zip(_SPLITS, rates, strict=True):
                    rows.append(
                        {
                            "task": task,
                            "seed": seed,
                            "method": method,
                            "split": split,
                            "success_rate": rate,
                            "cell_id": f"{task}-{method}-{seed}",
                            "informative.auroc": None if method == "bc" else auroc,
                        }
                    )
    return pd.DataFrame(rows)


def test_each_part_of_the_goal_is_judged_on_its_own_split() -> None:
    frame = _frame(
        {
            "behind": {"bc": (0.9, 0.8, 0.9), "transmask": (0.9, 0.9, 0.8)},
            "confused": {"bc": (0.9, 0.3, 0.5), "transmask": (0.9, 0.9, 0.5)},
            "half": {"bc": (1.0, 0.7, 0.6), "transmask": (1.0, 0.9, 0.6)},
        },
        auroc=0.95,
    )
    rows = {row.task: row for row in goal_rows(frame)}
    assert rows["behind"].worst_split == "ood-target"
    assert math.isclose(rows["behind"].worst_delta, -0.1)
    assert not rows["behind"].within and rows["behind"].gains is None and not rows["behind"].met
    assert rows["confused"].within and math.isclose(rows["confused"].gain or 0.0, 3.0)
    assert rows["confused"].met and rows["confused"].seeds == 2
    # BC keeps 0.7 under distractors: 1.5x that is no success rate, and the row says so.
    assert rows["half"].gains is False and not rows["half"].reachable
    assert "cannot: 1.5x BC is 1.05" in goal_markdown(frame)


def test_a_low_readout_fails_the_auroc_part_and_an_undefined_one_is_not_counted() -> None:
    tasks = {"t": {"bc": (0.9, 0.9, 0.9), "transmask": (0.9, 0.9, 0.9)}}
    low = goal_rows(_frame(tasks, auroc=0.8))[0]
    assert low.reads is False and not low.met
    # Without distractors every element is relevant: nothing to rank, so no AUROC to ask for.
    undefined = _frame(tasks, auroc=0.8).assign(**{"informative.auroc": None})
    row = goal_rows(undefined)[0]
    assert math.isnan(row.auroc) and row.reads is None and row.met
    assert "on 0 of the 0 where it is defined" in goal_markdown(undefined)


def test_a_task_without_both_methods_on_a_common_seed_is_left_out() -> None:
    frame = _frame({"t": {"bc": (0.9, 0.5, 0.5), "transmask": (0.9, 0.9, 0.9)}}, auroc=1.0)
    frame = frame[~((frame["method"] == "bc") & (frame["seed"] == 0))]
    frame = frame[~((frame["method"] == "transmask") & (frame["seed"] == 1))]
    assert goal_rows(frame) == []
    assert "No task has both" in goal_markdown(frame)
