"""The visual state on real scenes (OSMesa rendering on CPU, small images)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium
import mujoco
import numpy as np
import pytest
import torch

import transmask_gym
from transmask_gym.data import CollectConfig, cache_key, load_demoset, load_or_collect
from transmask_gym.observations import (
    BOX_SIZE,
    CameraRoles,
    ImageEncoder,
    VisualObject,
    VisualObservation,
    box_iou,
    find_visual_wrapper,
)
from transmask_gym.observations.features import imagenet_weights_file

MW = "TransMask/metaworld-pick-place-v0"
RS = "TransMask/robosuite-lift-v0"
SIZE = 64


def make(scene: str, obs_mode: str, **kwargs: Any) -> gymnasium.Env:
    kwargs.setdefault("distractors", 2)
    if obs_mode == "visual":
        kwargs.setdefault("image_weights", "random")
    return transmask_gym.make_scene(scene, obs_mode=obs_mode, image_size=SIZE, **kwargs)


def boxes_of(env: gymnasium.Env, name: str) -> np.ndarray:
    """``(2, 5)``: the env and ego camera boxes of object ``name`` now."""
    wrapper = find_visual_wrapper(env)
    assert wrapper is not None
    index = [o.name for o in wrapper.objects].index(name)
    return wrapper.boxes()[:, index]


def move_body(env: gymnasium.Env, body_name: str, delta: np.ndarray) -> None:
    scene: Any = env.unwrapped
    model, data = scene.model, scene.data
    body = model.body(body_name).id
    qpos = model.jnt_qposadr[model.body_jntadr[body]]
    data.qpos[qpos : qpos + 3] += delta
    mujoco.mj_forward(model, data)


def camera_right(env: gymnasium.Env, camera: str) -> np.ndarray:
    """The camera's image-right direction, flattened onto the table plane (unit)."""
    scene: Any = env.unwrapped
    right = scene.data.cam_xmat[scene.model.camera(camera).id].reshape(3, 3)[:, 0].copy()
    right[2] = 0.0
    return right / np.linalg.norm(right)


@pytest.mark.parametrize(("scene", "block"), [(MW, "distractor_0"), (RS, "distractor0_main")])
def test_a_moved_block_moves_its_box_the_right_way_in_both_cameras(scene: str, block: str) -> None:
    env = make(scene, "boxes")
    try:
        env.reset(seed=0)
        wrapper = find_visual_wrapper(env)
        assert wrapper is not None
        before = boxes_of(env, "distractor_0")
        others = boxes_of(env, "target")
        assert before[:, 4].tolist() == [1.0, 1.0], "the block should be seen by both cameras"
        for slot, (_, camera) in enumerate(wrapper.cameras.items()):
            start = boxes_of(env, "distractor_0")[slot]
            move_body(env, block, 0.03 * camera_right(env, camera))
            after = boxes_of(env, "distractor_0")[slot]
            shift = (after[0] + after[2]) / 2 - (start[0] + start[2]) / 2
            assert shift > 0.01, f"{camera}: box centre moved by {shift:+.3f}, expected right"
            assert abs((after[1] + after[3]) / 2 - (start[1] + start[3]) / 2) < shift
        np.testing.assert_array_equal(boxes_of(env, "target"), others)
    finally:
        env.close()


def test_a_table_texture_swap_changes_image_features_but_not_boxes_or_robot() -> None:
    env = make(MW, "visual", table=("wood", "marble"))
    try:
        layout = env.get_wrapper_attr("state_layout")
        wood, _ = env.reset(seed=3, options={"table": "wood"})
        marble, info = env.reset(seed=3, options={"table": "marble"})
        assert info["table"] == "marble"
    finally:
        env.close()
    non_image = ~np.isin(layout.element_groups(), ["image_env", "image_ego"])
    np.testing.assert_array_equal(wood[non_image], marble[non_image])
    for name in ("image_env", "image_ego"):
        piece = layout.group(name).slice
        change = np.linalg.norm(wood[piece] - marble[piece]) / np.linalg.norm(wood[piece])
        assert change > 0.05, f"{name} changed by only {change:.3f} (relative)"


