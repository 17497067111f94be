"""Tests of the robosuite scenes (real robosuite 1.5 / MuJoCo physics and rendering)."""

from __future__ import annotations

import os
import subprocess
import sys

import gymnasium
import numpy as np
import pytest

import transmask_gym
from transmask_gym.scenes.common import material_texture
from transmask_gym.scenes.robosuite.presets import ROBOSUITE_PRESETS, SPAWN_CENTER, TABLE_TEXTURES
from transmask_gym.scenes.robosuite.scene import RobosuiteScene
from transmask_gym.scenes.robosuite.tasks import TABLE_MATERIAL, table_texture_name
from transmask_gym.scenes.sampling import SpawnError

TASKS = ("Lift", "Stack", "Push")
IDS = {task: f"TransMask/robosuite-{task.lower()}-v0" for task in TASKS}


def make(task: str, **kwargs):
    return gymnasium.make(IDS[task], **kwargs)


@pytest.fixture(scope="module", params=TASKS)
def scene(request):
    env = make(request.param)
    yield env
    env.close()


def object_xy(env) -> np.ndarray:
    """xy of the target, each distractor and (Stack, Push) the goal, from the privileged state."""
    layout = env.unwrapped.state_layout
    obs = env.unwrapped._observation()
    names = ["target_pose"] + [n for n in layout.names if n.startswith("distractor_")]
    points = [obs[layout.group(n).slice][:2] for n in names]
    if env.unwrapped.task != "Lift":
        points.append(obs[layout.group("goal").slice][:2])
    return np.array(points)


# --- spaces and layout ------------------------------------------------------------------------
def test_observations_lie_in_the_space(scene):
    obs, info = scene.reset(seed=0)
    assert obs.dtype == np.float32 and scene.observation_space.contains(obs)
    assert info["table"] == "light-wood" and info["success"] is False
    for _ in range(5):
        obs, reward, _, _, info = scene.step(scene.action_space.sample())
        assert scene.observation_space.contains(obs)
        assert isinstance(reward, float) and isinstance(info["success"], bool)
    assert scene.action_space.shape == (7,) and scene.action_space.dtype == np.float32


def test_layout_covers_every_element_once(scene):
    layout = scene.unwrapped.state_layout
    assert layout.size == scene.observation_space.shape[0]
    assert layout.names == [
        "robot",
        "target_pose",
        *[f"distractor_{i}" for i in range(4)],
        "goal",
    ]
    counts = np.zeros(layout.size, dtype=int)
    for group in layout.groups:
        counts[group.slice] += 1
    assert np.all(counts == 1)
    relevant = {g.name: g.relevant for g in layout.groups}
    assert relevant["robot"] and relevant["target_pose"] and relevant["goal"]
    assert not any(relevant[f"distractor_{i}"] for i in range(4))


def test_native_mode_observations_lie_in_the_space():
    env = make("Lift", obs_mode="native", distractors=1)
    obs, _ = env.reset(seed=1)
    assert env.observation_space.contains(obs)
    assert env.unwrapped.state_layout.size == obs.shape[0]
    with pytest.raises(ValueError, match="privileged"):
        transmask_gym.make_expert(env)
    env.close()


# --- physics ----------------------------------------------------------------------------------
def test_distractors_are_physical():
    env = make("Lift", distractors=1)
    env.reset(seed=0)
    rs = env.unwrapped.robosuite_env
    sim = rs.sim
    target_joint, distractor_joint = rs.cube.joints[0], rs.distractor_objects[0].joints[0]
    sim.data.set_joint_qpos(target_joint, np.array([0.0, 0.0, 0.822, 1, 0, 0, 0]))
    sim.data.set_joint_qpos(distractor_joint, np.array([-0.065, 0.0, 0.821, 1, 0, 0, 0]))
    sim.data.set_joint_qvel(distractor_joint, np.array([1.5, 0, 0, 0, 0, 0]))
    sim.forward()
    target_start = sim.data.body_xpos[rs.cube_body_id].copy()
    gaps = []
    for _ in range(10):
        env.step(np.zeros(7, dtype=np.float32))
        gaps.append(
            sim.data.body_xpos[rs.cube_body_id][0]
            - sim.data.body_xpos[rs.distractor_body_ids[0]][0]
        )
    distractor = sim.data.body_xpos[rs.distractor_body_ids[0]]
    assert distractor[0] > -0.055  # it moved
    assert min(gaps) > 0.025  # never passed into the target (half sizes 0.02 + ~0.021) ...
    assert gaps[-1] > 0.039  # ... and the soft contact let go of any overlap
    assert sim.data.body_xpos[rs.cube_body_id][0] > target_start[0] + 0.005  # and pushed it
    env.close()


