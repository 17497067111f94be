"""Can LeRobot itself read our export? LeRobot 0.4.4's ``LeRobotDataset`` on an exported set.

Usage:
    uv run python benchmarks/lerobot_compat.py [--dataset DIR] [--demos 5] [--visual]
        [--lerobot 0.4.4] [--timeout 1800]

Not part of the test suite: it installs LeRobot. LeRobot 0.4.4 (the newest for Python 3.11 here)
pins ``diffusers<0.36``, which conflicts with this project's, so it runs in an environment of
its own: ``uv run --isolated --no-project --with lerobot==0.4.4 python CHECKER DATASET``, with
``HF_HUB_OFFLINE=1`` (the dataset is read from disk; nothing is asked of the hub). Videos are
decoded with LeRobot's ``pyav`` backend (``--video-backend``): its default, torchcodec, needs the
system's FFmpeg shared libraries, which this machine lacks.

1. Without ``--dataset``: collect ``--demos`` Meta-World pick-place demonstrations into a
   temporary cache and ``transmask-gym export --format lerobot`` them (``--visual``: a
   ``boxes``-mode set with its camera frames stored, exported with one video per camera).
2. In the isolated environment, ``LeRobotDataset(repo_id, root=DATASET)`` is opened; the checker
   prints its number of frames and episodes, fps, features, every episode's
   ``dataset_from_index`` / ``dataset_to_index``, and ``observation.state`` / ``action`` /
   ``episode_index`` / ``frame_index`` of each episode's first and last frame (``dataset[i]``),
   and the shape and mean of each camera's decoded video frame there.
3. Here, the same is read with this library's ``load_lerobot``; the two must agree exactly
   (video frames: the same shape, and the mean within 2e-3 of OpenCV's decoding of the frame).

Result: ``benchmarks/out/lerobot_compat.json`` (``ok``, what differed, or why LeRobot could not
be installed, e.g. no network).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks._timing import write_results
from transmask_gym.cli import main as cli
from transmask_gym.lerobot import load_lerobot

OUT = Path(__file__).parent / "out" / "lerobot_compat.json"

CHECKER = textwrap.dedent(
    """
    import json, sys
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    root = sys.argv[1]
    dataset = LeRobotDataset("local/transmask_gym_export", root=root, video_backend=sys.argv[2])
    episodes = dataset.meta.episodes
    report = {
        "lerobot_frames": len(dataset),
        "num_episodes": dataset.num_episodes,
        "fps": dataset.fps,
        "features": sorted(dataset.features),
        "video_keys": list(dataset.meta.video_keys),
        "bounds": [
            [int(episodes[i]["dataset_from_index"]), int(episodes[i]["dataset_to_index"])]
            for i in range(dataset.num_episodes)
        ],
        "frames": {},
    }
    for start, stop in report["bounds"]:
        for index in (start, stop - 1):
            item = dataset[index]
            report["frames"][str(index)] = {
                "state": item["observation.state"].tolist(),
                "action": item["action"].tolist(),
                "episode_index": int(item["episode_index"]),
                "frame_index": int(item["frame_index"]),
                "task": item["task"],
                "videos": {
                    key: {"shape": list(item[key].shape), "mean": float(item[key].mean())}
                    for key in dataset.meta.video_keys
                },
            }
    print("REPORT " + json.dumps(report))
    """
)


def _lerobot_report(
    dataset: Path, version: str, timeout: float, backend: str = "pyav"
) -> dict[str, Any]:
    with tempfile.TemporaryDirectory() as folder:
        checker = Path(folder) / "check_lerobot.py"
        checker.write_text(CHECKER)
        python = f"{sys.version_info.major}.{sys.version_info.minor}"
        command = ["uv", "run", "--isolated", "--no-project", "--python", python]
        command += ["--with", f"lerobot=={version}", "python", str(checker), str(dataset), backend]
        env = {**os.environ, "HF_HUB_OFFLINE": "1"}
        env.pop("VIRTUAL_ENV", None)
        try:
            done = subprocess.run(
                command, capture_output=True, text=True, timeout=timeout, env=env, check=False
            )
        except subprocess.TimeoutExpired:
            return {"error": f"`{' '.join(command)}` ran past {timeout} s"}
    lines = [line for line in done.stdout.splitlines() if line.startswith("REPORT ")]
    if done.returncode != 0 or not lines:
        return {"error": f"exit {done.returncode}", "stderr_tail": done.stderr[-3000:]}
    return json.loads(lines[-1][len("REPORT ") :])


def _compare(dataset: Path, report: dict[str, Any]) -> list[str]:
    """What LeRobot's reading and ours disagree on (empty: nothing)."""
    demos = load_lerobot(dataset)
    lengths = [len(t) for t in demos.trajectories]
    ends = np.cumsum(lengths)
    bounds = [[int(end - n), int(end)] for n, end in zip(lengths, ends, strict=True)]
    states = demos.observations()
    actions = np.concatenate([t.acts for t in demos.trajectories])
    problems = []
    if report["lerobot_frames"] != demos.n_transitions:
        problems.append(f"frames: LeRobot {report['lerobot_frames']}, ours {demos.n_transitions}")
    if report["bounds"] != bounds:
        problems.append(
            f"episode bounds differ: LeRobot {report['bounds'][:3]}..., ours {bounds[:3]}..."
        )
    for index, frame in report["frames"].items():
        row = int(index)
        episode = int(np.searchsorted(ends, row, side="right"))
        expected_frame = row - (int(ends[episode - 1]) if episode else 0)
        if not np.array_equal(np.float32(frame["state"]), states[row]):
            problems.append(f"observation.state of frame {row} differs")
        if not np.array_equal(np.float32(frame["action"]), actions[row]):
            problems.append(f"action of frame {row} differs")
        if (frame["episode_index"], frame["frame_index"]) != (episode, expected_frame):
            problems.append(
                f"frame {row}: LeRobot says episode {frame['episode_index']} frame "
                f"{frame['frame_index']}, ours episode {episode} frame {expected_frame}"
            )
        for key, seen in frame.get("videos", {}).items():
            ours = _video_frame(dataset, key, row)
            if seen["shape"] != [3, *ours.shape[:2]]:
                problems.append(f"{key} frame {row}: LeRobot shape {seen['shape']}")
            elif abs(seen["mean"] - float(ours.mean()) / 255.0) > 2e-3:
                problems.append(f"{key} frame {row}: mean {seen['mean']:.4f} vs ours")
    return problems