@pytest.mark.parametrize("scene", [MW, RS])
def test_projected_boxes_agree_with_rendered_boxes_for_unoccluded_objects(scene: str) -> None:
    rendered_env = make(scene, "boxes")
    projected_env = make(scene, "boxes", box_source="projected")
    checked = 0
    try:
        for seed in (0, 1):
            rendered_env.reset(seed=seed)
            projected_env.reset(seed=seed)
            wrapper = find_visual_wrapper(rendered_env)
            assert wrapper is not None
            names = [o.name for o in wrapper.objects]
            r_boxes = wrapper.boxes()
            p_boxes = find_visual_wrapper(projected_env).boxes()  # type: ignore[union-attr]
            small = [i for i, n in enumerate(names) if n.startswith(("target", "distractor"))]
            for cam in range(2):
                for i in small:
                    # Unoccluded: no other object is seen where this one projects.
                    if not p_boxes[cam, i, 4] or not r_boxes[cam, i, 4]:
                        continue
                    overlaps = [
                        j
                        for j in range(len(names))
                        if j != i
                        and names[j] != "table"
                        and box_iou(p_boxes[cam, i], r_boxes[cam, j]) > 0
                    ]
                    if overlaps:
                        continue
                    iou = box_iou(r_boxes[cam, i], p_boxes[cam, i])
                    assert iou >= 0.8, f"{names[i]} camera {cam} seed {seed}: IoU {iou:.2f}"
                    checked += 1
    finally:
        rendered_env.close()
        projected_env.close()
    assert checked >= 3


def test_layout_names_every_group_with_ground_truth_relevance() -> None:
    env = make(MW, "visual")
    try:
        layout = env.get_wrapper_attr("state_layout")
        obs, _ = env.reset(seed=0)
    finally:
        env.close()
    relevance = {g.name: g.relevant for g in layout.groups}
    assert layout.names[:2] == ["image_env", "image_ego"] and layout.names[-1] == "robot"
    assert layout.group("image_env").size == 64
    assert not relevance["image_env"] and not relevance["image_ego"]
    for cam in ("env", "ego"):
        assert relevance[f"box/robot/{cam}"] and relevance[f"box/gripper/{cam}"]
        assert relevance[f"box/target/{cam}"] and relevance[f"box/goal/{cam}"]
        assert not relevance[f"box/distractor_0/{cam}"] and not relevance[f"box/table/{cam}"]
        assert layout.group(f"box/target/{cam}").size == BOX_SIZE
    assert relevance["robot"]
    assert obs.shape == (layout.size,) and obs.dtype == np.float32


@pytest.mark.parametrize(
    ("scene", "mode"),
    [(MW, "boxes"), pytest.param(MW, "visual", marks=pytest.mark.slow), (RS, "boxes")],
)
def test_gymnasium_and_sb3_env_checkers_pass(scene: str, mode: str) -> None:
    from gymnasium.utils.env_checker import check_env as gym_check
    from stable_baselines3.common.env_checker import check_env as sb3_check

    env = make(scene, mode)
    try:
        gym_check(env, skip_render_check=True)
        sb3_check(env, warn=False)
    finally:
        env.close()


def test_bad_visual_options_get_clear_errors(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=r"no camera 'nope'.*cameras"):
        make(MW, "boxes", env_camera="nope")
    for size in (31, 513):
        with pytest.raises(ValueError, match="32 to 512"):
            transmask_gym.make_scene(MW, obs_mode="boxes", image_size=size)
    bad = tmp_path / "weights.pt"
    bad.write_bytes(b"not a state dict")
    with pytest.raises(ValueError, match="does not load"):
        ImageEncoder(weights=str(bad))
    with pytest.raises(ValueError, match="neither"):
        ImageEncoder(weights=str(tmp_path / "missing.pt"))
    if not imagenet_weights_file().is_file():
        with pytest.raises(ValueError, match="never downloaded"):
            ImageEncoder(weights="imagenet")
    with pytest.raises(ValueError, match="configure the visual state"):
        transmask_gym.make_scene(MW, obs_mode="privileged", image_size=64)
    with pytest.raises(ValueError, match="make_scene"):
        from transmask_gym.scenes.metaworld.scene import MetaWorldScene

        MetaWorldScene(obs_mode="visual")


