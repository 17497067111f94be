"""Training time of each method relative to BC on the same cell (same demos, epochs, run).

Every method of the registry (or those given) is trained on the same cached demonstrations for
the same epochs and batch size, after one untimed warm-up run, in alternating rounds
(``_timing.interleaved``) so that load from other processes on a shared machine hits all methods
alike. The headline is each method's median training time divided by BC's median from the same
run. VINN and CLASS train their representation by their own options (BYOL epochs, contrastive
steps: the registry's defaults) before a kNN policy or, for ``class-mlp``, the head's ``epochs``.
Results:
benchmarks/out/method_training_time.json (one section per scene / head / size).

    uv run python benchmarks/method_training_time.py                      # pick-place, mlp
    uv run python benchmarks/method_training_time.py --head dp --epochs 5 --rounds 2
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from benchmarks._timing import interleaved, time_call, write_results
from transmask_gym.data import CollectConfig, load_or_collect
from transmask_gym.training import TrainConfig, train_policy
from transmask_gym.training.methods import METHODS

OUT = Path(__file__).parent / "out" / "method_training_time.json"
DEFAULT_METHODS = (
    "bc",
    "transmask",
    "oracle",
    "group-lasso",
    "stg",
    "vae",
    "vinn",
    "class",
    "class-mlp",
)
SMALL_DP = {"down_dims": [32, 64], "step_embed_dim": 32}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="TransMask/metaworld-pick-place-v0")
    parser.add_argument("--methods", nargs="+", default=list(DEFAULT_METHODS))
    parser.add_argument("--head", default="mlp", choices=["mlp", "dp"])
    parser.add_argument("--n-demos", type=int, default=30)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--distractors", type=int, default=4)
    parser.add_argument("--epochs", type=int, default=50)
    parser.add_argument("--batch-size", type=int, default=64)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--out", type=Path, default=OUT)
    args = parser.parse_args()
    unknown = sorted(set(args.methods) - set(METHODS))
    if unknown:
        parser.error(f"unknown methods {unknown}; known: {sorted(METHODS)}")
    methods = ["bc", *(m for m in args.methods if m != "bc")]  # BC is the baseline

    demos, _ = load_or_collect(
        CollectConfig(
            scene=args.scene,
            n_demos=args.n_demos,
            seed=args.seed,
            distractors=args.distractors,
            progress=False,
        )
    )

    def train(method: str) -> list[float]:
        config = TrainConfig(
            method=method,
            head=args.head,
            epochs=args.epochs,
            batch_size=args.batch_size,
            train_seed=args.seed,
            progress=False,
            head_kwargs=SMALL_DP if args.head == "dp" else {},
        )
        return [time_call(lambda: train_policy(config, demos))]

    # The first optimiser step of a process imports torch._dynamo (seconds): not BC's cost.
    train_policy(
        TrainConfig(method="bc", epochs=1, batch_size=args.batch_size, progress=False), demos
    )
    timings = interleaved(args.rounds, {m: (lambda m=m: train(m)) for m in methods})
    baseline = timings["bc"].median_ms
    print(
        f"{args.scene} ({args.head} head): {args.n_demos} demos = {demos.n_transitions} "
        f"transitions, {args.epochs} epochs, batch {args.batch_size}, {args.rounds} rounds"
    )
    print(f"{'method':<14}{'median s':>10}{'p10 s':>8}{'p90 s':>8}{'x BC':>8}")
    rows = {}
    for method, timing in timings.items():
        ratio = timing.median_ms / baseline
        rows[method] = {**timing.to_dict(), "ratio_to_bc": ratio}
        print(
            f"{method:<14}{timing.median_ms / 1e3:>10.2f}{timing.p10_ms / 1e3:>8.2f}"
            f"{timing.p90_ms / 1e3:>8.2f}{ratio:>8.2f}"
        )
    section = f"{args.scene}__{args.head}__n{args.n_demos}__e{args.epochs}"
    write_results(
        args.out,
        section,
        {
            "scene": args.scene,
            "head": args.head,
            "n_demos": args.n_demos,
            "n_transitions": demos.n_transitions,
            "epochs": args.epochs,
            "batch_size": args.batch_size,
            "rounds": args.rounds,
            "baseline": "bc",
            "cpu_count": os.cpu_count(),
            "methods": rows,
        },
    )
    print(f"-> {args.out}")


if __name__ == "__main__":
    main()