# --- OOD texture tests ------------------------------------------------------------------------
@pytest.mark.parametrize("task", TASKS)
def test_texture_changes_table_pixels_not_state(task):
    frames, states, masks = [], [], []
    for table in ("light-wood", "ceramic"):
        env = make(task, table=table, render_mode="rgb_array", width=96, height=96)
        obs, info = env.reset(seed=3)
        assert info["table"] == table
        frames.append(env.render().astype(np.int32))
        states.append(obs)
        table_geom = env.unwrapped.robosuite_env.sim.model.geom_name2id("table_visual")
        masks.append(env.unwrapped.render_segmentation() == table_geom)
        env.close()
    np.testing.assert_array_equal(states[0], states[1])
    np.testing.assert_array_equal(masks[0], masks[1])
    table = masks[0]
    assert table.mean() > 0.2  # the agent view sees the table
    difference = np.abs(frames[0] - frames[1]).mean(axis=-1)
    assert difference[table].mean() > 40.0  # of 255: the table looks different
    assert difference[~table].mean() < difference[table].mean() / 4  # and the rest much less so


def test_texture_switches_per_reset_and_is_recorded():
    tables = ("light-wood", "dark-wood", "ceramic")
    env = make("Lift", table=tables, distractors=0, render_mode="rgb_array", width=64, height=64)
    rs = env.unwrapped.robosuite_env
    table_geom = rs.sim.model.geom_name2id("table_visual")
    seen, colours = set(), {}
    for seed in range(12):
        _, info = env.reset(seed=seed)
        assert material_texture(rs.sim.model._model, TABLE_MATERIAL) == table_texture_name(
            info["table"]
        )
        _, _, _, _, step_info = env.step(np.zeros(7, dtype=np.float32))
        assert step_info["table"] == info["table"]
        seen.add(info["table"])
        if info["table"] not in colours:
            mask = env.unwrapped.render_segmentation() == table_geom
            colours[info["table"]] = env.render()[mask].mean(axis=0)
    assert seen == set(tables)
    env.unwrapped.set_table("dark-wood")  # within an episode, until the next reset
    assert env.step(np.zeros(7, dtype=np.float32))[4]["table"] == "dark-wood"
    with pytest.raises(ValueError, match="not declared"):
        env.unwrapped.set_table("gray-felt")
    assert (
        min(np.abs(colours[a] - colours[b]).sum() for a in tables for b in tables if a < b) > 20
    )  # the renderer shows each switched texture
    env.close()


def test_texture_survives_hard_reset():
    env = RobosuiteScene("Lift", distractors=1, table=("dark-wood", "ceramic"), hard_reset=True)
    for seed in range(3):
        obs, info = env.reset(seed=seed)
        model = env.robosuite_env.sim.model._model
        assert material_texture(model, TABLE_MATERIAL) == table_texture_name(info["table"])
        assert env.observation_space.contains(obs)
        env.step(np.zeros(7, dtype=np.float32))
    env.close()


# --- spawn regions ----------------------------------------------------------------------------
@pytest.mark.parametrize("task", ["Lift", "Push"])
def test_spawn_radii_hold(task):
    radii = {}
    for split in ("id", "ood"):
        env = make(task, split=split)
        distances = []
        for seed in range(40):
            env.reset(seed=seed)
            distances.append(np.linalg.norm(object_xy(env) - np.array(SPAWN_CENTER), axis=1))
        env.close()
        radii[split] = np.concatenate(distances)
    assert radii["id"].max() <= ROBOSUITE_PRESETS["id"].spawn_radius + 1e-3
    assert radii["ood"].max() <= ROBOSUITE_PRESETS["ood"].spawn_radius + 1e-3
    assert (
        radii["ood"].max() > ROBOSUITE_PRESETS["id"].spawn_radius + 0.03
    )  # the wider disc is used


