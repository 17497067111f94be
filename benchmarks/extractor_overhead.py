"""Extractor overhead: TransMask against SB3's FlattenExtractor, measured in the same run.

Usage:
    uv run python benchmarks/extractor_overhead.py [--sizes 64 256 1024] [--rounds 3]

For each state size n and each mask parameterization ("direct", the default, and "mlp", the
paper's 1024 x 3 MLP) it measures, in alternating rounds:
- the time of one BC epoch (imitation's bc.BC, MSE loss, batch 64, 100 batches) and
- PPO environment steps per second (n_steps 512, one update epoch) on a cheap n-dimensional
  environment, so that the policy's cost dominates,
with TransMask (the default, and the paper's square mask) and with FlattenExtractor, and
reports the ratio TransMask / Flatten (time) and Flatten / TransMask (steps per second), plus
the mask module's parameter count and memory (float32 weights, and with Adam's two moment
buffers; the default mask has 3 rows per element).
Configurations the extractor refuses as too large are reported as refused. Goal: <= 1.05x
training time at n = 64, default configuration.
Results: benchmarks/out/extractor_overhead.json (written atomically).
"""

from __future__ import annotations

import argparse
import platform
import warnings
from functools import partial
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from imitation.algorithms import bc
from stable_baselines3 import PPO
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.torch_layers import FlattenExtractor

from benchmarks._timing import interleaved, time_call, write_results
from transmask_gym import TransMask
from transmask_gym.data.arrays import transitions_from_arrays
from transmask_gym.masking import MSELossCalculator
from transmask_gym.masking.extractor import DEFAULT_ROWS_PER_ELEMENT
from transmask_gym.masking.parameterization import MAX_MASK_PARAMETERS, mask_parameter_count

OUT = Path(__file__).parent / "out" / "extractor_overhead.json"
BATCH = 64
BATCHES_PER_EPOCH = 100


class RandomStateEnv(gym.Env):
    """An n-dimensional continuous-control workload whose step costs almost nothing."""

    def __init__(self, n: int) -> None:
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (n,), np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (4,), np.float32)
        self._steps = 0

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self._steps = 0
        return self.np_random.normal(size=self.observation_space.shape).astype(np.float32), {}

    def step(self, action):
        self._steps += 1
        obs = self.np_random.normal(size=self.observation_space.shape).astype(np.float32)
        return obs, -float(np.square(action).sum()), False, self._steps >= 200, {}


def _extractor(
    kind: str, n: int, parameterization: str, standardize: str
) -> tuple[type, dict[str, Any]]:
    if kind == "flatten":
        return FlattenExtractor, {}
    kwargs: dict[str, Any] = {"parameterization": parameterization}
    if kind == "transmask-square":  # the paper's n x n mask; the default has 3 rows per element
        kwargs["rows_per_element"] = 1
    if standardize != "running":  # "running" is the extractor's default
        kwargs["standardize"] = standardize
    if standardize == "fixed":
        kwargs.update(input_mean=(0.0,) * n, input_std=(1.0,) * n)
    return TransMask, kwargs


def _bc_epoch(n: int, kind: str, parameterization: str, standardize: str) -> list[float]:
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(BATCH * BATCHES_PER_EPOCH, n)).astype(np.float32)
    acts = np.tanh(obs[:, :4]).astype(np.float32)
    space = gym.spaces.Box(-np.inf, np.inf, (n,), np.float32)
    action_space = gym.spaces.Box(-1.0, 1.0, (4,), np.float32)
    extractor_class, extractor_kwargs = _extractor(kind, n, parameterization, standardize)
    policy = ActorCriticPolicy(
        space,
        action_space,
        lambda _: 1e-4,
        net_arch=[256, 256],
        features_extractor_class=extractor_class,
        features_extractor_kwargs=extractor_kwargs,
    )
    transitions = transitions_from_arrays(obs, acts)
    trainer = bc.BC(
        observation_space=space,
        action_space=action_space,
        rng=rng,
        policy=policy,
        demonstrations=transitions,
        batch_size=BATCH,
        optimizer_kwargs={"lr": 1e-4},
    )
    trainer.loss_calculator = MSELossCalculator()
    return [time_call(lambda: trainer.train(n_epochs=1, progress_bar=False, log_interval=10**9))]


