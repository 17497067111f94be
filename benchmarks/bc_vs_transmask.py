"""BC vs TransMASK (softmax, sparsemax): ID/OOD success and mask AUROC, the issue's measured result.

Full size (the issue's): 3 scenes x 3 methods x 3 seeds, 4 distractors, 100 demos, 100 rollouts
per split. That is far beyond a 2-core machine in an hour; pass smaller sizes to run a subset and
say which size you ran. Results: benchmarks/out/bc_vs_transmask.json (one entry per cell, plus the
pooled summary), and a table per scene on stdout. Cells already in the output file are reused
(delete it to start over), so the script can be stopped and resumed.

    uv run python benchmarks/bc_vs_transmask.py                       # full size
    uv run python benchmarks/bc_vs_transmask.py --scenes TransMask/metaworld-pick-place-v0 \
        --seeds 0 --n-demos 50 --epochs 300 --n-rollouts 20            # a subset
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from rich.console import Console

from transmask_gym.atomic import atomic_write_json
from transmask_gym.training.demo import results_table, summarize
from transmask_gym.training.experiment import ExperimentConfig, run_experiment

OUT = Path(__file__).parent / "out"
SCENES = (
    "TransMask/metaworld-pick-place-v0",
    "TransMask/metaworld-push-v0",
    "TransMask/robosuite-lift-v0",
)
METHODS = ("bc", "transmask", "transmask-sparsemax")


def cell_name(config: ExperimentConfig) -> str:
    scene = config.scene.split("/")[-1]
    return f"{scene}__{config.method}__n{config.n_demos}__e{config.epochs}__seed{config.seed}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", nargs="+", default=list(SCENES))
    parser.add_argument("--methods", nargs="+", default=list(METHODS))
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    parser.add_argument("--distractors", type=int, default=4)
    parser.add_argument("--n-demos", type=int, default=100)
    parser.add_argument("--epochs", type=int, default=300)
    parser.add_argument("--n-rollouts", type=int, default=100)
    parser.add_argument("--n-envs", type=int, default=4)
    parser.add_argument("--vec-env", default="dummy")
    parser.add_argument("--loss", default="mse")
    parser.add_argument("--out", type=Path, default=OUT / "bc_vs_transmask.json")
    args = parser.parse_args()

    previous = json.loads(args.out.read_text()) if args.out.exists() else {"cells": {}}
    cells: dict[str, dict] = previous["cells"]
    started = time.perf_counter()
    for scene in args.scenes:
        for seed in args.seeds:
            for method in args.methods:
                config = ExperimentConfig(
                    scene=scene,
                    distractors=args.distractors,
                    method=method,
                    n_demos=args.n_demos,
                    seed=seed,
                    epochs=args.epochs,
                    n_rollouts=args.n_rollouts,
                    n_envs=args.n_envs,
                    vec_env=args.vec_env,
                    loss=args.loss,
                    progress=False,
                )
                name = cell_name(config)
                if name in cells:
                    continue
                result = run_experiment(config, OUT / "bc_vs_transmask" / name)
                cells[name] = result
                splits = {
                    s: f"{v['successes']}/{v['episodes']}" for s, v in result["splits"].items()
                }
                print(
                    name,
                    splits,
                    "auroc",
                    result["auroc"],
                    f"{result['wall_time_s']:.0f}s",
                    flush=True,
                )
                atomic_write_json(
                    args.out, {"args": vars(args) | {"out": str(args.out)}, "cells": cells}
                )
    console = Console()
    summaries = {}
    for scene in args.scenes:
        chosen = [c for c in cells.values() if c["config"]["scene"] == scene]
        if chosen:
            summaries[scene] = summarize(chosen)
            console.print(results_table(summaries[scene], scene))
    atomic_write_json(
        args.out,
        {"args": vars(args) | {"out": str(args.out)}, "cells": cells, "summary": summaries},
    )
    print(f"{time.perf_counter() - started:.0f}s; results in {args.out}")


if __name__ == "__main__":
    main()
