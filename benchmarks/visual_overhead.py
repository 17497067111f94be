"""Visual-state overhead: time per visual step against the privileged step of the same scene.

Usage:
    uv run python benchmarks/visual_overhead.py [--scenes TransMask/metaworld-pick-place-v0 ...]
        [--size 84] [--steps 30] [--rounds 3] [--threads 0]

For each scene it measures, in the same run and in alternating rounds (load from other processes
hits all alike):

- ``privileged``: one ``env.step`` of the scene with ``obs_mode="privileged"`` (the baseline);
- ``boxes``: the step with ``obs_mode="boxes"`` (two segmentation renders and their boxes);
- ``boxes_projected``: the step with projected boxes (no rendering);
- ``visual``: the full visual step (two RGB renders, two segmentation renders reusing their
  scenes, ResNet-18 features of both images in one batch, boxes);
- ``visual_before``: the same step as the previous version made it (multisampled RGB renders,
  ``antialias=True``, and the trunk in NCHW-contiguous memory), for a before/after ratio in the
  same run;
- per camera: RGB renders/s (also multisampled, ``rgb_<camera>_msaa``), segmentation renders/s;
  the encoder alone (batch of 2; also with the NCHW trunk, ``encoder_batch2_nchw``; and the
  ``2 x --n-envs`` images of one batched vector step, ``encoder_batched``);
- projected boxes alone (both cameras, every object);
- ``vec_before`` / ``vec_after``: one step of ``--n-envs`` visual scenes in one ``DummyVecEnv``,
  per environment: before, each environment runs its own encoder forward (``batched=False``);
  after, one forward for every environment and camera
  (:func:`transmask_gym.training.vec_env.make_vec_env`). Their floor is the four renders of one
  environment alone (``rgb_env + rgb_ego + segmentation_env + segmentation_ego``), and the goal
  is ``vec_after`` within 1.35x of it and under 40 ms.

Each step figure is also given as a ratio to the privileged step. Goals on the 2-core CPU: full
visual step <= 40 ms at 84 x 84, projected boxes <= 0.2 ms. ``--threads`` sets torch's threads
(0 keeps torch's default). Results go to ``benchmarks/results/speed/visual_overhead.json`` (one
section per scene and device, merged, written atomically), with the machine's load average. On a
GPU machine run it with ``MUJOCO_GL=egl`` and ``--device cuda`` for the encoder.
"""

from __future__ import annotations

import argparse
import os
import platform
import warnings
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

import transmask_gym
from benchmarks._timing import interleaved, time_call, write_results
from transmask_gym.observations import CameraRig, ImageEncoder, find_visual_wrapper
from transmask_gym.training.vec_env import make_vec_env

OUT = Path(__file__).parent / "results" / "speed" / "visual_overhead.json"
SCENES = ("TransMask/metaworld-pick-place-v0", "TransMask/robosuite-lift-v0")
VISUAL_STEP_GOAL_MS = 40.0
PROJECTED_GOAL_MS = 0.2
RENDER_FLOOR_GOAL = 1.35


def step_batch(env: Any, actions: np.ndarray) -> list[float]:
    """Resets ``env`` (untimed, fixed seed) and times one step per action."""
    env.reset(seed=0)
    return [time_call(partial(env.step, action)) for action in actions]


def vec_step_batch(venv: Any, actions: np.ndarray) -> list[float]:
    """Resets ``venv`` (untimed, fixed seed) and times one step per action, per environment."""
    venv.seed(0)
    venv.reset()
    n_envs = venv.num_envs
    return [time_call(partial(venv.step, np.stack([a] * n_envs))) / n_envs for a in actions]


def call_batch(function: Any, count: int) -> list[float]:
    """Times ``count`` calls of ``function``."""
    return [time_call(function) for _ in range(count)]


