"""Success vs environment steps on reach with 4 distractors: SAC + flatten, TransMask, BC-warm mask.

Usage:
    uv run python benchmarks/rl_reach_curves.py [--seeds 0 1 2] [--total-steps 20000]
        [--n-demos 20] [--bc-epochs 100] [--n-rollouts 20] [--out benchmarks/out/rl_reach]
        [--scene TransMask/metaworld-push-v0 --max-episode-steps 150]

Collects ``--n-demos`` expert demonstrations of ``--scene`` (default
``TransMask/metaworld-reach-v0``; 4 distractors, split ``id``), trains BC with a softmax
TransMask on them, then runs SAC per seed with three representations: ``flatten``,
``transmask`` (a fresh mask) and ``transmask`` warm-started from the BC mask (``--warm-mask
frozen`` by default). Every run is evaluated on ID and OOD every ``--eval-every`` steps with the
same seeded spawns. Writes ``curves.json`` (every curve) and ``curves.png`` (mean and min-max
band over seeds, per variant and split) to ``--out``.
"""

from __future__ import annotations

import argparse
import dataclasses
import warnings
from pathlib import Path
from typing import Any

from transmask_gym.atomic import atomic_write_json
from transmask_gym.data import CollectConfig, SceneConfig, load_or_collect
from transmask_gym.rl import RLConfig, plot_learning_curves, train_rl
from transmask_gym.training import EvalConfig, TrainConfig, train_bc

SCENE = "TransMask/metaworld-reach-v0"


def main() -> None:
    """Runs every variant and seed and writes the curves."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--total-steps", type=int, default=20_000)
    parser.add_argument("--eval-every", type=int, default=2_500)
    parser.add_argument("--n-demos", type=int, default=20)
    parser.add_argument("--bc-epochs", type=int, default=100)
    parser.add_argument("--n-rollouts", type=int, default=20)
    parser.add_argument("--warm-mask", default="frozen", choices=["frozen", "finetune"])
    parser.add_argument("--out", default="benchmarks/out/rl_reach")
    parser.add_argument("--scene", default=SCENE, help="Scene id (default: the reach scene).")
    parser.add_argument("--max-episode-steps", type=int, default=60)
    args = parser.parse_args()
    warnings.filterwarnings("ignore", message="Constant\\(s\\) may be too high")
    out = Path(args.out)
    scene = SceneConfig(scene=args.scene, distractors=4)
    demos, _ = load_or_collect(
        CollectConfig(**dataclasses.asdict(scene), n_demos=args.n_demos, seed=0, progress=False)
    )
    bc_dir = out / "bc"
    train_bc(TrainConfig(method="transmask", epochs=args.bc_epochs, progress=False), demos, bc_dir)
    base: dict[str, Any] = {  # the reach settings of tests/test_rl.py (2-core CPU budget)
        "total_steps": args.total_steps,
        "eval_every": args.eval_every,
        "max_episode_steps": args.max_episode_steps,
        "lr": 1e-3,
        "learning_starts": 1000,
        "net_arch": (64, 64),
        "batch_size": 128,
        "algo_kwargs": {"gamma": 0.9},
        "standardize_steps": 500,
    }
    variants = {
        "SAC + flatten": {"extractor": "flatten"},
        "SAC + TransMask (fresh)": {"extractor": "transmask"},
        f"SAC + TransMask (BC, {args.warm_mask})": {
            "extractor": "transmask",
            "warm_start": str(bc_dir),
            "mask": args.warm_mask,
        },
    }
    evaluation = EvalConfig(n_rollouts=args.n_rollouts, n_envs=2, progress=False)
    curves: dict[str, list[list[dict[str, Any]]]] = {name: [] for name in variants}
    for seed in args.seeds:
        for name, overrides in variants.items():
            config = RLConfig(**base, **overrides, rl_seed=seed)  # type: ignore[arg-type]
            run = train_rl(scene, config, evaluation, out / f"{name}__seed{seed}", progress=False)
            curves[name].append(run.curve)
            print(f"{name} seed {seed}: {run.final_success()}", flush=True)
            atomic_write_json(out / "curves.json", {"args": vars(args), "curves": curves})
    plot_learning_curves(
        {name: runs for name, runs in curves.items() if runs},
        out / "curves.png",
        title=f"{args.scene.split('/')[-1]}, 4 distractors",
    )
    print(f"curves -> {out / 'curves.png'}")


if __name__ == "__main__":
    main()