def test_a_mujoco_env_without_the_cameras_is_refused() -> None:
    from gymnasium.envs.mujoco.inverted_pendulum_v5 import InvertedPendulumEnv

    from transmask_gym.layout import StateLayout

    env = InvertedPendulumEnv()
    env.state_layout = StateLayout.from_sizes([("robot", 4, True)])  # type: ignore[attr-defined]
    objects = [VisualObject("pole", np.array([1]), True)]
    try:
        with pytest.raises(ValueError, match="no camera 'top'"):
            VisualObservation(env, objects=objects, cameras=CameraRoles(env="top", ego="wrist"))
    finally:
        env.close()


def test_weights_from_a_file_load_and_are_recorded(tmp_path: Path) -> None:
    from torchvision.models import resnet18

    path = tmp_path / "r18.pt"
    torch.manual_seed(5)
    torch.save(resnet18().state_dict(), path)
    encoder = ImageEncoder(weights=str(path), dim=16)
    assert encoder.weights_used == f"file:{path.resolve()}"
    random = ImageEncoder(weights="random", dim=16)
    images = np.random.default_rng(0).integers(0, 255, (2, 32, 32, 3), dtype=np.uint8)
    assert not np.allclose(encoder(images), random(images))
    np.testing.assert_array_equal(random(images), ImageEncoder(weights="random", dim=16)(images))


def test_a_boxes_demo_set_round_trips_through_the_cache(tmp_path: Path) -> None:
    config = CollectConfig(
        scene=MW,
        n_demos=1,
        seed=0,
        distractors=1,
        obs_mode="boxes",
        scene_kwargs={"image_size": SIZE},
        cache_dir=str(tmp_path),
        progress=False,
    )
    demos, hit = load_or_collect(config)
    assert not hit
    assert demos.manifest["visual"]["image_size"] == SIZE
    assert demos.manifest["visual"]["cameras"]["ego"] == "transmask_wrist"
    again, hit = load_or_collect(config)
    assert hit
    np.testing.assert_array_equal(again.trajectories[0].obs, demos.trajectories[0].obs)
    loaded = load_demoset(tmp_path / cache_key(config))
    assert loaded.layout.names == demos.layout.names and "box/target/ego" in loaded.layout.names
    other = CollectConfig(**{**config.__dict__, "scene_kwargs": {"image_size": 96}})
    assert cache_key(other) != cache_key(config)


