"""Domain randomisation: distractor count and colours, lights and textures per reset, by seed."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import transmask_gym  # noqa: F401  (registers the scenes)
from transmask_gym.scenes.metaworld.randomize import parked_xy
from transmask_gym.scenes.metaworld.scene import MetaWorldScene
from transmask_gym.scenes.randomization import resolve_randomization

pytestmark = pytest.mark.filterwarnings("ignore:Constant\\(s\\) may be too high")

KEYWORDS = {
    "distractors": 4,
    "distractor_range": (0, 4),
    "distractor_colors": True,
    "light_intensity": (0.3, 1.5),
    "light_direction": 30.0,
    "table": ("wood", "marble", "granite", "darkwood"),
}


def _episode_facts(env: MetaWorldScene, seed: int) -> tuple[np.ndarray, dict, np.ndarray]:
    obs, info = env.reset(seed=seed)
    model = env.model
    return obs, info, np.concatenate([model.geom_rgba.ravel(), model.light_diffuse.ravel()])


@pytest.fixture(scope="module")
def scene() -> MetaWorldScene:
    env = MetaWorldScene("reach-v3", render_mode="rgb_array", width=64, height=64, **KEYWORDS)
    yield env
    env.close()


def test_randomisation_changes_per_reset_and_is_reproducible_by_seed(
    scene: MetaWorldScene,
) -> None:
    draws = [_episode_facts(scene, seed) for seed in range(8)]
    infos = [info for _, info, _ in draws]
    assert len({info["table"] for info in infos}) > 1
    assert len({info["randomization"]["distractors"] for info in infos}) > 1
    assert len({info["randomization"]["light_scale"] for info in infos}) == len(infos)
    assert len({str(info["randomization"]["distractor_rgba"]) for info in infos}) == len(infos)
    assert len({tuple(info["randomization"]["light_tilt_deg"]) for info in infos}) == len(infos)
    again = MetaWorldScene("reach-v3", **KEYWORDS)
    for seed in (3, 5):
        first_obs, first_info, first_model = draws[seed]
        obs, info, model = _episode_facts(again, seed)
        np.testing.assert_array_equal(obs, first_obs)
        assert info == first_info
        np.testing.assert_array_equal(model, first_model)
    again.close()


def test_parked_distractors_keep_the_state_size_hidden_and_still(scene: MetaWorldScene) -> None:
    layout = scene.state_layout
    for seed in range(6):
        obs, info = scene.reset(seed=seed)
        assert obs.shape == scene.observation_space.shape == (14 + 7 * 4,)
        active = info["randomization"]["active"]
        segmentation = scene.render_segmentation()
        geoms = scene.object_geoms
        for index in range(4):
            pose = obs[layout.group(f"distractor_{index}").slice]
            if index in active:
                assert np.linalg.norm(pose[:2] - np.array([0.0, 0.7])) <= 0.11
                continue
            np.testing.assert_allclose(pose[:2], parked_xy(index), atol=1e-3)
            assert not np.isin(segmentation[..., 0], geoms[f"distractor_{index}"]).any()
        start = obs.copy()
        for _ in range(30):
            obs, *_ = scene.step(scene.action_space.sample())
        for index in set(range(4)) - set(active):
            moved = (
                obs[layout.group(f"distractor_{index}").slice][:3]
                - start[layout.group(f"distractor_{index}").slice][:3]
            )
            assert np.abs(moved).max() < 1e-3


def test_a_hidden_distractor_draws_no_pixels_where_a_visible_one_does() -> None:
    env = MetaWorldScene("reach-v3", distractors=1, width=64, height=64)
    env.reset(seed=0)
    geoms = env.object_geoms["distractor_0"]
    assert np.isin(env.render_segmentation()[..., 0], geoms).any()
    env.model.geom_rgba[geoms, 3] = 0.0
    assert not np.isin(env.render_segmentation()[..., 0], geoms).any()
    env.close()


@pytest.mark.parametrize("scene", ["TransMask/metaworld-reach-v0", "TransMask/robosuite-lift-v0"])
def test_without_randomisation_episodes_are_unchanged(scene: str) -> None:
    plain = gymnasium.make(scene, distractors=2)
    obs, info = plain.reset(seed=4)
    assert "randomization" not in info
    ranged = gymnasium.make(scene, distractors=2, distractor_range=(2, 2))
    ranged_obs, ranged_info = ranged.reset(seed=4)
    assert ranged_info["randomization"]["active"] == [0, 1]
    np.testing.assert_array_equal(obs, ranged_obs)
    plain.close()
    ranged.close()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"distractor_range": (3, 2)}, "is empty"),
        ({"distractor_range": (0, 5)}, "is empty"),
        ({"distractor_range": (1,)}, "pair"),
        ({"distractor_range": (0.5, 2)}, "whole numbers"),
        ({"light_intensity": (1.5, 0.5)}, "empty or negative"),
        ({"light_intensity": (-1.0, 0.5)}, "empty or negative"),
        ({"light_direction": 120.0}, r"\[0, 90\]"),
        ({"distractor_colors": True, "lookalike": True}, "look-alike"),
    ],
)
def test_bad_randomisation_gets_a_clear_error(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        resolve_randomization(4, **kwargs)


# --- robosuite ---------------------------------------------------------------------------------

ROBOSUITE_KEYWORDS = {**KEYWORDS, "table": ("light-wood", "ceramic", "dark-wood")}


def _robosuite(**overrides: object):
    from transmask_gym.scenes.robosuite.scene import RobosuiteScene

    return RobosuiteScene("Lift", **{**ROBOSUITE_KEYWORDS, **overrides})  # type: ignore[arg-type]


def _robosuite_facts(env, seed: int) -> tuple[np.ndarray, dict, np.ndarray]:
    obs, info = env.reset(seed=seed)
    model = env.model
    return obs, info, np.concatenate([model.geom_rgba.ravel(), model.light_dir.ravel()])


def test_robosuite_randomisation_changes_per_reset_and_is_reproducible_by_seed() -> None:
    env = _robosuite()
    draws = [_robosuite_facts(env, seed) for seed in range(8)]
    infos = [info for _, info, _ in draws]
    assert len({info["table"] for info in infos}) > 1
    assert len({info["randomization"]["distractors"] for info in infos}) > 1
    assert len({info["randomization"]["light_scale"] for info in infos}) == len(infos)
    assert len({str(info["randomization"]["distractor_rgba"]) for info in infos}) == len(infos)
    assert len({tuple(info["randomization"]["light_tilt_deg"]) for info in infos}) == len(infos)
    # The draw is in the live model: the lights scaled from the model's own (never compounded).
    light = env.model.light_diffuse[0] / infos[-1]["randomization"]["light_scale"]
    env.reset(seed=0)
    np.testing.assert_allclose(
        env.model.light_diffuse[0] / infos[0]["randomization"]["light_scale"], light
    )
    again = _robosuite()
    for seed in (3, 5):
        first_obs, first_info, first_model = draws[seed]
        obs, info, model = _robosuite_facts(again, seed)
        np.testing.assert_array_equal(obs, first_obs)
        assert info == first_info
        np.testing.assert_array_equal(model, first_model)
    env.close()
    again.close()


def test_robosuite_parked_distractors_are_hidden_still_and_out_of_reach() -> None:
    from transmask_gym.scenes.robosuite.randomize import parked_xyz

    env = _robosuite(render_mode="rgb_array", width=64, height=64)
    objects = {o.name: o for o in env.visual_objects()}  # before any slot is hidden
    layout = env.state_layout
    seen_parked = 0
    for seed in range(5):
        obs, info = env.reset(seed=seed)
        active = info["randomization"]["active"]
        assert obs.shape == env.observation_space.shape == (9 + 7 + 7 * 4 + 3,)
        segmentation = env.render_segmentation()
        start = obs.copy()
        for _ in range(25):
            obs, *_ = env.step(env.action_space.sample())
        for index in range(4):
            group = layout.group(f"distractor_{index}").slice
            visible = np.isin(segmentation, objects[f"distractor_{index}"].geoms).any()
            if index in active:
                assert abs(start[group][2] - 0.82) < 0.01  # on the table
                continue
            seen_parked += 1
            np.testing.assert_allclose(start[group][:3], parked_xyz(index, 0.02), atol=1e-3)
            assert not visible
            assert np.abs(obs[group][:3] - start[group][:3]).max() < 1e-3
    assert seen_parked > 0
    env.close()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"distractor_range": (3, 5)}, "is empty"),
        ({"light_intensity": (1.5, 0.5)}, "empty or negative"),
        ({"light_direction": -1.0}, r"\[0, 90\]"),
    ],
)
def test_robosuite_bad_randomisation_gets_a_clear_error(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        gymnasium.make("TransMask/robosuite-lift-v0", distractors=4, **kwargs)
