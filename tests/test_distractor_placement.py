"""The ``distractor_placement`` option of the Meta-World range tasks: where, OOD, expert, errors."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium
import numpy as np
import pytest

import transmask_gym
from transmask_gym.scenes.metaworld.model import BLOCK_HALF_SIZE
from transmask_gym.scenes.metaworld.placement import (
    CROWDED_WIDENING,
    DISTRACTOR_PLACEMENTS,
    DISTRACTOR_PRESETS,
    FALLBACK_PRESET,
    NEAR_TARGET_MARGIN,
    distractor_preset,
    placement_region,
)
from transmask_gym.scenes.metaworld.scene import MetaWorldScene
from transmask_gym.sweep.tables import CONFUSION_DEMOS, confused_bc

RECORDS = Path(__file__).resolve().parents[1] / "benchmarks" / "results" / "confusion"

pytestmark = pytest.mark.filterwarnings("ignore:Constant\\(s\\) may be too high")

FOOTPRINT = BLOCK_HALF_SIZE * np.sqrt(2.0)


def inside(xy: np.ndarray, low: tuple[float, float], high: tuple[float, float]) -> np.ndarray:
    return np.all((xy >= np.asarray(low) - 1e-9) & (xy <= np.asarray(high) + 1e-9), axis=1)


def distractor_starts(env: MetaWorldScene, seeds: range) -> np.ndarray:
    """Every distractor's xy at reset, read back from the simulator, over ``seeds``."""
    starts = []
    for seed in seeds:
        env.reset(seed=seed)
        assert env.keepout is not None and env.placement is not None
        placed = env.placement.distractors_xy
        assert not env.keepout.blocks(placed, pad=FOOTPRINT).any()
        starts.append([env.data.xpos[body][:2] for body in env._distractor_bodies])
    return np.concatenate(starts)


def test_near_target_puts_distractors_around_the_target_and_ood_moves_them_out() -> None:
    env = MetaWorldScene("sweep-v3", distractor_placement="near-target")
    own = env.metaworld_env._random_reset_space
    region = env.distractor_region
    assert region is not None
    # Sweep's puck spawns in x [-0.1, 0.1], y [0.6, 0.7]: the rectangle is that plus the margin.
    assert region.low == pytest.approx((-0.1 - NEAR_TARGET_MARGIN, 0.6 - NEAR_TARGET_MARGIN))
    assert region.high == pytest.approx((0.1 + NEAR_TARGET_MARGIN, 0.7 + NEAR_TARGET_MARGIN))
    assert np.all(own.low[:2] >= region.low) and np.all(own.high[:2] <= region.high)
    starts = distractor_starts(env, range(12))
    env.close()
    assert inside(starts, region.low, region.high).all()
    ood = MetaWorldScene("sweep-v3", split="ood-distractors", distractor_placement="near-target")
    assert ood.range_scale == 1.0  # the target keeps its ID range
    moved = distractor_starts(ood, range(12))
    ood.close()
    outside = ~inside(moved, region.low, region.high)
    assert outside.mean() > 0.4, f"only {outside.mean():.0%} of OOD distractors left the ID range"
    # The default placement is today's table rectangle, away from sweep's near-target one.
    default = MetaWorldScene("sweep-v3", distractors=0)
    assert default.distractor_placement == "region"
    assert default.distractor_region == placement_region("region", (0, 0), (0, 0), 1.0)
    default.close()


def test_near_path_takes_in_the_hand_start_and_a_crowded_rectangle_is_widened() -> None:
    env = MetaWorldScene("button-press-topdown-v3", distractor_placement="near-path")
    region = env.distractor_region
    assert region is not None
    hand = np.asarray(env.metaworld_env.hand_init_pos)[:2]
    assert inside(hand[None], region.low, region.high).all()
    assert inside(distractor_starts(env, range(6)), region.low, region.high).all()
    env.close()
    # The button's box fills its near-target rectangle: every episode draws from the widened one.
    crowded = MetaWorldScene("button-press-topdown-v3", distractor_placement="near-target")
    own = crowded.metaworld_env._random_reset_space
    narrow = crowded.distractor_region
    wide = placement_region("near-target", own.low[:2], own.high[:2], CROWDED_WIDENING)
    assert narrow is not None
    starts = distractor_starts(crowded, range(6))
    crowded.close()
    assert inside(starts, wide.low, wide.high).all()
    assert not inside(starts, narrow.low, narrow.high).all()


@pytest.mark.parametrize(
    ("task", "placement"), [("coffee-push-v3", "near-target"), ("drawer-close-v3", "near-path")]
)
def test_expert_still_succeeds_with_confusing_distractors(task: str, placement: str) -> None:
    env = gymnasium.make(
        f"TransMask/metaworld-{task.removesuffix('-v3')}-v0", distractor_placement=placement
    )
    expert = transmask_gym.make_expert(env)
    for seed in (0, 1):
        obs, _ = env.reset(seed=seed)
        expert.reset()
        success = False
        for _ in range(500):
            obs, _, _, _, info = env.step(expert(obs))
            if info["success"]:
                success = True
                break
        assert success, f"the expert failed {task} with {placement} distractors, seed {seed}"
    env.close()


def test_bad_placements_give_a_clear_error() -> None:
    with pytest.raises(
        ValueError, match=r"Unknown distractor_placement 'nearby'.*near-target.*'preset'"
    ):
        MetaWorldScene("sweep-v3", distractor_placement="nearby")
    with pytest.raises(ValueError, match="distractor_placement applies to range tasks"):
        MetaWorldScene("push-v3", distractor_placement="near-target")
    with pytest.raises(ValueError, match="needs the hand's start"):
        placement_region("near-path", (0.0, 0.6), (0.1, 0.7), 1.0)
    assert set(DISTRACTOR_PLACEMENTS) == {"region", "near-target", "near-path"}


@pytest.mark.parametrize(
    ("task", "placement"),
    [("hammer-v3", "near-target"), ("door-open-v3", "near-path"), ("pick-place-v3", None)],
)
def test_a_preset_task_builds_with_its_placement(task: str, placement: str | None) -> None:
    env = MetaWorldScene(task, distractors=2, distractor_placement="preset")
    assert env.distractor_placement == placement  # None: a hand-wired task keeps its disc
    if placement is not None:
        assert placement == DISTRACTOR_PRESETS[task].placement
        same = MetaWorldScene(task, distractors=2, distractor_placement=placement)
        assert env.distractor_region == same.distractor_region
        same.close()
    env.reset(seed=0)
    env.close()
    # A range task without a record falls back to near-target, marked as not measured.
    assert distractor_preset("soccer-v3") == FALLBACK_PRESET  # not covered: no record
    assert FALLBACK_PRESET.confuses is None


def test_presets_are_what_the_confusion_records_say() -> None:
    records: dict[str, list[dict]] = {}
    for path in RECORDS.glob("*.json"):
        record = json.loads(path.read_text())
        if record["config"]["n_demos"] == CONFUSION_DEMOS and not record["config"]["lookalike"]:
            records.setdefault(record["task"], []).append(record)
    for task, preset in DISTRACTOR_PRESETS.items():
        assert task in records, f"{task} has a preset but no confusion record"
        chosen = [
            record
            for record in records[task]
            if record["placement"] == preset.placement
            and record["config"]["distractors"] == preset.distractors
        ]
        assert chosen, f"no record of {task}'s preset {preset}"
        assert confused_bc(chosen[0]) is preset.confuses, (task, preset)
        if not preset.confuses:
            assert not any(confused_bc(record) for record in records[task]), task