def test_auto_weights_use_the_cache_only_and_the_cache_key_follows_them(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from torchvision.models import resnet18

    monkeypatch.setenv("TORCH_HOME", str(tmp_path))
    config = CollectConfig(scene=MW, n_demos=1, obs_mode="visual")
    without = cache_key(config)
    assert ImageEncoder(weights="auto", dim=8).weights_used == "random"
    imagenet_weights_file().parent.mkdir(parents=True)
    torch.save(resnet18().state_dict(), imagenet_weights_file())
    assert ImageEncoder(weights="auto", dim=8).weights_used == "imagenet"
    assert cache_key(config) != without
    sized = CollectConfig(scene=MW, n_demos=1, obs_mode="visual", scene_kwargs={"image_dim": 32})
    assert cache_key(sized) != cache_key(config)


@pytest.fixture(scope="module")
def boxes_demos(tmp_path_factory: pytest.TempPathFactory) -> Any:
    config = CollectConfig(
        scene=MW,
        n_demos=1,
        seed=1,
        distractors=1,
        obs_mode="boxes",
        scene_kwargs={"image_size": SIZE},
        cache_dir=str(tmp_path_factory.mktemp("visual-cache")),
        progress=False,
    )
    return load_or_collect(config)[0]


@pytest.mark.parametrize("method", ["bc", "transmask", "transmask-sparsemax"])
def test_bc_and_transmask_train_on_a_boxes_scene(boxes_demos: Any, method: str) -> None:
    from transmask_gym.training.bc_train import TrainConfig, train_bc
    from transmask_gym.training.readout import mask_summary

    config = TrainConfig(method=method, epochs=2, batch_size=16, progress=False)
    trained = train_bc(config, boxes_demos)
    obs = boxes_demos.trajectories[0].obs[:3]
    actions, _ = trained.policy.predict(obs, deterministic=True)
    assert actions.shape == (3, 4) and np.all(np.isfinite(actions))
    summary = mask_summary(trained.policy, boxes_demos.layout)
    if method == "bc":
        assert summary is None
    else:
        assert summary is not None
        assert set(summary["importance"]) == set(boxes_demos.layout.names)
        assert "box/distractor_0/ego" in summary["importance"]


@pytest.mark.slow
def test_a_visual_experiment_runs_end_to_end(tmp_path: Path) -> None:
    import json

    from transmask_gym.training.experiment import ExperimentConfig, run_experiment

    config = ExperimentConfig(
        scene=MW,
        obs_mode="visual",
        distractors=1,
        scene_kwargs={"image_size": 32, "image_weights": "random", "max_episode_steps": 60},
        method="transmask",
        n_demos=1,
        epochs=2,
        n_rollouts=1,
        n_envs=1,
        batch_size=16,
        cache_dir=str(tmp_path / "cache"),
        progress=False,
    )
    result = run_experiment(config, tmp_path / "cell")
    assert result["visual"]["weights_used"] == "random"
    assert result["visual"]["image_size"] == 32
    assert set(result["splits"]) == {"id", "ood"}
    assert "image_env" in result["importance"]
    assert json.loads((tmp_path / "cell" / "result.json").read_text())["visual"]["mode"] == "visual"


def test_evaluation_pins_the_weights_training_used(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from torchvision.models import resnet18

    from transmask_gym.data import SceneConfig
    from transmask_gym.training.evaluate import pin_visual_weights

    monkeypatch.setenv("TORCH_HOME", str(tmp_path))
    scene = SceneConfig(scene=MW, obs_mode="visual", scene_kwargs={"image_weights": "auto"})
    # Trained on random init (no ImageNet then); ImageNet is cached by evaluation time.
    imagenet_weights_file().parent.mkdir(parents=True)
    torch.save(resnet18().state_dict(), imagenet_weights_file())
    assert ImageEncoder(weights="auto", dim=8).weights_used == "imagenet"
    pinned = pin_visual_weights(scene, {"image_weights": "random"})
    assert pinned.scene_kwargs["image_weights"] == "random"
    assert pin_visual_weights(scene, {"image_weights": "imagenet"}).scene_kwargs == {
        "image_weights": "imagenet"
    }
    assert pin_visual_weights(scene, None) is scene
    # Trained on ImageNet, evaluated where it is gone: refused, naming both.
    imagenet_weights_file().unlink()
    with pytest.raises(ValueError, match="trained on image features of 'imagenet' weights"):
        pin_visual_weights(scene, {"image_weights": "imagenet"})
    with pytest.raises(ValueError, match="cannot be loaded here"):
        pin_visual_weights(scene, {"image_weights": f"file:{tmp_path / 'gone.pt'}"})


def test_the_encoder_never_changes_the_callers_torch_threads() -> None:
    import threading

    previous = torch.get_num_threads()
    torch.set_num_threads(2)
    try:
        images = np.random.default_rng(0).integers(0, 255, (2, 32, 32, 3), dtype=np.uint8)
        seen: list[int] = []

        def record() -> None:
            seen.append(torch.get_num_threads())

        def watch(stop: threading.Event) -> None:
            # Threads that start using torch during the forward pass read the process-wide count.
            while not stop.is_set():
                fresh = threading.Thread(target=record)
                fresh.start()
                fresh.join()

        one = ImageEncoder(weights="random", dim=8, threads=1)
        one(images)
        stop = threading.Event()
        watcher = threading.Thread(target=watch, args=(stop,))
        watcher.start()
        features = np.stack([one(images) for _ in range(3)])[0]
        stop.set()
        watcher.join()
        assert torch.get_num_threads() == 2 and seen and set(seen) == {2}
        np.testing.assert_allclose(
            features, ImageEncoder(weights="random", dim=8, threads=0)(images), rtol=1e-5
        )
    finally:
        torch.set_num_threads(previous)
