"""Box sources compared: segmentation-render boxes against projected boxes on expert episodes.

Usage:
    uv run python benchmarks/box_sources.py [--scenes TransMask/metaworld-pick-place-v0 ...]
        [--episodes 4] [--size 84] [--distractors 4]

On each step of the scripted expert's episodes (seeded, ``obs_mode="boxes"`` with rendered
boxes) it computes both boxes of every object and camera on the same simulator state and
reports, per scene:

- ``mean_abs_px``: mean absolute difference of the four box edges in pixels, over the (object,
  camera) pairs that both sources see (also per object kind: robot, gripper, target, goal,
  distractor, table);
- ``hidden_share``: share of (object, camera) pairs that the projection sees but the render does
  not (fully occluded, or smaller than a pixel); ``steps_with_hidden``: share of steps where at
  least one object other than the table is hidden so in some camera, ``steps_with_hidden_objects``
  the same for the task's objects alone (target, goal, distractors; the wrist camera sits on the
  robot, whose projected bound there is seen while its render is not);
- ``partly_hidden_share``: share of pairs seen by both whose rendered box is less than half the
  projected box's area (partly occluded, or a loose projected bound);
- ``time_ms``: both sources' median time per step (segmentation renders vs projection).

The JSON goes to ``benchmarks/results/speed/box_sources.json`` (one section per scene and size).
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path
from typing import Any

import numpy as np

import transmask_gym
from benchmarks._timing import summarize, write_results
from transmask_gym.experts import make_expert
from transmask_gym.observations import BoxProjector, find_visual_wrapper

OUT = Path(__file__).parent / "results" / "speed" / "box_sources.json"
SCENES = ("TransMask/metaworld-pick-place-v0", "TransMask/robosuite-lift-v0")
KINDS = ("robot", "gripper", "target", "goal", "distractor", "table")


def kind_of(name: str) -> str:
    """The object kind of a box name (``distractor_0`` -> ``distractor``)."""
    for kind in KINDS:
        if name.startswith(kind):
            return kind
    return "other"


def area(boxes: np.ndarray) -> np.ndarray:
    """Areas of boxes in the box code (``(..., 5)``)."""
    return np.clip(boxes[..., 2] - boxes[..., 0], 0, None) * np.clip(
        boxes[..., 3] - boxes[..., 1], 0, None
    )


def measure(scene_id: str, args: argparse.Namespace) -> dict[str, Any]:
    """The comparison on ``args.episodes`` expert episodes of ``scene_id``."""
    env = transmask_gym.make_scene(
        scene_id, obs_mode="boxes", image_size=args.size, distractors=args.distractors
    )
    wrapper = find_visual_wrapper(env)
    assert wrapper is not None
    scene: Any = env.unwrapped
    expert = make_expert(env)
    names = [o.name for o in wrapper.objects]
    kinds = np.array([kind_of(n) for n in names])
    cameras = [c for _, c in wrapper.cameras.items()]
    rendered_list, projected_list = [], []
    render_s, project_s = [], []
    projector, model = None, None
    low, high = env.action_space.low, env.action_space.high  # type: ignore[attr-defined]
    for episode in range(args.episodes):
        obs, _ = env.reset(seed=episode)
        expert.reset()
        done = False
        while not done:
            if scene.model is not model:
                model = scene.model
                projector = BoxProjector(model, wrapper.objects, cameras, args.size)
            assert projector is not None
            start = time.perf_counter()
            rendered = wrapper.boxes()
            render_s.append(time.perf_counter() - start)
            start = time.perf_counter()
            projected = projector.boxes(scene.data)
            project_s.append(time.perf_counter() - start)
            rendered_list.append(rendered)
            projected_list.append(projected)
            action = np.clip(np.asarray(expert(obs), np.float32), low, high)
            obs, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated or bool(info.get("success", False))
    env.close()
    rendered_all = np.stack(rendered_list)  # (steps, camera, object, 5)
    projected_all = np.stack(projected_list)
    both = (rendered_all[..., 4] > 0) & (projected_all[..., 4] > 0)
    hidden = (projected_all[..., 4] > 0) & (rendered_all[..., 4] == 0)
    diff_px = np.abs(rendered_all[..., :4] - projected_all[..., :4]).mean(axis=-1) * args.size
    partly = both & (area(rendered_all) < 0.5 * area(projected_all))
    not_table = kinds != "table"
    objects = np.isin(kinds, ("target", "goal", "distractor"))
    per_kind = {}
    for kind in sorted(set(kinds)):
        pick = both & (kinds == kind)[None, None, :]
        per_kind[kind] = {
            "mean_abs_px": round(float(diff_px[pick].mean()), 3) if pick.any() else None,
            "pairs": int(pick.sum()),
            "hidden_share": round(float(hidden[..., kinds == kind].mean()), 4),
        }
    return {
        "steps": len(rendered_list),
        "episodes": args.episodes,
        "objects": names,
        "mean_abs_px": round(float(diff_px[both].mean()), 3),
        "mean_abs_px_without_table": round(float(diff_px[both & not_table].mean()), 3),
        "median_abs_px": round(float(np.median(diff_px[both])), 3),
        "p90_abs_px": round(float(np.percentile(diff_px[both], 90)), 3),
        "hidden_share": round(float(hidden.mean()), 4),
        "steps_with_hidden": round(float(hidden[..., not_table].any(axis=(1, 2)).mean()), 4),
        "steps_with_hidden_objects": round(float(hidden[..., objects].any(axis=(1, 2)).mean()), 4),
        "partly_hidden_share": round(float(partly.sum() / max(1, both.sum())), 4),
        "per_kind": per_kind,
        "time_ms": {
            "rendered": summarize(render_s).median_ms,
            "projected": summarize(project_s).median_ms,
        },
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--scenes", nargs="+", default=list(SCENES))
    parser.add_argument("--episodes", type=int, default=4)
    parser.add_argument("--size", type=int, default=84)
    parser.add_argument("--distractors", type=int, default=4)
    args = parser.parse_args()
    for scene_id in args.scenes:
        result = measure(scene_id, args) | {
            "size": args.size,
            "distractors": args.distractors,
            "mujoco_gl": os.environ.get("MUJOCO_GL"),
            "load_average": os.getloadavg(),
        }
        print(f"{scene_id}: {result['steps']} steps")
        for key in ("mean_abs_px", "mean_abs_px_without_table", "median_abs_px", "p90_abs_px"):
            print(f"  {key:26s} {result[key]}")
        shares = ("hidden_share", "steps_with_hidden", "steps_with_hidden_objects")
        for key in (*shares, "partly_hidden_share", "time_ms"):
            print(f"  {key:26s} {result[key]}")
        for kind, numbers in result["per_kind"].items():
            print(f"  {kind:12s} {numbers}")
        write_results(OUT, f"{scene_id.split('/')[-1]}x{args.size}", result)
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
