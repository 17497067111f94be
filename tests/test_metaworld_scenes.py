"""Meta-World scenes: spaces, layout, physics of distractors, textures, spawn discs, experts."""

from __future__ import annotations

import warnings

import gymnasium
import numpy as np
import pytest

import transmask_gym
from transmask_gym.scenes.metaworld.catalog import METAWORLD_SCENES
from transmask_gym.scenes.metaworld.scene import MetaWorldScene
from transmask_gym.scenes.metaworld.tasks import METAWORLD_TABLES, WORKSPACE_CENTER
from transmask_gym.scenes.sampling import SpawnError

IDS = [spec.id for spec in METAWORLD_SCENES]
TASKS = [spec.task for spec in METAWORLD_SCENES]

pytestmark = pytest.mark.filterwarnings("ignore:Constant\\(s\\) may be too high")


@pytest.fixture(scope="module")
def push_scene() -> MetaWorldScene:
    env = MetaWorldScene("push-v3", distractors=4, render_mode="rgb_array", width=96, height=96)
    yield env
    env.close()


def run_expert(env: gymnasium.Env, seed: int, max_steps: int) -> bool:
    expert = transmask_gym.make_expert(env)
    obs, _ = env.reset(seed=seed)
    expert.reset()
    for _ in range(max_steps):
        obs, _, terminated, truncated, info = env.step(expert(obs))
        if info["success"]:
            return True
        if terminated or truncated:
            return False
    return False


@pytest.mark.parametrize("scene_id", IDS)
def test_observations_lie_in_space_and_layout_covers_vector(scene_id: str) -> None:
    env = gymnasium.make(scene_id, split="ood", distractors=4, table="marble")
    layout = env.get_wrapper_attr("state_layout")
    obs, info = env.reset(seed=0)
    assert info["table"] == "marble"
    assert obs.dtype == np.float32 and env.observation_space.contains(obs)
    covered = np.zeros(layout.size, dtype=int)
    for group in layout.groups:
        covered[group.slice] += 1
    assert layout.size == obs.shape[0] == 14 + 7 * 4
    assert np.all(covered == 1)
    relevant = {g.name for g in layout.groups if g.relevant}
    target = {"target_pose"} if env.get_wrapper_attr("task").target_relevant else set()
    assert relevant == {"robot", "goal"} | target
    for _ in range(20):
        obs, _, terminated, truncated, info = env.step(env.action_space.sample())
        assert env.observation_space.contains(obs)
        assert isinstance(info["success"], bool) and not terminated and not truncated
    env.close()


def test_native_mode_is_metaworld_observation() -> None:
    env = gymnasium.make("TransMask/metaworld-push-v0", obs_mode="native", distractors=2)
    obs, _ = env.reset(seed=1)
    assert obs.shape == (39,) and env.observation_space.contains(obs)
    mw = env.unwrapped.metaworld_env
    np.testing.assert_allclose(obs[4:7], mw._get_pos_objects(), atol=1e-6)
    np.testing.assert_allclose(obs[36:39], mw._target_pos, atol=1e-6)
    assert run_expert(env, seed=1, max_steps=200)
    env.close()


def test_gymnasium_and_sb3_env_checkers_pass() -> None:
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gymnasium.make("TransMask/metaworld-pick-place-v0", split="ood", distractors=4)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)
        sb3_check_env(env.unwrapped)
    env.close()


def test_dial_target_pose_follows_the_dial_angle() -> None:
    env = MetaWorldScene("dial-turn-v3", distractors=1)
    obs, _ = env.reset(seed=0)
    joint = env.model.joint("knob_Joint_1")
    env.data.qpos[joint.qposadr[0]] = 0.8
    turned, *_ = env.step(np.zeros(4, dtype=np.float32))
    target = env.state_layout.group("target_pose").slice
    w, z = turned[target][3], turned[target][6]
    assert 2.0 * np.arctan2(z, w) == pytest.approx(0.8, abs=0.05)
    assert np.linalg.norm(turned[target][:2] - obs[target][:2]) > 0.02  # the rim point moved
    env.close()


