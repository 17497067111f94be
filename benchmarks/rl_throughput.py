"""RL throughput: environment steps per second with TransMask against plain flatten, same run.

Usage:
    uv run python benchmarks/rl_throughput.py [--rounds 3] [--distractors 4] [--net-arch 256 256]

For SAC and PPO on ``TransMask/metaworld-reach-v0`` (4 distractors, 42-d state), it builds the
model with :func:`transmask_gym.rl.train.build_rl_model` twice, once with ``extractor="flatten"``
(``NormalizedFlattenExtractor``, the same fixed standardisation) and once with
``extractor="transmask"`` (softmax mask, direct parameterization), and times ``learn`` chunks in
alternating rounds (SAC: 300 steps of one gradient step each, after 100 warm-up steps; PPO: one
rollout of 512 steps and its 10-epoch update), so load from other processes hits both alike.
Reports steps/s of each and the ratio TransMask / flatten; goal >= 0.9x.
Results: benchmarks/out/rl_throughput.json (written atomically).
"""

from __future__ import annotations

import argparse
import platform
import time
import warnings
from pathlib import Path
from typing import Any

import torch

from benchmarks._timing import interleaved, write_results
from transmask_gym.data import SceneConfig
from transmask_gym.rl import RLConfig
from transmask_gym.rl.train import build_rl_model

OUT_SECTION = "rl_throughput"
CHUNKS = {"sac": 300, "ppo": 512}


def _learner(model: Any, steps: int) -> Any:
    def run() -> list[float]:
        start = time.perf_counter()
        model.learn(total_timesteps=steps, reset_num_timesteps=False, progress_bar=False)
        return [(time.perf_counter() - start) / steps]

    return run


def main() -> None:
    """Runs the benchmark and writes the JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--distractors", type=int, default=4)
    parser.add_argument("--net-arch", type=int, nargs="+", default=[256, 256])
    args = parser.parse_args()
    torch.set_num_threads(1)
    warnings.filterwarnings("ignore", message="Constant\\(s\\) may be too high")
    scene = SceneConfig(scene="TransMask/metaworld-reach-v0", distractors=args.distractors)
    results: dict[str, Any] = {
        "scene": scene.scene,
        "distractors": args.distractors,
        "net_arch": args.net_arch,
        "rounds": args.rounds,
        "machine": platform.processor() or platform.machine(),
        "torch_threads": 1,
    }
    for algorithm, chunk in CHUNKS.items():
        operations = {}
        models = []
        for extractor in ("flatten", "transmask"):
            extra: dict[str, Any] = (
                {"n_steps": chunk, "batch_size": 64} if algorithm == "ppo" else {}
            )
            config = RLConfig(
                algorithm=algorithm,
                extractor=extractor,
                net_arch=tuple(args.net_arch),
                learning_starts=100,
                standardize_steps=200,
                algo_kwargs=extra,
            )
            model, _ = build_rl_model(scene, config)
            if algorithm == "sac":
                model.learn(total_timesteps=150, progress_bar=False)  # past learning_starts
            models.append(model)
            operations[extractor] = _learner(model, chunk)
        timings = interleaved(args.rounds, operations)
        flatten = 1e3 / timings["flatten"].median_ms
        transmask = 1e3 / timings["transmask"].median_ms
        ratio = transmask / flatten
        results[algorithm] = {
            "flatten_steps_per_s": round(flatten, 1),
            "transmask_steps_per_s": round(transmask, 1),
            "ratio_transmask_over_flatten": round(ratio, 3),
            "goal": ">= 0.9",
            "meets_goal": bool(ratio >= 0.9),
        }
        print(
            f"{algorithm}: flatten {flatten:.0f} steps/s, transmask {transmask:.0f} steps/s, "
            f"ratio {ratio:.2f}x (goal >= 0.9x)"
        )
        for model in models:
            env = model.get_env()
            if env is not None:
                env.close()
    path = Path(__file__).parent / "out" / "rl_throughput.json"
    write_results(path, OUT_SECTION, results)
    print(f"results -> {path}")


if __name__ == "__main__":
    main()
