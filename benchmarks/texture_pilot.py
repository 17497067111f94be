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

``--feature-shift`` trains nothing: on the mix's demonstrations (cached by a mix run) it scores
how far a table left out of the normaliser's fit moves the image features (:func:`feature_shift`)
and writes ``<task>__feature_shift__s<seed>.json``.

    OMP_NUM_THREADS=1 uv run python benchmarks/texture_pilot.py --runs mix-bc mix-transmask \
        --n-demos 30 --epochs 150 --n-rollouts 20 --horizon 150 --seed 0
    OMP_NUM_THREADS=1 uv run python benchmarks/texture_pilot.py --feature-shift --n-demos 30 \
        --horizon 150 --seed 0
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from transmask_gym.atomic import atomic_write_json
from transmask_gym.data.cache import load_or_collect
from transmask_gym.layout import IMAGE_GROUPS
from transmask_gym.sweep.texture_goal import group_readout as texture_group_readout
from transmask_gym.training.experiment import ExperimentConfig, run_experiment
from transmask_gym.training.methods import get_method

RESULTS = Path(__file__).parent / "results" / "texture_pilot"
WORK = Path(__file__).parent / "out" / "texture_pilot"
SPLITS = ("id", "ood-texture-unseen", "ood-texture")

# run name -> (method, state, table_mix). The "transmask" runs are the default of the time they
# were recorded, 3 sparsemax rows per element (transmask-sparsemax-3rows since the dev-task
# re-check chose the paper's mask), named by its recipe so that they keep their meaning.
_PILOT_MASK = "transmask-sparsemax-3rows"
RUNS: dict[str, tuple[str, str, tuple[str, ...] | None]] = {
    "one-bc": ("bc", "visual", None),
    "one-transmask": (_PILOT_MASK, "visual", None),
    "mix-bc": ("bc", "visual", ("mix",)),
    "mix-transmask": (_PILOT_MASK, "visual", ("mix",)),
    "mix-transmask-softmax": ("transmask-softmax", "visual", ("mix",)),
    "mix-oracle": ("oracle", "visual", ("mix",)),
    "one-boxes-bc": ("bc", "boxes", None),
    "one-transmask-imgpen": (_PILOT_MASK, "visual", None),
    "one-transmask-imgpen01": (_PILOT_MASK, "visual", None),
}
# run name -> the method's method_kwargs: the mask's image penalty written out, so that a run keeps
# its meaning whatever the default becomes (runs recorded before the option existed had none: 0).
RUN_METHOD_KWARGS: dict[str, dict[str, Any]] = {
    "one-transmask": {"image_penalty": 0.0},
    "mix-transmask": {"image_penalty": 0.0},
    "one-transmask-imgpen": {"image_penalty": 1.0},
    "one-transmask-imgpen01": {"image_penalty": 0.1},
}


def _json_number(value: float) -> float | None:
    return None if math.isnan(value) else value


def group_readout(importance: dict[str, float], relevant: set[str]) -> dict[str, Any]:
    """:func:`transmask_gym.sweep.texture_goal.group_readout` as a JSON-ready dict.

    Args:
        importance: Mean importance per group of the state layout.
        relevant: Names of the layout's relevant groups.

    Returns:
        ``{"image_groups", "image_mean", "relevant_mean", "group_auroc"}``; ``None`` where
        either set is empty.
    """
    image_mean, relevant_mean, auroc = texture_group_readout(importance, relevant)
    return {
        "image_groups": sorted(name for name in importance if name in IMAGE_GROUPS),
        "image_mean": _json_number(image_mean),
        "relevant_mean": _json_number(relevant_mean),
        "group_auroc": _json_number(auroc),
    }