def test_pushed_distractor_moves_and_does_not_pass_through_target(
    push_scene: MetaWorldScene,
) -> None:
    env = push_scene
    obs, _ = env.reset(seed=2)
    layout = env.state_layout
    target_xy = obs[layout.group("target_pose").slice][:2].copy()
    others_before = obs[layout.group("distractor_1").slice][:3].copy()
    joint = env.model.joint("distractor_0_joint")
    qpos, dof = joint.qposadr[0], joint.dofadr[0]
    env.data.qpos[qpos : qpos + 3] = (target_xy[0] + 0.1, target_xy[1], 0.02)
    env.data.qvel[dof : dof + 3] = (-2.0, 0.0, 0.0)  # slide it straight at the target
    start = env.data.qpos[qpos : qpos + 3].copy()
    closest = np.inf
    for _ in range(40):
        obs, *_ = env.step(np.zeros(4, dtype=np.float32))
        pushed = obs[layout.group("distractor_0").slice][:2]
        target_now = obs[layout.group("target_pose").slice][:2]
        closest = min(closest, float(np.linalg.norm(pushed - target_now)))
    moved = np.linalg.norm(obs[layout.group("distractor_0").slice][:3] - start)
    assert moved > 0.03
    # Centres stay about puck radius 0.02 + cube half size 0.02 apart (less a little for the
    # cube turning and soft contacts); passing through would bring them near 0.
    assert closest > 0.03
    target_now = obs[layout.group("target_pose").slice][:2]
    assert obs[layout.group("distractor_0").slice][0] - target_now[0] > 0.03  # stopped on its side
    np.testing.assert_allclose(
        obs[layout.group("distractor_1").slice][:3], others_before, atol=2e-3
    )


def test_texture_swap_changes_table_pixels_not_state(push_scene: MetaWorldScene) -> None:
    env = push_scene
    obs_wood, info = env.reset(seed=3, options={"table": "wood"})
    image_wood = env.render()
    obs_marble, info_marble = env.reset(seed=3, options={"table": "marble"})
    image_marble = env.render()
    assert (info["table"], info_marble["table"]) == ("wood", "marble")
    np.testing.assert_array_equal(obs_wood, obs_marble)
    assert image_wood.shape == (96, 96, 3) and image_wood.dtype == np.uint8
    table = np.isin(env.render_segmentation()[..., 0], env.object_geoms["table"])
    difference = np.abs(image_wood.astype(float) - image_marble.astype(float)).sum(axis=2)
    assert difference[table].mean() > 30.0
    assert difference[~table].mean() < difference[table].mean() / 3.0


def test_texture_drawn_per_reset_from_tuple() -> None:
    env = MetaWorldScene("push-v3", distractors=0, table=tuple(METAWORLD_TABLES))
    drawn = {env.reset(seed=seed)[1]["table"] for seed in range(16)}
    assert len(drawn) >= 3 and drawn <= set(METAWORLD_TABLES)
    env.close()


@pytest.mark.parametrize("camera", ["transmask_front", "corner"])
def test_render_is_right_side_up(camera: str) -> None:
    env = MetaWorldScene(
        "pick-place-v3", render_mode="rgb_array", camera=camera, width=64, height=64
    )
    env.reset(seed=0)
    segmentation = env.render_segmentation()
    assert segmentation.shape == (64, 64, 2)
    rows, _ = np.nonzero(np.isin(segmentation[..., 0], env.object_geoms["table"]))
    assert rows.size > 0 and rows.mean() > 32  # the table fills the lower half of the image
    env.close()


@pytest.mark.parametrize(("split", "radius"), [("id", 0.1), ("ood", 0.2)])
def test_spawn_radius_holds_over_many_resets(split: str, radius: float) -> None:
    env = MetaWorldScene("pick-place-v3", split=split, distractors=4)
    layout = env.state_layout
    center = np.asarray(WORKSPACE_CENTER)
    farthest = 0.0
    for seed in range(25):
        obs, _ = env.reset(seed=seed)
        points = [obs[layout.group("target_pose").slice][:2], obs[layout.group("goal").slice][:2]]
        points += [obs[layout.group(f"distractor_{i}").slice][:2] for i in range(4)]
        distances = np.linalg.norm(np.array(points) - center, axis=1)
        assert np.all(distances <= radius + 1e-4)
        farthest = max(farthest, float(distances.max()))
        separations = [np.linalg.norm(a - b) for i, a in enumerate(points) for b in points[i + 1 :]]
        assert min(separations) > 0.05
    assert farthest > 0.85 * radius  # the whole disc is used
    env.close()


def test_same_seed_same_state_different_seed_differs() -> None:
    env = MetaWorldScene("push-v3", table=("wood", "marble", "granite"))
    first, info_first = env.reset(seed=7)
    placement = env.placement
    env.reset(seed=8)
    second, info_second = env.reset(seed=7)
    np.testing.assert_array_equal(first, second)
    np.testing.assert_array_equal(placement.distractors_xy, env.placement.distractors_xy)
    assert info_first["table"] == info_second["table"]
    other, _ = env.reset(seed=8)
    assert not np.allclose(first, other)
    env.close()