def _video_frame(dataset: Path, key: str, row: int) -> np.ndarray:
    """Frame ``row`` of the video of ``key``, decoded here with OpenCV (RGB, H x W x 3)."""
    import cv2

    capture = cv2.VideoCapture(str(dataset / f"videos/{key}/chunk-000/file-000.mp4"))
    capture.set(cv2.CAP_PROP_POS_FRAMES, row)
    ok, frame = capture.read()
    capture.release()
    if not ok:
        raise RuntimeError(f"OpenCV cannot read frame {row} of {key}.")
    return np.asarray(cv2.cvtColor(frame, cv2.COLOR_BGR2RGB))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dataset", default=None, help="An exported dataset (default: export).")
    parser.add_argument("--demos", type=int, default=5)
    parser.add_argument(
        "--visual", action="store_true", help="Export a boxes-mode set with camera videos."
    )
    parser.add_argument("--lerobot", default="0.4.4")
    parser.add_argument("--timeout", type=float, default=1800.0)
    parser.add_argument(
        "--video-backend",
        default="pyav",
        help="LeRobot's video decoder (torchcodec needs the system's FFmpeg libraries).",
    )
    args = parser.parse_args()
    work = Path(tempfile.mkdtemp(prefix="lerobot_compat_"))
    dataset = Path(args.dataset) if args.dataset else work / "dataset"
    if args.dataset is None:
        argv = ["export", "--format", "lerobot", "--out", str(dataset)]
        argv += ["--n-demos", str(args.demos)]
        if args.visual:
            argv += ["--obs-mode", "boxes", "--store-images", "--distractors", "1"]
            argv += ["--scene-kwargs", '{"image_size": 64, "box_source": "projected"}']
        assert cli([*argv, "--cache-dir", str(work / "cache"), "--no-progress"]) == 0
    report = _lerobot_report(dataset, args.lerobot, args.timeout, args.video_backend)
    given = f"--dataset {args.dataset}" if args.dataset else f"--demos {args.demos}"
    payload: dict[str, Any] = {
        "command": f"uv run python benchmarks/lerobot_compat.py {given} --lerobot {args.lerobot}"
        + (" --visual" if args.visual else ""),
        "lerobot": args.lerobot,
    }
    if "error" in report:
        payload |= {"ok": False, "lerobot_could_not_read": report}
    else:
        problems = _compare(dataset, report)
        payload |= {
            "ok": not problems,
            "problems": problems,
            "frames": report["lerobot_frames"],
            "episodes": report["num_episodes"],
            "fps": report["fps"],
            "features": report["features"],
            "video_keys": report["video_keys"],
            "frames_checked": len(report["frames"]),
        }
    write_results(OUT, "visual" if args.visual else "privileged", payload)
    print(json.dumps(payload, indent=2))


if __name__ == "__main__":
    main()