def feature_shift(demos: Any) -> dict[str, Any]:
    """How far a table the normaliser did not see moves the image features, in standard units.

    For each table of a mixed demonstration set but the first (the ID table): the features'
    standardisation is fitted on the ID table's demonstrations alone (one-table training) or on
    every other table's (a mix that leaves this table out), and the table's own demonstrations
    are scored by the mean over feature columns of ``|mean shift| / std``. The same is reported
    for the relevant boxes (they move only with the episodes' placements). Columns constant in
    the fitted demonstrations are left out.

    Args:
        demos: A :class:`~transmask_gym.data.storage.DemoSet` collected with a table mix.

    Returns:
        ``{"tables": {table: {"one_table": ..., "leave_one_out": ..., "boxes_one_table": ...}}}``
        and the means over tables.
    """
    observations = np.concatenate([np.asarray(t.obs) for t in demos.trajectories])
    tables = np.concatenate(
        [
            [table] * len(t.obs)
            for table, t in zip(demos.manifest["tables"], demos.trajectories, strict=True)
        ]
    )
    layout = demos.layout
    image = np.zeros(layout.size, dtype=bool)
    boxes = np.zeros(layout.size, dtype=bool)
    for group in layout.groups:
        if group.name in IMAGE_GROUPS:
            image[group.slice] = True
        elif group.relevant and group.name != "robot":
            boxes[group.slice] = True

    def shift(fit: np.ndarray, scored: np.ndarray, columns: np.ndarray) -> float:
        reference = observations[fit][:, columns]
        mean, std = reference.mean(axis=0), reference.std(axis=0)
        varies = std > 1e-6  # a column constant in the fit has no standard unit
        moved = np.abs(observations[scored][:, columns].mean(axis=0) - mean)
        return float(np.mean(moved[varies] / std[varies]))

    names = list(dict.fromkeys(demos.manifest["tables"]))
    first = tables == names[0]
    per_table = {
        name: {
            "one_table": shift(first, tables == name, image),
            "leave_one_out": shift(tables != name, tables == name, image),
            "boxes_one_table": shift(first, tables == name, boxes),
        }
        for name in names[1:]
    }
    means = {
        key: float(np.mean([v[key] for v in per_table.values()]))
        for key in next(iter(per_table.values()))
    }
    return {"id_table": names[0], "tables": per_table, "mean": means}


def _relevant_groups(config: ExperimentConfig) -> set[str]:
    demos, _ = load_or_collect(config.collect_config())  # cached by the run
    return {group.name for group in demos.layout.groups if group.relevant}


def _config(name: str, args: argparse.Namespace) -> ExperimentConfig:
    method, state, table_mix = RUNS[name]
    return ExperimentConfig(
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
        method_kwargs=RUN_METHOD_KWARGS.get(name, {}),
        cache_dir=str(args.work / "cache"),
        progress=False,
        expert_ceiling=False,
    )


def _image_penalty(name: str, method: str) -> float | None:
    """The mask's ``image_penalty`` in run ``name`` (``None``: the method has no mask)."""
    spec = get_method(method)
    if not spec.masked:
        return None
    given = RUN_METHOD_KWARGS.get(name, {}).get("image_penalty")
    return float(given if given is not None else spec.extractor_kwargs.get("image_penalty", 0.0))


def run_one(name: str, args: argparse.Namespace) -> dict[str, Any]:
    """Trains and evaluates run ``name``; returns its small JSON record."""
    method, state, table_mix = RUNS[name]
    config = _config(name, args)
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
        "method_kwargs": RUN_METHOD_KWARGS.get(name, {}),
        "image_penalty": _image_penalty(name, method),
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
    parser.add_argument(
        "--feature-shift",
        action="store_true",
        help="only score the image features' shift per table on the mix's cached demos",
    )
    args = parser.parse_args()
    if args.feature_shift:
        demos, _ = load_or_collect(_config("mix-bc", args).collect_config())
        record = {"task": args.task, "n_demos": args.n_demos, "seed": args.seed}
        record |= feature_shift(demos)
        atomic_write_json(RESULTS / f"{args.task}__feature_shift__s{args.seed}.json", record)
        print(json.dumps(record["mean"]), flush=True)
        return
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
