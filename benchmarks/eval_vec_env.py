"""Evaluation throughput: DummyVecEnv vs SubprocVecEnv at 4 environments, start-up included.

Usage:
    uv run python benchmarks/eval_vec_env.py [--scenes ID ...] [--episodes 8] [--steps 200]
        [--variants dummy:1 dummy:4 subproc:4]

Per scene it trains a one-epoch policy on a few demos (so most episodes run to the time limit),
then, for each ``kind:n_envs`` variant in the same run:

- ``startup_s``: building the vectorised env and its first reset (processes spawned, models
  compiled), then closing it;
- ``seconds``: the whole ``evaluate_policy_success`` call (start-up included), ``episodes_per_s``
  and ``steps_per_s`` from it, and ``step_ms`` (per environment step, start-up excluded);
- ``speedup_vs_<first variant>``.

From ``dummy:N`` and ``subproc:N`` it derives ``break_even_steps``: the environment steps
(``n_rollouts x horizon`` for failing episodes) above which ``subproc`` finishes first, i.e. its
extra start-up divided by the per-step time it saves (``null`` when it saves none). The rule in
:func:`transmask_gym.training.vec_env.choose_vec_env` uses that number. The machine's load and the
cores left free by it are recorded: a subprocess only helps when a core is idle. JSON:
``benchmarks/results/speed/eval_vec_env.json`` (one section per scene).
"""

from __future__ import annotations

import argparse
import os
import time
from functools import partial
from pathlib import Path
from typing import Any

from benchmarks._timing import write_results
from transmask_gym.data import CollectConfig, SceneConfig, load_or_collect, make_scene_env
from transmask_gym.training import TrainConfig, evaluate_policy_success, train_bc
from transmask_gym.training.vec_env import make_vec_env

OUT = Path(__file__).parent / "results" / "speed" / "eval_vec_env.json"
SCENES = ("TransMask/metaworld-pick-place-v0", "TransMask/robosuite-lift-v0")


def startup_seconds(scene: SceneConfig, kind: str, n_envs: int) -> float:
    """Seconds to build ``n_envs`` environments of ``kind``, reset them once and close them."""
    start = time.perf_counter()
    venv = make_vec_env([partial(make_scene_env, scene, "id")] * n_envs, kind)
    venv.reset()
    venv.close()
    return time.perf_counter() - start


def bench_scene(scene_id: str, args: argparse.Namespace) -> dict[str, Any]:
    """Every variant's timings on ``scene_id`` (see the module docstring)."""
    demos, _ = load_or_collect(CollectConfig(scene=scene_id, n_demos=3, progress=False))
    policy = train_bc(
        TrainConfig(method="transmask", epochs=1, batch_size=32, progress=False), demos
    ).policy
    scene = SceneConfig(scene=scene_id, scene_kwargs={"max_episode_steps": args.steps})
    timings: dict[str, dict[str, Any]] = {}
    for variant in args.variants:
        kind, n_envs = variant.split(":")
        startup = startup_seconds(scene, kind, int(n_envs))
        start = time.perf_counter()
        result = evaluate_policy_success(
            policy, scene, "id", args.episodes, n_envs=int(n_envs), vec_env=kind, progress=False
        )
        seconds = time.perf_counter() - start
        steps = result["mean_steps"] * result["episodes"]
        timings[variant] = {
            "startup_s": round(startup, 3),
            "seconds": round(seconds, 3),
            "steps": steps,
            "steps_per_s": round(steps / seconds, 1),
            "episodes_per_s": round(result["episodes"] / seconds, 3),
            "step_ms": round(max(seconds - startup, 0.0) / steps * 1e3, 3),
        }
    first = args.variants[0]
    for numbers in timings.values():
        numbers["speedup_vs_" + first] = round(timings[first]["seconds"] / numbers["seconds"], 3)
    out: dict[str, Any] = {"timings": timings, "break_even_steps": {}}
    for variant in timings:
        kind, n_envs = variant.split(":")
        dummy = timings.get(f"dummy:{n_envs}")
        if kind != "subproc" or dummy is None:
            continue
        saved_ms = dummy["step_ms"] - timings[variant]["step_ms"]
        extra_s = timings[variant]["startup_s"] - dummy["startup_s"]
        out["break_even_steps"][n_envs] = (
            round(max(extra_s, 0.0) / saved_ms * 1e3) if saved_ms > 0 else None
        )
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", nargs="+", default=list(SCENES))
    parser.add_argument("--episodes", type=int, default=8)
    parser.add_argument("--steps", type=int, default=200, help="time limit per episode")
    parser.add_argument("--variants", nargs="+", default=["dummy:1", "dummy:4", "subproc:4"])
    args = parser.parse_args()
    cpus = os.cpu_count() or 1
    for scene_id in args.scenes:
        load_before = os.getloadavg()
        result = bench_scene(scene_id, args)
        result |= {
            "args": {"episodes": args.episodes, "steps": args.steps, "variants": args.variants},
            "cpus": cpus,
            "load_average_before": load_before,
            "load_average_after": os.getloadavg(),
            "free_cores_before": round(max(0.0, cpus - load_before[0]), 2),
        }
        print(f"{scene_id} (load {load_before[0]:.1f} on {cpus} cores):")
        for variant, numbers in result["timings"].items():
            print(f"  {variant:>10}: {numbers}")
        print(f"  break-even environment steps (subproc first): {result['break_even_steps']}")
        write_results(OUT, scene_id.split("/")[-1], result)
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
