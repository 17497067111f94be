"""Diffusion head speed: training samples/s, inference per action chunk, the mask's overhead.

Usage:
    uv run python benchmarks/diffusion_head.py [--n 42] [--rounds 5] [--steps 10]

On a privileged-state-sized problem (n = 42 state elements, 4 action dimensions, the default
``DiffusionConfig``: T_o 2, T_p 16, U-Net (64, 128), DDIM 10 steps) it measures, in alternating
rounds so that load from other processes hits both alike:
- one training step (batch 64 windows: DDPM loss, backward, AdamW, cosine schedule, EMA) with the
  TransMask extractor (``transmask``) and with plain BC's ``NormalizedFlattenExtractor`` (``bc``):
  samples/s of each and the ratio TransMask / BC of the step time (goal <= 1.10x);
- the time of one action chunk (``predict_action``: condition + 10 DDIM steps, traced U-Net) for one
  environment and for a batch of 4 (goal <= 15 ms per chunk for one environment).
Everything runs with one torch thread (the training default). Where CUDA is available the same
figures are measured on the GPU too. Results: benchmarks/out/diffusion_head.json (atomically).
"""

from __future__ import annotations

import argparse
import platform
from pathlib import Path
from typing import Any

import numpy as np
import torch
from gymnasium import spaces

from benchmarks._timing import interleaved, time_call, write_results
from transmask_gym.policies.diffusion import DiffusionConfig, DiffusionPolicy
from transmask_gym.training import build_policy, get_method
from transmask_gym.training.dp_train import DiffusionOptimizer

OUT = Path(__file__).parent / "out" / "diffusion_head.json"
BATCH = 64
ACTION_DIM = 4


def _policy(method: str, n: int, device: str) -> DiffusionPolicy:
    torch.manual_seed(0)
    stats = {"input_mean": (0.0,) * n, "input_std": (1.0,) * n}
    observation_space = spaces.Box(-np.inf, np.inf, (n,), np.float32)
    action_space = spaces.Box(-1.0, 1.0, (ACTION_DIM,), np.float32)
    policy = build_policy(get_method(method), "dp", observation_space, action_space, stats)
    assert isinstance(policy, DiffusionPolicy)
    return policy.to(device)


def _trainer(method: str, n: int, steps: int, device: str) -> Any:
    policy = _policy(method, n, device)
    optimizer = DiffusionOptimizer(policy, policy.config, lr=1e-4, total_steps=10**6)
    config = policy.config
    generator = torch.Generator(device=device).manual_seed(0)
    obs = torch.randn(BATCH, config.obs_horizon, n, device=device)
    acts = torch.rand(BATCH, config.pred_horizon, ACTION_DIM, device=device) * 2 - 1
    sync = torch.cuda.synchronize if device == "cuda" else (lambda: None)

    def one() -> None:
        optimizer.step(obs, acts, generator)
        sync()

    one()  # warm-up
    return lambda: [time_call(one) for _ in range(steps)]


def _inference(n: int, batch: int, steps: int, device: str) -> Any:
    policy = _policy("transmask", n, device)
    config = policy.config
    obs = torch.randn(batch, config.obs_horizon, n, device=device)
    noise = torch.randn(batch, config.pred_horizon, ACTION_DIM, device=device)
    sync = torch.cuda.synchronize if device == "cuda" else (lambda: None)

    def one() -> None:
        policy.predict_action(obs, noise)
        sync()

    one()
    return lambda: [time_call(one) for _ in range(steps)]


def measure(n: int, rounds: int, steps: int, device: str) -> dict[str, Any]:
    timings = interleaved(
        rounds,
        {
            "train_transmask": _trainer("transmask", n, steps, device),
            "train_bc": _trainer("bc", n, steps, device),
            "chunk_1_env": _inference(n, 1, steps, device),
            "chunk_4_envs": _inference(n, 4, steps, device),
        },
    )
    train_tm, train_bc = timings["train_transmask"], timings["train_bc"]
    chunk = timings["chunk_1_env"].median_ms
    ratio = train_tm.median_ms / train_bc.median_ms
    return {
        "timings": {name: timing.to_dict() for name, timing in timings.items()},
        "train_samples_per_s": {
            "transmask": BATCH / (train_tm.median_ms / 1e3),
            "bc": BATCH / (train_bc.median_ms / 1e3),
        },
        "mask_training_overhead": ratio,
        "chunk_ms_1_env": chunk,
        "chunk_ms_per_env_of_4": timings["chunk_4_envs"].median_ms / 4,
        "goals": {
            "chunk_ms<=15": chunk <= 15.0,
            "mask_overhead<=1.10": ratio <= 1.10,
        },
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=42, help="State elements.")
    parser.add_argument("--rounds", type=int, default=5, help="Alternating rounds.")
    parser.add_argument("--steps", type=int, default=10, help="Calls per operation per round.")
    args = parser.parse_args()
    torch.set_num_threads(1)
    devices = ["cpu"] + (["cuda"] if torch.cuda.is_available() else [])
    config = DiffusionConfig()
    payload: dict[str, Any] = {
        "n": args.n,
        "action_dim": ACTION_DIM,
        "batch": BATCH,
        "config": {
            "obs_horizon": config.obs_horizon,
            "pred_horizon": config.pred_horizon,
            "down_dims": list(config.down_dims),
            "inference_steps": config.inference_steps,
        },
        "machine": {"platform": platform.platform(), "cpus": torch.get_num_threads()},
    }
    for device in devices:
        result = measure(args.n, args.rounds, args.steps, device)
        payload[device] = result
        print(
            f"[{device}] train: TransMask {result['train_samples_per_s']['transmask']:.0f} "
            f"samples/s, BC {result['train_samples_per_s']['bc']:.0f} samples/s, ratio "
            f"TransMask / BC = {result['mask_training_overhead']:.3f}x (goal <= 1.10x); "
            f"chunk (DDIM {config.inference_steps} steps): {result['chunk_ms_1_env']:.1f} ms for "
            f"1 env (goal <= 15 ms), {result['chunk_ms_per_env_of_4']:.1f} ms per env of 4"
        )
    write_results(OUT, f"n{args.n}", payload)
    print(f"results -> {OUT}")


if __name__ == "__main__":
    main()
