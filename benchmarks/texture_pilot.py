"""Pilot runs of the texture protocol (issue 31) on one dev task: which setting drops the table.

Each named run trains one method (the library's pipeline,
:func:`~transmask_gym.training.experiment.run_experiment`) on the visual (or boxes) state of a
Meta-World dev task, on one table or on the simulator's training mix (``table_mix=["mix"]``),
and evaluates it on ``id`` and ``ood-texture-unseen`` (the held-out generated tables ``gen-8``
... ``gen-11``; with ``--n-splits 3`` also ``ood-texture``, marble). One small JSON per run goes to
``benchmarks/results/texture_pilot/<run>.json`` (atomically; runs already there are skipped, so
the script resumes): success per split, importance per group and the group-level read-out of
:func:`group_readout` (mean importance of the image-feature groups and of the relevant boxes,
and the AUROC of the relevant boxes' groups over the image-feature groups). The policy and the
demonstration cache stay in ``--work`` (untracked).

    OMP_NUM_THREADS=1 uv run python benchmarks/texture_pilot.py --runs mix-bc mix-transmask \
        --n-demos 30 --epochs 150 --n-rollouts 20 --horizon 150 --seed 0
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from transmask_gym.atomic import atomic_write_json
from transmask_gym.data.cache import load_or_collect
from transmask_gym.masking.readout import importance_auroc
from transmask_gym.training.experiment import ExperimentConfig, run_experiment

RESULTS = Path(__file__).parent / "results" / "texture_pilot"
WORK = Path(__file__).parent / "out" / "texture_pilot"
SPLITS = ("id", "ood-texture-unseen", "ood-texture")
IMAGE_GROUP_PREFIX = "image_"

# run name -> (method, state, table_mix)
RUNS: dict[str, tuple[str, str, tuple[str, ...] | None]] = {
    "one-bc": ("bc", "visual", None),
    "one-transmask": ("transmask", "visual", None),
    "mix-bc": ("bc", "visual", ("mix",)),
    "mix-transmask": ("transmask", "visual", ("mix",)),
    "mix-transmask-softmax": ("transmask-softmax", "visual", ("mix",)),
    "mix-oracle": ("oracle", "visual", ("mix",)),
    "one-boxes-bc": ("bc", "boxes", None),
}


def group_readout(importance: dict[str, float], relevant: set[str]) -> dict[str, Any]:
    """The image-feature groups' importance against the relevant groups' (group level).

    Args:
        importance: Mean importance per group of the state layout.
        relevant: Names of the layout's relevant groups.

    Returns:
        ``{"image_groups", "image_mean", "relevant_mean", "group_auroc"}``: the AUROC ranks the
        relevant groups over the image-feature groups (1.0: every relevant group above every
        image group); ``None`` where either set is empty.
    """
    image = sorted(name for name in importance if name.startswith(IMAGE_GROUP_PREFIX))
    chosen = sorted(name for name in importance if name in relevant and name not in image)
    if not image or not chosen:
        return {
            "image_groups": image,
            "image_mean": None,
            "relevant_mean": None,
            "group_auroc": None,
        }
    scores = np.array([importance[name] for name in chosen + image])
    labels = np.array([True] * len(chosen) + [False] * len(image))
    return {
        "image_groups": image,
        "image_mean": float(np.mean([importance[name] for name in image])),
        "relevant_mean": float(np.mean([importance[name] for name in chosen])),
        "group_auroc": importance_auroc(scores, labels),
    }


def _relevant_groups(config: ExperimentConfig) -> set[str]:
    demos, _ = load_or_collect(config.collect_config())  # cached by the run
    return {group.name for group in demos.layout.groups if group.relevant}


def run_one(name: str, args: argparse.Namespace) -> dict[str, Any]:
    """Trains and evaluates run ``name``; returns its small JSON record."""
    method, state, table_mix = RUNS[name]
    config = ExperimentConfig(
        scene=f"TransMask/metaworld-{args.task}-v0",
        obs_mode=state,
        distractors=4,
        scene_kwargs={"image_size": 84, "max_episode_steps": args.horizon},
        method=method,
        n_demos=args.n_demos,
        seed=args.seed,
        epochs=args.epochs,
        n_rollouts=args.n_rollouts,
        splits=SPLITS[: args.n_splits],
        table_mix=table_mix,
        cache_dir=str(args.work / "cache"),
        progress=False,
        expert_ceiling=False,
    )
    started = time.monotonic()
    result = run_experiment(config, args.work / f"{args.task}__{name}__s{args.seed}")
    importance = result.get("importance")
    record = {
        "run": name,
        "task": args.task,
        "method": method,
        "state": state,
        "table_mix": list(table_mix or ()),
        "n_demos": args.n_demos,
        "epochs": args.epochs,
        "n_rollouts": args.n_rollouts,
        "horizon": args.horizon,
        "seed": args.seed,
        "success": {s: result["splits"][s]["success_rate"] for s in SPLITS[: args.n_splits]},
        "importance": importance,
        "auroc": result.get("auroc"),
        "informative": result.get("informative"),
        "group_readout": (
            group_readout(importance, _relevant_groups(config)) if importance else None
        ),
        "wall_time_s": time.monotonic() - started,
    }
    return record


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", nargs="+", choices=sorted(RUNS), default=["mix-bc"])
    parser.add_argument("--task", default="pick-place")
    parser.add_argument("--n-demos", type=int, default=30)
    parser.add_argument("--epochs", type=int, default=150)
    parser.add_argument("--n-rollouts", type=int, default=20)
    parser.add_argument("--horizon", type=int, default=150)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--n-splits", type=int, choices=(2, 3), default=2, help="2: id, unseen; 3: also marble"
    )
    parser.add_argument("--work", type=Path, default=WORK)
    args = parser.parse_args()
    for name in args.runs:
        path = RESULTS / f"{args.task}__{name}__s{args.seed}.json"
        if path.exists():
            print(f"{path.name}: stored, skipped", flush=True)
            continue
        record = run_one(name, args)
        atomic_write_json(path, record)
        print(json.dumps(record["success"]), record["group_readout"], flush=True)


if __name__ == "__main__":
    main()