def test_time_limit_truncates_and_metaworld_never_raises() -> None:
    env = gymnasium.make("TransMask/metaworld-dial-turn-v0", distractors=0)
    env.reset(seed=0)
    zero = np.zeros(4, dtype=np.float32)
    for step in range(1, 501):
        _, _, terminated, truncated, _ = env.step(zero)
        assert not terminated and truncated == (step == 500)
    env.unwrapped.step(zero)  # Meta-World itself would raise past its 500 steps
    env.close()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"task": "window-open-v2"}, "known tasks"),
        ({"table": "oak"}, "known textures"),
        ({"distractors": 9}, "0 to 8"),
        ({"spawn_radius": 0.05}, "too small"),
        ({"distractors": 8, "spawn_radius": 0.08}, "too small"),
        ({"spawn_radius": 0.3}, "at most 0.25"),
        ({"camera": "nope"}, "known cameras"),
    ],
)
def test_bad_input_gets_a_clear_error(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        MetaWorldScene(**kwargs)


def test_spawn_error_is_a_value_error_subclass() -> None:
    with pytest.raises(SpawnError):
        MetaWorldScene("dial-turn-v3", lookalike=True, distractors=4, spawn_radius=0.1)


def test_lookalike_distractors_copy_the_target() -> None:
    env = MetaWorldScene("push-v3", lookalike=True, distractors=2)
    env.reset(seed=0)
    target = env.object_geoms["target"]
    copy = env.object_geoms["distractor_0"]
    np.testing.assert_allclose(env.model.geom_size[copy], env.model.geom_size[target])
    np.testing.assert_allclose(env.model.geom_rgba[copy], env.model.geom_rgba[target])
    env.close()


@pytest.mark.parametrize("task", TASKS)
def test_expert_succeeds_on_a_few_id_episodes(task: str) -> None:
    env = gymnasium.make(f"TransMask/metaworld-{task.removesuffix('-v3')}-v0", split="id")
    assert all(run_expert(env, seed=seed, max_steps=300) for seed in range(3))
    env.close()


@pytest.mark.slow
@pytest.mark.parametrize("task", TASKS)
def test_expert_mostly_succeeds_ood(task: str) -> None:
    env = gymnasium.make(f"TransMask/metaworld-{task.removesuffix('-v3')}-v0", split="ood")
    successes = [run_expert(env, seed=seed, max_steps=500) for seed in range(20)]
    assert np.mean(successes) >= 0.85
    env.close()


@pytest.mark.slow  # 242 resets, ~30 s
def test_a_range_task_draws_its_objects_again_where_the_distractors_do_not_fit() -> None:
    # Replayed from a fresh scene, the 242nd of these resets of box-close used to crowd the
    # near-path region (a SpawnError ended the whole sweep cell); the reset now draws the
    # objects again, so every reset succeeds.
    seeds = np.random.default_rng(0).integers(0, 2**31 - 1, size=1200)[800:1042]
    env = gymnasium.make(
        "TransMask/metaworld-box-close-v0",
        split="ood-target",
        distractors=4,
        distractor_placement="near-path",
    )
    try:
        for seed in seeds:
            obs, _ = env.reset(seed=int(seed))
            assert np.isfinite(obs).all()
    finally:
        env.close()


@pytest.mark.parametrize(
    ("task", "placement", "seed", "before"),
    [("box-close", "near-path", 0, 5), ("drawer-open", "near-target", 4, 3)],
)
def test_a_seed_gives_the_same_episode_whatever_ran_before(
    task: str, placement: str, seed: int, before: int
) -> None:
    # Meta-World's reset runs reset_model once on the previous episode's state; on these seeds
    # the lid or the drawer left by the previous episode used to move the distractors' draw.
    env = gymnasium.make(
        f"TransMask/metaworld-{task}-v0",
        split="ood-target",
        distractors=4,
        distractor_placement=placement,
    )
    try:
        fresh, _ = env.reset(seed=seed)
        env.reset(seed=before)
        for _ in range(40):
            env.step(np.array([0.0, 0.5, -1.0, 1.0], dtype=np.float32))
        again, _ = env.reset(seed=seed)
        np.testing.assert_array_equal(again, fresh)
    finally:
        env.close()