def _ppo_steps(
    n: int, kind: str, parameterization: str, standardize: str, steps: int = 1024
) -> list[float]:
    extractor_class, extractor_kwargs = _extractor(kind, n, parameterization, standardize)
    model = PPO(
        "MlpPolicy",
        RandomStateEnv(n),
        n_steps=512,
        batch_size=64,
        n_epochs=1,
        seed=0,
        policy_kwargs=dict(
            features_extractor_class=extractor_class,
            features_extractor_kwargs=extractor_kwargs,
            net_arch=[256, 256],
        ),
    )
    return [time_call(lambda: model.learn(total_timesteps=steps)) / steps]


def _mask_memory(n: int, parameterization: str) -> dict[str, Any]:
    rows = n * DEFAULT_ROWS_PER_ELEMENT
    count = mask_parameter_count(parameterization, n, (1024, 1024, 1024), rows=rows)
    return {
        "parameters": count,
        "weights_mib": count * 4 / 2**20,
        "with_adam_mib": count * 12 / 2**20,
        "refused": count > MAX_MASK_PARAMETERS,
    }


def bench(
    sizes: list[int], rounds: int, parameterizations: list[str], standardize: str
) -> dict[str, Any]:
    torch.set_num_threads(1)
    results: dict[str, Any] = {
        "machine": platform.platform(),
        "torch_threads": 1,
        "standardize": standardize,
        "batch": BATCH,
        "batches_per_epoch": BATCHES_PER_EPOCH,
        "cases": [],
    }
    for n in sizes:
        for parameterization in parameterizations:
            memory = _mask_memory(n, parameterization)
            case: dict[str, Any] = {"n": n, "parameterization": parameterization, "mask": memory}
            if memory["refused"]:
                print(
                    f"n={n:5d} {parameterization:6s} refused: "
                    f"{memory['parameters']:,} mask parameters"
                )
                results["cases"].append(case)
                continue
            timings = interleaved(
                rounds,
                {
                    f"{task}_{kind}": partial(measure, n, kind, parameterization, standardize)
                    for task, measure in (("bc", _bc_epoch), ("ppo", _ppo_steps))
                    for kind in ("flatten", "transmask", "transmask-square")
                },
            )
            bc_ratio = timings["bc_transmask"].median_ms / timings["bc_flatten"].median_ms
            ppo_ratio = timings["ppo_transmask"].median_ms / timings["ppo_flatten"].median_ms
            bc_square = timings["bc_transmask-square"].median_ms / timings["bc_flatten"].median_ms
            ppo_square = (
                timings["ppo_transmask-square"].median_ms / timings["ppo_flatten"].median_ms
            )
            case.update(
                {
                    "bc_epoch_ms": {
                        k: v.to_dict() for k, v in timings.items() if k.startswith("bc")
                    },
                    "ppo_ms_per_step": {
                        k: v.to_dict() for k, v in timings.items() if k.startswith("ppo")
                    },
                    "bc_epoch_ratio": bc_ratio,
                    "bc_epoch_ratio_square": bc_square,
                    "ppo_time_ratio_square": ppo_square,
                    "ppo_steps_per_s": {
                        "flatten": 1e3 / timings["ppo_flatten"].median_ms,
                        "transmask": 1e3 / timings["ppo_transmask"].median_ms,
                    },
                    "ppo_time_ratio": ppo_ratio,
                }
            )
            print(
                f"n={n:5d} {parameterization:6s} "
                f"BC epoch {timings['bc_transmask'].median_ms:8.1f} ms"
                f" vs {timings['bc_flatten'].median_ms:8.1f} ms flatten -> {bc_ratio:5.2f}x | PPO "
                f"{case['ppo_steps_per_s']['transmask']:7.0f} vs "
                f"{case['ppo_steps_per_s']['flatten']:7.0f} steps/s -> {ppo_ratio:5.2f}x time | "
                f"mask {memory['parameters']:,} params, {memory['with_adam_mib']:.1f} MiB with Adam"
                f" | square mask: BC {bc_square:5.2f}x, PPO {ppo_square:5.2f}x"
            )
            results["cases"].append(case)
    return results


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--sizes", type=int, nargs="+", default=[64, 256, 1024])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument(
        "--standardize",
        default="running",
        choices=["running", "fixed", "none"],
        help="TransMask's input standardisation (default: running, the extractor's default; "
        "the BC pipeline uses fixed statistics from the demonstrations)",
    )
    parser.add_argument(
        "--parameterizations", nargs="+", default=["direct", "mlp"], choices=["direct", "mlp"]
    )
    args = parser.parse_args()
    warnings.filterwarnings("ignore", category=UserWarning)
    results = bench(args.sizes, args.rounds, args.parameterizations, args.standardize)
    write_results(OUT, f"extractor_overhead_{args.standardize}", results)
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
