"""robosuite injection: distractors and textures on any single-arm env (reset, step, layout)."""

from __future__ import annotations

import numpy as np
import pytest

from transmask_gym.scenes.robosuite.injection import InjectedRobosuiteScene
from transmask_gym.scenes.robosuite.presets import CUBE_HALF_SIZE

FOOTPRINT = CUBE_HALF_SIZE * np.sqrt(2.0)
# robosuite builds a model in 3-10 s each on these machines: one env in the default suite.
ENVS = [
    "NutAssembly",
    pytest.param("Stack", marks=pytest.mark.slow),
    pytest.param("PickPlace", marks=pytest.mark.slow),
    pytest.param("Door", marks=pytest.mark.slow),
    pytest.param("Lift", marks=pytest.mark.slow),
]


@pytest.mark.parametrize("env_name", ENVS)
def test_injected_env_resets_steps_and_has_a_layout(env_name: str) -> None:
    env = InjectedRobosuiteScene(env_name, distractors=3, split="ood")
    layout = env.state_layout
    obs, info = env.reset(seed=0)
    assert obs.shape == (layout.size,) == env.observation_space.shape
    assert obs.dtype == np.float32 and np.all(np.isfinite(obs))
    covered = np.zeros(layout.size, dtype=int)
    for group in layout.groups:
        covered[group.slice] += 1
    assert np.all(covered == 1)
    relevant = [group.name for group in layout.groups if group.relevant]
    assert relevant[0] == "robot" and len(relevant) > 1  # the env's object observables
    irrelevant = [group.name for group in layout.groups if not group.relevant]
    assert irrelevant == [f"distractor_{i}" for i in range(3)]
    start = env.distractor_positions()
    assert not env.keepout.blocks(start[:, :2], pad=FOOTPRINT).any()
    assert info["table"] == "ceramic" and info["success"] is False
    for _ in range(5):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert obs.shape == (layout.size,) and np.isfinite(reward)
        assert not terminated and not truncated
    # The distractors rest on the surface: they barely move while the arm is away.
    assert np.abs(env.distractor_positions() - start).max() < 0.01
    same, _ = env.reset(seed=0)
    np.testing.assert_array_equal(same, env.reset(seed=0)[0])
    env.close()


def test_texture_swap_leaves_the_state_and_bad_input_is_refused() -> None:
    env = InjectedRobosuiteScene("NutAssembly", distractors=2, table=("light-wood", "ceramic"))
    first, _ = env.reset(seed=1)
    env.set_table("ceramic" if env.robosuite_env.table == "light-wood" else "light-wood")
    np.testing.assert_array_equal(first, env._observation(env.robosuite_env._get_observations()))
    with pytest.raises(ValueError, match="not declared"):
        env.set_table("metal")
    env.close()
    with pytest.raises(ValueError, match="registered envs"):
        InjectedRobosuiteScene("NoSuchEnv")
    with pytest.raises(ValueError, match="Look-alike"):
        InjectedRobosuiteScene("NutAssembly", split="ood-lookalike")


def test_injected_panda_holds_its_fingers_below_the_gripper_band() -> None:
    fingers = {}
    for command in (0.0, 0.3, 0.6):
        env = InjectedRobosuiteScene("Lift", distractors=0)
        assert env.holds_gripper
        obs, _ = env.reset(seed=3)
        for _ in range(4):
            obs, *_ = env.step(np.array([0, 0, 0, 0, 0, 0, command], dtype=np.float32))
        fingers[command] = obs[env.state_layout.group("robot").slice][7:9]
        env.close()
    np.testing.assert_array_equal(fingers[0.3], fingers[0.0])
    assert np.abs(fingers[0.6] - fingers[0.0]).max() > 1e-3  # above the band it moves them
