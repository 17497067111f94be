"""Factor-wise OOD splits: each one-factor preset moves its factor and nothing else."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import transmask_gym  # noqa: F401  (registers the scenes)
from transmask_gym.scenes.metaworld.tasks import METAWORLD_PRESETS, WORKSPACE_CENTER
from transmask_gym.scenes.options import FACTOR_SPLITS, SplitPreset, resolve_scene_options
from transmask_gym.scenes.robosuite.presets import ROBOSUITE_PRESETS, SPAWN_CENTER

TABLES = ("wood", "marble")


@pytest.mark.parametrize("presets", [METAWORLD_PRESETS, ROBOSUITE_PRESETS])
def test_every_simulator_offers_every_factor_split(presets) -> None:
    assert tuple(presets) == FACTOR_SPLITS
    ident, ood = presets["id"], presets["ood"]
    # id and ood keep their single radius and table (what the first tranche's tests pin).
    assert (ident.radii, ood.radii) == ((0.1, 0.1), (0.2, 0.2))
    assert not ident.lookalike and not ood.lookalike
    expected = {
        "ood-texture": (ood.table, (0.1, 0.1), False),
        "ood-distractors": (ident.table, (0.1, 0.2), False),
        "ood-target": (ident.table, (0.2, 0.1), False),
        "ood-lookalike": (ident.table, (0.1, 0.1), True),
    }
    unseen = presets["ood-texture-unseen"]
    assert (unseen.radii, unseen.lookalike) == ((0.1, 0.1), False)
    assert {ident.table, ood.table}.isdisjoint(unseen.table)
    for split, (table, radii, lookalike) in expected.items():
        preset = presets[split]
        assert (preset.table, preset.radii, preset.lookalike) == (table, radii, lookalike), split


def test_keyword_overrides_spawn_radius_means_everything() -> None:
    presets = {
        "id": SplitPreset(table="wood", spawn_radius=0.1),
        "wide": SplitPreset(table="wood", spawn_radius=0.1, distractor_radius=0.2, lookalike=True),
    }
    options = resolve_scene_options(presets, TABLES, split="wide", spawn_radius=0.15)
    assert (options.target_radius, options.distractor_radius, options.spawn_radius) == (
        0.15,
        0.15,
        0.15,
    )
    options = resolve_scene_options(
        presets, TABLES, split="wide", spawn_radius=0.15, target_radius=0.12
    )
    assert (options.target_radius, options.distractor_radius) == (0.12, 0.15)
    options = resolve_scene_options(presets, TABLES, split="wide")
    assert (options.target_radius, options.distractor_radius, options.spawn_radius) == (
        0.1,
        0.2,
        0.2,
    )
    # lookalike=True forces look-alikes everywhere; False leaves it to the split.
    assert options.lookalike
    assert resolve_scene_options(presets, TABLES, split="id", lookalike=True).lookalike
    assert not resolve_scene_options(presets, TABLES, split="id").lookalike


@pytest.mark.parametrize("name", ["spawn_radius", "target_radius", "distractor_radius"])
def test_bad_radius_names_the_keyword(name: str) -> None:
    presets = {"id": SplitPreset(table="wood", spawn_radius=0.1)}
    with pytest.raises(ValueError, match=f"{name} must be a positive number"):
        resolve_scene_options(presets, TABLES, **{name: -0.1})


def _distances(points: np.ndarray, center) -> np.ndarray:
    return np.linalg.norm(np.asarray(points) - np.asarray(center), axis=-1)


@pytest.mark.parametrize(
    ("split", "target_max", "distractor_max"),
    [("ood-distractors", 0.1, 0.2), ("ood-target", 0.2, 0.1), ("ood-texture", 0.1, 0.1)],
)
def test_metaworld_regions_per_role(split: str, target_max: float, distractor_max: float) -> None:
    env = gymnasium.make("TransMask/metaworld-pick-place-v0", split=split, distractors=4)
    scene = env.unwrapped
    targets, distractors = [], []
    for seed in range(30):
        env.reset(seed=seed)
        placement = scene.placement
        targets += [placement.target_xy, placement.goal_xyz[:2]]
        distractors += list(placement.distractors_xy)
    env.close()
    target_d = _distances(targets, WORKSPACE_CENTER)
    distractor_d = _distances(distractors, WORKSPACE_CENTER)
    assert target_d.max() <= target_max + 1e-6 and distractor_d.max() <= distractor_max + 1e-6
    # The widened region is really used, the other one stays put.
    assert target_d.max() > 0.8 * target_max and distractor_d.max() > 0.8 * distractor_max


def test_metaworld_lookalike_split_changes_only_the_look() -> None:
    ident = gymnasium.make("TransMask/metaworld-push-v0", split="id", distractors=2)
    alike = gymnasium.make("TransMask/metaworld-push-v0", split="ood-lookalike", distractors=2)
    scene = alike.unwrapped
    assert scene.options.lookalike and not ident.unwrapped.options.lookalike
    assert scene.options.tables == ident.unwrapped.options.tables
    assert alike.observation_space == ident.observation_space  # a policy evaluates on both
    geoms = scene.object_geoms
    np.testing.assert_allclose(
        scene.model.geom_rgba[geoms["distractor_0"]], scene.model.geom_rgba[geoms["target"]]
    )
    ident.close()
    alike.close()


def test_robosuite_distractor_region_widens_alone() -> None:
    env = gymnasium.make("TransMask/robosuite-push-v0", split="ood-distractors", distractors=4)
    layout = env.unwrapped.state_layout
    targets, distractors = [], []
    for seed in range(30):
        obs, _ = env.reset(seed=seed)
        targets += [obs[layout.group(n).slice][:2] for n in ("target_pose", "goal")]
        distractors += [obs[layout.group(f"distractor_{i}").slice][:2] for i in range(4)]
    env.close()
    target_d, distractor_d = (
        _distances(targets, SPAWN_CENTER),
        _distances(distractors, SPAWN_CENTER),
    )
    assert target_d.max() <= 0.1 + 1e-3
    assert 0.16 < distractor_d.max() <= 0.2 + 1e-3


def test_robosuite_lookalike_split_builds_lookalike_boxes() -> None:
    env = gymnasium.make("TransMask/robosuite-lift-v0", split="ood-lookalike", distractors=2)
    inner = env.unwrapped
    assert inner.options.lookalike and inner.robosuite_env.lookalike
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    env.close()