def bench_scene(scene_id: str, args: argparse.Namespace) -> dict[str, Any]:
    """All timings of one scene (see the module docstring)."""
    import torch

    common = {"distractors": 4}
    visual = {"image_size": args.size, "device": args.device}
    envs = {
        "privileged": transmask_gym.make_scene(scene_id, **common),
        "boxes": transmask_gym.make_scene(scene_id, obs_mode="boxes", **common, **visual),
        "boxes_projected": transmask_gym.make_scene(
            scene_id, obs_mode="boxes", box_source="projected", **common, **visual
        ),
        "visual": transmask_gym.make_scene(scene_id, obs_mode="visual", **common, **visual),
        "visual_before": transmask_gym.make_scene(
            scene_id, obs_mode="visual", antialias=True, **common, **visual
        ),
    }
    rng = np.random.default_rng(0)
    space = envs["privileged"].action_space
    actions = rng.uniform(space.low, space.high, size=(args.steps, *space.shape)).astype(np.float32)
    wrapper = find_visual_wrapper(envs["visual"])
    projected = find_visual_wrapper(envs["boxes_projected"])
    assert wrapper is not None and projected is not None
    for env in envs.values():
        env.reset(seed=0)
    scene: Any = envs["visual"].unwrapped
    rig, encoder = wrapper._rig, wrapper.encoder
    assert encoder is not None
    images = np.stack(list(wrapper.images().values()))
    # The previous encoder: the same weights, the trunk in NCHW-contiguous memory.
    nchw = ImageEncoder(weights=wrapper.weights_used.removeprefix("file:"), dim=encoder.dim)
    nchw.net.to(memory_format=torch.contiguous_format)
    before = find_visual_wrapper(envs["visual_before"])
    assert before is not None
    before.encoder = nchw
    msaa_rig = CameraRig(args.size, multisample=True)  # its own context on the visual model
    operations = {name: partial(step_batch, env, actions) for name, env in envs.items()}

    def make_visual() -> Any:
        return transmask_gym.make_scene(scene_id, obs_mode="visual", **common, **visual)

    venvs = {
        "vec_before": make_vec_env([make_visual] * args.n_envs, "dummy", batched=False),
        "vec_after": make_vec_env([make_visual] * args.n_envs, "dummy"),
    }
    operations |= {name: partial(vec_step_batch, venv, actions) for name, venv in venvs.items()}
    for role, camera in wrapper.cameras.items():
        operations[f"rgb_{role}"] = partial(
            call_batch, lambda c=camera: rig.rgb(scene.model, scene.data, c), args.steps
        )
        operations[f"rgb_{role}_msaa"] = partial(
            call_batch, lambda c=camera: msaa_rig.rgb(scene.model, scene.data, c), args.steps
        )
        operations[f"segmentation_{role}"] = partial(
            call_batch, lambda c=camera: rig.segmentation(scene.model, scene.data, c), args.steps
        )
    operations["encoder_batch2"] = partial(call_batch, lambda: encoder(images), args.steps)
    operations["encoder_batch2_nchw"] = partial(call_batch, lambda: nchw(images), args.steps)
    stacked = np.concatenate([images] * args.n_envs)  # what one batched vector step encodes
    operations["encoder_batched"] = partial(call_batch, lambda: encoder(stacked), args.steps)
    projected_scene: Any = envs["boxes_projected"].unwrapped
    operations["projected_boxes"] = partial(call_batch, lambda: projected.boxes(), args.steps * 10)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        timings = interleaved(args.rounds, operations)
    del projected_scene
    for env in envs.values():
        env.close()
    for venv in venvs.values():
        venv.close()
    msaa_rig.close()
    base = timings["privileged"].median_ms
    out: dict[str, Any] = {name: t.to_dict() for name, t in timings.items()}
    out["ratio_to_privileged"] = {
        name: round(timings[name].median_ms / base, 2)
        for name in ("boxes", "boxes_projected", "visual")
    }
    out["ratio_to_before"] = {
        name: round(timings[name].median_ms / timings[previous].median_ms, 3)
        for name, previous in (
            ("visual", "visual_before"),
            ("encoder_batch2", "encoder_batch2_nchw"),
            ("rgb_env", "rgb_env_msaa"),
            ("rgb_ego", "rgb_ego_msaa"),
        )
    }
    out["renders_per_s"] = {
        name: round(1e3 / timings[name].median_ms, 1)
        for name in timings
        if name.startswith(("rgb", "seg"))
    }
    out["goals"] = {
        "visual_step_ms": VISUAL_STEP_GOAL_MS,
        "visual_step_met": timings["visual"].median_ms <= VISUAL_STEP_GOAL_MS,
        "projected_boxes_ms": PROJECTED_GOAL_MS,
        "projected_boxes_met": timings["projected_boxes"].median_ms <= PROJECTED_GOAL_MS,
    }
    floor = sum(
        timings[f"{kind}_{role}"].median_ms
        for kind in ("rgb", "segmentation")
        for role in ("env", "ego")
    )
    after = timings["vec_after"].median_ms
    out["vec"] = {
        "n_envs": args.n_envs,
        "encoder_ms_per_image_batch2": round(timings["encoder_batch2"].median_ms / 2, 2),
        "encoder_ms_per_image_batched": round(
            timings["encoder_batched"].median_ms / len(stacked), 2
        ),
        "before_per_env_ms": round(timings["vec_before"].median_ms, 2),
        "after_per_env_ms": round(after, 2),
        "render_floor_ms": round(floor, 2),
        "after_to_floor": round(after / floor, 3),
        "before_to_floor": round(timings["vec_before"].median_ms / floor, 3),
        "after_to_before": round(after / timings["vec_before"].median_ms, 3),
        "goal_to_floor": RENDER_FLOOR_GOAL,
        "goal_ms": VISUAL_STEP_GOAL_MS,
        "goal_met": after <= RENDER_FLOOR_GOAL * floor and after <= VISUAL_STEP_GOAL_MS,
    }
    out["weights_used"] = wrapper.weights_used
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--scenes", nargs="+", default=list(SCENES))
    parser.add_argument("--size", type=int, default=84)
    parser.add_argument("--steps", type=int, default=30)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--threads", type=int, default=0)
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--n-envs", type=int, default=4, help="environments of vec_before/after")
    args = parser.parse_args()
    import torch

    if args.threads:
        torch.set_num_threads(args.threads)
    machine = {
        "platform": platform.platform(),
        "cpus": os.cpu_count(),
        "torch_threads": torch.get_num_threads(),
        "mujoco_gl": os.environ.get("MUJOCO_GL"),
        "load_average": os.getloadavg(),
        "device": args.device,
    }
    if args.device.startswith("cuda") and os.environ.get("MUJOCO_GL") != "egl":
        print("note: on a GPU machine render with MUJOCO_GL=egl (the renders stay on the CPU else)")
    for scene_id in args.scenes:
        result = bench_scene(scene_id, args) | {
            "machine": machine,
            "size": args.size,
            "load_average_after": os.getloadavg(),
        }
        ratio = result["ratio_to_privileged"]
        print(f"{scene_id} ({args.size}x{args.size}, weights {result['weights_used']}):")
        for name in ("privileged", "boxes", "boxes_projected", "visual", "visual_before"):
            extra = f"  ({ratio[name]:.1f}x privileged)" if name in ratio else ""
            print(f"  step {name:16s} {result[name]['median_ms']:8.2f} ms{extra}")
        names = ("rgb_env", "rgb_env_msaa", "rgb_ego", "rgb_ego_msaa")
        for name in (*names, "segmentation_env", "segmentation_ego"):
            print(
                f"  {name:21s} {result[name]['median_ms']:8.2f} ms "
                f"({result['renders_per_s'][name]:.0f}/s)"
            )
        print(f"  encoder (batch 2)     {result['encoder_batch2']['median_ms']:8.2f} ms")
        print(f"  encoder NCHW (before) {result['encoder_batch2_nchw']['median_ms']:8.2f} ms")
        print(f"  after / before: {result['ratio_to_before']}")
        print(f"  projected boxes       {result['projected_boxes']['median_ms']:8.3f} ms")
        print(f"  goals: {result['goals']}")
        print(f"  {args.n_envs} envs, per env: {result['vec']}")
        section = f"{scene_id.split('/')[-1]}@{args.device}x{args.size}"
        write_results(OUT, section, result)
    print(f"machine: {machine} (shared: other processes load the CPU)")
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