def test_objects_do_not_overlap():
    env = make("Stack", distractors=4)
    for seed in range(20):
        env.reset(seed=seed)
        points = object_xy(env)
        gaps = np.linalg.norm(points[:, None] - points[None], axis=-1)[
            np.triu_indices(len(points), 1)
        ]
        assert gaps.min() > 0.055 + 0.015  # two footprints (0.028 m) and the clearance
    env.close()


def _yaw_degrees(quat_wxyz: np.ndarray) -> float:
    w, x, y, z = (float(v) for v in quat_wxyz)
    return float(np.degrees(np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))))


def test_task_cubes_spawn_within_a_quarter_turn_distractors_anywhere():
    env = make("Stack", distractors=4)
    layout = env.unwrapped.state_layout
    cube_yaws, distractor_yaws = [], []
    for seed in range(20):
        obs, _ = env.reset(seed=seed)
        cube_yaws.append(_yaw_degrees(obs[layout.group("target_pose").slice][3:7]))
        for group in layout.groups:
            if group.name.startswith("distractor_"):
                distractor_yaws.append(_yaw_degrees(obs[group.slice][3:7]))
    env.close()
    assert max(abs(yaw) for yaw in cube_yaws) <= 45.0 + 1.0  # settling may turn it a little
    assert max(abs(yaw) for yaw in distractor_yaws) > 90.0  # the full circle (80 draws)


def test_a_small_gripper_command_holds_the_fingers():
    fingers = {}
    for command in (0.0, 0.3, -0.3, 0.6):
        env = make("Lift", distractors=0)
        obs, _ = env.reset(seed=3)
        for _ in range(4):
            obs, *_ = env.step(np.array([0, 0, 0, 0, 0, 0, command], dtype=np.float32))
        fingers[command] = obs[env.unwrapped.state_layout.group("robot").slice][7:9]
        env.close()
    np.testing.assert_array_equal(fingers[0.3], fingers[0.0])
    np.testing.assert_array_equal(fingers[-0.3], fingers[0.0])
    assert np.abs(fingers[0.6] - fingers[0.0]).max() > 1e-3  # above the band it moves them


# --- episode end ------------------------------------------------------------------------------
def test_horizon_truncates_not_terminates():
    env = make("Lift", distractors=0, max_episode_steps=6)
    env.reset(seed=0)
    flags = [env.step(np.zeros(7, dtype=np.float32))[2:4] for _ in range(6)]
    assert flags == [(False, False)] * 5 + [(False, True)]
    env.close()
    scene = RobosuiteScene("Push", distractors=0, max_episode_steps=4)
    scene.reset(seed=0)
    flags = [scene.step(np.zeros(7, dtype=np.float32))[2:4] for _ in range(4)]
    assert flags[-1] == (False, True) and all(f == (False, False) for f in flags[:-1])
    with pytest.raises(RuntimeError, match="reset"):
        scene.step(np.zeros(7, dtype=np.float32))
    scene.close()


def test_registered_horizons():
    specs = {task: gymnasium.spec(IDS[task]).max_episode_steps for task in TASKS}
    assert specs == {"Lift": 200, "Stack": 300, "Push": 300}
    env = make("Stack", distractors=0)
    assert env.spec.max_episode_steps == 300 and env.unwrapped.max_episode_steps is None
    env.close()


@pytest.mark.slow
def test_the_registered_horizon_truncates_the_300th_step():
    """The whole registered episode (300 steps); the default run checks a 6-step one above."""
    env = make("Stack", distractors=0)
    env.reset(seed=0)
    truncated = [env.step(np.zeros(7, dtype=np.float32))[3] for _ in range(300)]
    assert truncated.index(True) == 299
    env.close()


# --- checkers ---------------------------------------------------------------------------------
@pytest.mark.parametrize("task", TASKS)
def test_check_env_passes(task):
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = RobosuiteScene(task, distractors=2)
    check_env(env, skip_render_check=True)
    sb3_check_env(env, warn=True)
    env.close()


# --- determinism ------------------------------------------------------------------------------
def rollout(env, seed: int, steps: int = 8) -> np.ndarray:
    expert = transmask_gym.make_expert(env)
    obs, _ = env.reset(seed=seed)
    expert.reset()
    trace = [obs]
    for _ in range(steps):
        obs = env.step(expert(obs))[0]
        trace.append(obs)
    return np.array(trace)


