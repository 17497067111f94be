"""Camera images stored with visual demonstrations (real OSMesa renders, 32x32)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

import transmask_gym
from transmask_gym.data import (
    CollectConfig,
    DemoFileError,
    DemoImagesMissingError,
    cache_key,
    load_demo_images,
    load_demoset,
    load_or_collect,
)
from transmask_gym.observations import find_visual_wrapper
from transmask_gym.observations.features import get_encoder

MW = "TransMask/metaworld-pick-place-v0"
SIZE = 32
DIM = 8


def config_for(tmp: Path, mode: str, **changes: Any) -> CollectConfig:
    kwargs: dict[str, Any] = {"image_size": SIZE, "max_episode_steps": 80}
    if mode == "visual":
        kwargs |= {"image_weights": "random", "image_dim": DIM}
    options: dict[str, Any] = {
        "scene": MW,
        "n_demos": 1,
        "seed": 0,
        "distractors": 1,
        "obs_mode": mode,
        "scene_kwargs": kwargs,
        "cache_dir": str(tmp),
        "progress": False,
        "store_images": True,
    }
    return CollectConfig(**(options | changes))


def test_visual_images_round_trip_the_cache_aligned_with_the_features(tmp_path: Path) -> None:
    config = config_for(tmp_path, "visual")
    demos, hit = load_or_collect(config)
    assert not hit
    images = load_demo_images(demos)
    assert images.roles == ("env", "ego") and images.cameras["ego"] == "transmask_wrist"
    trajectory = demos.trajectories[0]
    episode = images.episode(0)
    assert episode["env"].shape == (len(trajectory) + 1, SIZE, SIZE, 3)
    assert episode["env"].dtype == np.uint8 and episode["env"].std() > 1.0
    # Frame t is what the stored features of observation t were computed from.
    encoder = get_encoder("random", DIM, 0)
    for t in (0, len(trajectory) // 2, len(trajectory)):
        features = encoder(np.stack([episode["env"][t], episode["ego"][t]])).ravel()
        np.testing.assert_allclose(trajectory.obs[t, : 2 * DIM], features, rtol=1e-5, atol=1e-5)
    stacked = images.stacked("ego")
    assert stacked.shape == (demos.n_transitions, SIZE, SIZE, 3)
    np.testing.assert_array_equal(stacked, episode["ego"][:-1])
    assert images.stacked("env", final=True).shape[0] == len(trajectory) + 1
    entry = demos.manifest["images"]
    assert entry["raw_bytes"] == (len(trajectory) + 1) * 2 * SIZE * SIZE * 3
    assert entry["file"]["bytes"] < entry["raw_bytes"]

    again, hit = load_or_collect(config)
    assert hit
    cached = load_demo_images(again)
    np.testing.assert_array_equal(cached.episode(0)["env"], episode["env"])
    np.testing.assert_array_equal(load_demo_images(again.path).frames(0), images.frames(0))
    # A set without images is another cache entry, and says how to get them.
    plain = config_for(tmp_path, "visual", store_images=False)
    assert cache_key(plain) != cache_key(config)
    with pytest.raises(DemoImagesMissingError, match="store_images=True"):
        load_demo_images(load_or_collect(plain)[0])

    # A damaged archive is refused, never read.
    archive = images.path
    data = bytearray(archive.read_bytes())
    data[len(data) // 2] ^= 0xFF
    archive.write_bytes(bytes(data))
    with pytest.raises(DemoFileError, match="sha256"):
        load_demo_images(load_demoset(again.path))


def test_boxes_images_are_the_scene_seen_at_each_step(tmp_path: Path) -> None:
    demos, _ = load_or_collect(config_for(tmp_path, "boxes"))
    frames = load_demo_images(demos).frames(0)
    env = transmask_gym.make_scene(
        MW, obs_mode="boxes", distractors=1, image_size=SIZE, max_episode_steps=80
    )
    try:
        env.reset(seed=demos.seeds[0])
        wrapper = find_visual_wrapper(env)
        assert wrapper is not None
        np.testing.assert_array_equal(wrapper.camera_images(), frames[0])
        env.step(demos.trajectories[0].acts[0])
        np.testing.assert_array_equal(wrapper.camera_images(), frames[1])
    finally:
        env.close()


def test_images_need_a_visual_mode() -> None:
    with pytest.raises(ValueError, match="store_images=True needs cameras"):
        CollectConfig(scene=MW, obs_mode="privileged", store_images=True)
    from transmask_gym.training.experiment import ExperimentConfig

    # One sweep setting serves a whole states axis: privileged cells store no images.
    privileged = ExperimentConfig(scene=MW, store_images=True).collect_config()
    assert not privileged.store_images
    visual = ExperimentConfig(scene=MW, obs_mode="boxes", store_images=True).collect_config()
    assert visual.store_images
