"""Meta-World scenes of the covered MT50 tasks: env checkers, expert, keep-out, texture, errors."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import transmask_gym
from transmask_gym.scenes.keepout import KeepOut
from transmask_gym.scenes.metaworld.catalog import (
    METAWORLD_SCENES,
    METAWORLD_TASK_SCENES,
    metaworld_scene_id,
)
from transmask_gym.scenes.metaworld.coverage import covered_tasks, load_coverage
from transmask_gym.scenes.metaworld.keepout import distractor_region
from transmask_gym.scenes.metaworld.model import BLOCK_HALF_SIZE
from transmask_gym.scenes.metaworld.mt50 import MT50_TASKS, task_family
from transmask_gym.scenes.metaworld.scene import MetaWorldScene
from transmask_gym.scenes.sampling import SpawnError

pytestmark = pytest.mark.filterwarnings("ignore:Constant\\(s\\) may be too high")

TASK_IDS = [spec.id for spec in METAWORLD_TASK_SCENES]
# One task per family across the suite's kinds of motion: pull, press, two-object, rotate, insert.
SAMPLE = ["drawer-open-v3", "button-press-topdown-v3", "hammer-v3", "door-open-v3"]
FOOTPRINT = BLOCK_HALF_SIZE * np.sqrt(2.0)


def check(scene_id: str) -> None:
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gymnasium.make(scene_id, distractors=2)
    check_env(env.unwrapped, skip_render_check=True)
    sb3_check_env(env, warn=True)
    env.close()


def run_expert(env: gymnasium.Env, seed: int, max_steps: int = 500) -> bool:
    expert = transmask_gym.make_expert(env)
    obs, _ = env.reset(seed=seed)
    expert.reset()
    for _ in range(max_steps):
        obs, _, _, _, info = env.step(expert(obs))
        if info["success"]:
            return True
    return False


def test_covered_tasks_are_registered_and_the_coverage_file_is_generated() -> None:
    coverage = load_coverage()
    assert set(coverage) == set(MT50_TASKS), "regenerate coverage.json with the coverage script"
    for task in covered_tasks():
        assert coverage[task].id_success is not None and coverage[task].id_success >= 0.9
        assert metaworld_scene_id(task) in transmask_gym.scene_specs()
    hand_wired = {spec.task for spec in METAWORLD_SCENES}
    for task, record in coverage.items():
        if not record.covered and task not in hand_wired:
            assert record.reason and metaworld_scene_id(task) not in transmask_gym.scene_specs()


@pytest.mark.parametrize("scene_id", [metaworld_scene_id(task) for task in SAMPLE])
def test_sampled_ids_pass_gymnasium_and_sb3_env_checkers(scene_id: str) -> None:
    check(scene_id)


@pytest.mark.slow
@pytest.mark.parametrize("scene_id", TASK_IDS)
def test_every_registered_task_id_passes_env_checkers(scene_id: str) -> None:
    check(scene_id)


@pytest.mark.parametrize("task", SAMPLE)
def test_expert_succeeds_with_distractors_and_a_texture_swap_leaves_the_state(task: str) -> None:
    env = gymnasium.make(metaworld_scene_id(task), distractors=4)
    assert run_expert(env, seed=3)
    wood, _ = env.reset(seed=7, options={"table": "wood"})
    actions = [env.action_space.sample() for _ in range(15)]
    wood_run = [env.step(action)[0] for action in actions]
    marble, info = env.reset(seed=7, options={"table": "marble"})
    assert info["table"] == "marble"
    np.testing.assert_array_equal(wood, marble)
    for action, expected in zip(actions, wood_run, strict=True):
        np.testing.assert_array_equal(env.step(action)[0], expected)
    env.close()


@pytest.mark.parametrize(("task", "split"), [("hammer-v3", "id"), ("door-open-v3", "ood")])
def test_distractors_never_start_inside_the_keepout(task: str, split: str) -> None:
    env = MetaWorldScene(task, split=split, distractors=6)
    region = distractor_region(env.options.distractor_radius / 0.1)
    for seed in range(15):
        env.reset(seed=seed)
        keepout = env.keepout
        assert isinstance(keepout, KeepOut)
        placed = env.placement.distractors_xy
        assert not keepout.blocks(placed, pad=FOOTPRINT).any()
        started = np.array([env.data.xpos[body][:2] for body in env._distractor_bodies])
        np.testing.assert_allclose(started, placed, atol=1e-9)
        assert np.all(placed >= region.low) and np.all(placed <= region.high)
        # The task's own objects and goal lie in the keep-out.
        assert keepout.blocks(env.placement.target_xy[None], pad=0.0).all()
        assert keepout.blocks(env.placement.goal_xyz[None, :2], pad=0.0).all()
    env.close()


def test_ood_widens_the_task_range_and_layout_names_a_second_object() -> None:
    spans = {}
    for split in ("id", "ood"):
        env = MetaWorldScene("hammer-v3", split=split, distractors=0)
        positions = np.array([env.reset(seed=seed)[0][4:6] for seed in range(30)])
        spans[split] = np.ptp(positions, axis=0)
        assert "object2_pose" in env.state_layout.names
        assert env.state_layout.group("object2_pose").relevant
        env.close()
    assert spans["ood"][0] > 1.5 * spans["id"][0]
    wide = MetaWorldScene("hammer-v3", distractors=0, range_scale=3.0)
    assert wide.range_scale == 3.0
    wide.close()


def test_too_many_distractors_for_the_free_region_raise_a_clear_error() -> None:
    with pytest.raises(SpawnError, match=r"outside the keep-out of drawer-open-v3.*fewer"):
        MetaWorldScene("drawer-open-v3", distractors=8, distractor_radius=0.02)


def test_unknown_task_lists_the_covered_ones_and_why_others_are_not() -> None:
    with pytest.raises(ValueError, match=r"known tasks.*Covered tasks") as error:
        MetaWorldScene("drawer-open-v2")
    assert all(task in str(error.value) for task in covered_tasks())
    with pytest.raises(ValueError, match="is not an MT50 task"):
        transmask_gym.make_scene("TransMask/metaworld-drawer-opening-v0")
    with pytest.raises(ValueError, match="Did you mean 'TransMask/metaworld-drawer-open-v0'"):
        transmask_gym.make_scene("TransMask/metaworld-drawer-open-v9")
    uncovered = [task for task, record in load_coverage().items() if not record.covered]
    if uncovered:
        with pytest.raises(ValueError, match="not covered") as error:
            transmask_gym.make_scene(metaworld_scene_id(uncovered[0]))
        assert load_coverage()[uncovered[0]].reason in str(error.value)


def test_lookalike_and_range_scale_are_refused_where_they_do_not_apply() -> None:
    with pytest.raises(ValueError, match="hand-wired"):
        MetaWorldScene("drawer-open-v3", split="ood-lookalike")
    with pytest.raises(ValueError, match="range_scale applies to range tasks"):
        MetaWorldScene("push-v3", range_scale=2.0)
    with pytest.raises(ValueError, match="positive"):
        MetaWorldScene("drawer-open-v3", range_scale=-1.0)


def test_families_cover_mt50() -> None:
    families = {task_family(task) for task in MT50_TASKS}
    assert {"button", "door", "drawer", "plate", "window"} <= families