@pytest.mark.parametrize("task", TASKS)
def test_same_seed_same_episode(task):
    first = make(task, table=("light-wood", "ceramic"))
    second = make(task, table=("light-wood", "ceramic"))
    np.testing.assert_array_equal(rollout(first, 7), rollout(second, 7))
    np.testing.assert_array_equal(rollout(first, 7), rollout(first, 7))  # re-seeding one env
    tables = [first.reset(seed=s)[1]["table"] for s in range(6)]
    assert tables == [second.reset(seed=s)[1]["table"] for s in range(6)]
    assert not np.allclose(first.reset(seed=1)[0], first.reset(seed=2)[0])
    first.close()
    second.close()


# --- bad input --------------------------------------------------------------------------------
def test_bad_input_errors():
    with pytest.raises(ValueError, match=r"known tasks: \['Lift', 'Stack', 'Push'\]"):
        RobosuiteScene("PickPlace")
    with pytest.raises(ValueError, match=r"known textures: .*light-wood"):
        RobosuiteScene("Lift", table="marble")
    with pytest.raises(ValueError, match="use 0 to 8 distractors"):
        RobosuiteScene("Lift", distractors=9)
    with pytest.raises(ValueError, match="Unknown split"):
        RobosuiteScene("Lift", split="test")
    with pytest.raises(ValueError, match="render_mode"):
        RobosuiteScene("Lift", render_mode="human")
    with pytest.raises(SpawnError, match=r"too small .* larger spawn_radius"):
        RobosuiteScene("Stack", distractors=8, spawn_radius=0.05)
    with pytest.raises(ValueError, match="known cameras"):
        RobosuiteScene("Lift", distractors=0, render_mode="rgb_array", camera="nocam")
    env = RobosuiteScene("Lift", distractors=0)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(7, dtype=np.float32))
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3, dtype=np.float32))
    env.close()


def test_table_names_are_robosuite_texture_files():
    import robosuite

    folder = os.path.join(os.path.dirname(robosuite.__file__), "models", "assets", "textures")
    assert len(TABLE_TEXTURES) >= 3
    for name in TABLE_TEXTURES:
        assert os.path.isfile(os.path.join(folder, f"{name}.png"))
    assert ROBOSUITE_PRESETS["id"].table != ROBOSUITE_PRESETS["ood"].table


# --- look -------------------------------------------------------------------------------------
def test_distractor_looks():
    env = RobosuiteScene("Lift", distractors=4)
    model = env.robosuite_env.sim.model
    rgba = [tuple(model.geom_rgba[model.geom_name2id(f"distractor{i}_g0_vis")]) for i in range(4)]
    assert len(set(rgba)) == 4 and all(c[0] < 0.99 or c[1] > 0.3 for c in rgba)  # none red
    env.close()
    env = RobosuiteScene("Lift", distractors=2, lookalike=True)
    model = env.robosuite_env.sim.model
    target = model.geom_name2id("cube_g0_vis")
    for i in range(2):
        geom = model.geom_name2id(f"distractor{i}_g0_vis")
        np.testing.assert_allclose(model.geom_size[geom], model.geom_size[target])
        np.testing.assert_allclose(model.geom_rgba[geom], model.geom_rgba[target])
        texture_ids = [model.mat_texid[model.geom_matid[g]][1] for g in (target, geom)]
        assert min(texture_ids) >= 0
        pixels = [
            model.tex_data[model.tex_adr[t] : model.tex_adr[t] + model.tex_width[t] * 3 * 8]
            for t in texture_ids
        ]
        np.testing.assert_array_equal(pixels[0], pixels[1])  # the same red-wood texture
    env.close()


# --- rendering --------------------------------------------------------------------------------
def test_render_is_right_side_up():
    import mujoco

    env = RobosuiteScene("Lift", distractors=2, render_mode="rgb_array", width=80, height=64)
    env.reset(seed=0)
    image = env.render().astype(np.int32)
    assert image.shape == (64, 80, 3)
    rs = env.robosuite_env
    with mujoco.Renderer(rs.sim.model._model, height=64, width=80) as renderer:  # upright
        renderer.update_scene(rs.sim.data._data, camera="agentview")
        reference = renderer.render().astype(np.int32)
    same, flipped = np.abs(image - reference).mean(), np.abs(image[::-1] - reference).mean()
    assert same < flipped / 3, (same, flipped)
    env.close()


