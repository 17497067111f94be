"""Evaluation throughput: DummyVecEnv vs SubprocVecEnv, against DummyVecEnv with one env.

Trains a one-epoch policy on a few demos (so most episodes run to the time limit), then times
``evaluate_policy_success`` for each vectorisation and prints the speed-up over the baseline
(``dummy`` x 1 env) measured in the same run. JSON: benchmarks/out/eval_vec_env.json.

    uv run python benchmarks/eval_vec_env.py [--scene ID] [--episodes 8] [--steps 200]
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

from transmask_gym.atomic import atomic_write_json
from transmask_gym.data import CollectConfig, SceneConfig, load_or_collect
from transmask_gym.training import TrainConfig, evaluate_policy_success, train_bc

OUT = Path(__file__).parent / "out"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="TransMask/metaworld-pick-place-v0")
    parser.add_argument("--episodes", type=int, default=8)
    parser.add_argument("--steps", type=int, default=200, help="time limit per episode")
    parser.add_argument(
        "--variants", nargs="+", default=["dummy:1", "dummy:4", "subproc:2", "subproc:4"]
    )
    args = parser.parse_args()

    demos, _ = load_or_collect(CollectConfig(scene=args.scene, n_demos=3, progress=False))
    policy = train_bc(
        TrainConfig(method="transmask", epochs=1, batch_size=32, progress=False), demos
    ).policy
    scene = SceneConfig(scene=args.scene, scene_kwargs={"max_episode_steps": args.steps})
    timings = {}
    for variant in args.variants:
        kind, n_envs = variant.split(":")
        start = time.perf_counter()
        result = evaluate_policy_success(
            policy, scene, "id", args.episodes, n_envs=int(n_envs), vec_env=kind, progress=False
        )
        seconds = time.perf_counter() - start
        steps = result["mean_steps"] * result["episodes"]
        timings[variant] = {"seconds": seconds, "steps": steps, "steps_per_s": steps / seconds}
    baseline = timings[args.variants[0]]["seconds"]
    for variant, numbers in timings.items():
        numbers["speedup_vs_" + args.variants[0]] = baseline / numbers["seconds"]
        print(
            f"{variant:>10}: {numbers['seconds']:6.1f} s, {numbers['steps_per_s']:7.0f} steps/s, "
            f"x{baseline / numbers['seconds']:.2f} vs {args.variants[0]}"
        )
    atomic_write_json(
        OUT / "eval_vec_env.json",
        {
            "args": vars(args),
            "cpus": os.cpu_count(),
            "load_avg": os.getloadavg(),
            "timings": timings,
        },
    )


if __name__ == "__main__":
    main()