RENDER_SCRIPT = """
import sys
import numpy as np, transmask_gym
from transmask_gym.scenes.robosuite.scene import RobosuiteScene
env = RobosuiteScene("Lift", distractors=0, render_mode="rgb_array", width=48, height=48)
env.reset(seed=0)
np.save(sys.argv[1], env.render())
env.close()
"""


@pytest.mark.slow
def test_render_matches_across_gl_backends(tmp_path):
    """The image rendered here (OSMesa on CPU) equals the one rendered through EGL."""
    env = RobosuiteScene("Lift", distractors=0, render_mode="rgb_array", width=48, height=48)
    env.reset(seed=0)
    here = env.render().astype(np.int32)
    env.close()
    path = tmp_path / "egl.npy"
    result = subprocess.run(
        [sys.executable, "-c", RENDER_SCRIPT, str(path)],
        env={**os.environ, "MUJOCO_GL": "egl", "PYOPENGL_PLATFORM": "egl"},
        capture_output=True,
        text=True,
        timeout=300,
    )
    if result.returncode != 0 and "EGL" in result.stderr:
        pytest.skip(f"No EGL here: {result.stderr.strip().splitlines()[-1]}")
    assert result.returncode == 0, result.stderr
    assert np.abs(np.load(path).astype(np.int32) - here).mean() < 3.0


# --- experts ----------------------------------------------------------------------------------
def expert_successes(task: str, split: str, seeds) -> list[bool]:
    env = make(task, split=split)
    expert = transmask_gym.make_expert(env)
    results = []
    for seed in seeds:
        obs, _ = env.reset(seed=seed)
        expert.reset()
        success = False
        while True:
            action = expert(obs)
            assert env.action_space.contains(action)
            obs, _, terminated, truncated, info = env.step(action)
            success = success or info["success"]
            if success or terminated or truncated:
                break
        results.append(success)
    env.close()
    return results


@pytest.mark.parametrize("task", TASKS)
def test_expert_succeeds(task):
    assert all(expert_successes(task, "id", [100]))


@pytest.mark.slow
@pytest.mark.parametrize("task", TASKS)
@pytest.mark.parametrize("split", ["id", "ood"])
def test_expert_success_rate(task, split):
    # The Push expert's own ID rate is ~0.85 (seeds 200-239: 35/40 with the cubes' yaw within a
    # quarter turn). Ten episodes cannot tell that from 0.8 (seeds 200-209 give 7/10; 7 or fewer of
    # 10 has probability 0.18 at p = 0.85), so Push is judged on 40.
    seeds = range(200, 240) if task == "Push" else range(200, 210)
    successes = expert_successes(task, split, seeds)
    floor = {"id": 0.8 if task == "Push" else 0.9, "ood": 0.7}[split]
    assert np.mean(successes) >= floor


def test_expert_ignores_distractors():
    env = make("Push")
    expert = transmask_gym.make_expert(env)
    obs, _ = env.reset(seed=5)
    layout = env.unwrapped.state_layout
    moved = obs.copy()
    for group in layout.groups:
        if not group.relevant:
            moved[group.slice] += 0.3
    np.testing.assert_array_equal(expert(obs), expert(moved))
    np.testing.assert_array_equal(expert(np.stack([obs, moved])), np.stack([expert(obs)] * 2))
    env.close()


def test_end_effector_quaternion_never_flips_sign_in_an_expert_episode():
    """q and -q are one rotation; the state must not jump between them as the gripper turns."""
    env = make("Lift", distractors=0)
    expert = transmask_gym.make_expert(env)
    jumps = []
    for seed in range(3):
        obs, _ = env.reset(seed=seed)
        expert.reset()
        previous = obs[3:7]
        for _ in range(60):
            obs, _, terminated, truncated, _ = env.step(expert(obs))
            jumps.append(float(np.abs(obs[3:7] - previous).max()))
            previous = obs[3:7]
            if terminated or truncated:
                break
    env.close()
    assert max(jumps) < 0.2, max(jumps)
