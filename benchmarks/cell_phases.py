"""Time per phase of one experiment cell (collect, train, evaluate) against each phase's floor.

Usage:
    uv run python benchmarks/cell_phases.py [--demos 20] [--epochs 30] [--rollouts 20]
        [--method transmask] [--scenes TransMask/metaworld-pick-place-v0 ...] [--splits id ood]
        [--out FILE] [--label before]

For each scene (default: Meta-World pick-place and robosuite Lift, 4 distractors) it runs the
three phases of :func:`~transmask_gym.training.experiment.run_experiment` as the cell does and,
in the same run, each phase's floor:

- collect: the scripted expert's episodes (:func:`collect_demonstrations`, no cache) against the
  raw simulator time of those same episodes: the seconds spent inside the simulator's own
  ``step`` and ``reset`` (Meta-World's env, robosuite's env) while collecting, discarded
  attempts included;
- train: :func:`train_bc` (imitation's BC loop) against the optimiser steps alone: the same
  number of batches of the same size, forward, MSE loss, backward and Adam step, on tensors;
- evaluate: :func:`evaluate_policy_success` on each of ``--splits`` (default ``id`` and ``ood``)
  against the simulator's own ``step`` and ``reset`` time of the evaluated episodes plus the
  batched policy forward passes alone; the phase is the sum over the splits, and each split's
  own time and floor are kept (failing OOD episodes run to the horizon, so they cost more than
  ID ones).

The raw simulator time is measured in the phase itself (the simulator's ``step`` and ``reset``
are wrapped by a timer while the phase runs), so the floor covers exactly the phase's states and
actions: a policy's contacts cost more physics than random actions do.

What a worker pays once (imports, compiling each scene's model, the first optimiser, which
imports ``torch._dynamo``) is timed apart as ``warmup_s``: a sweep worker pays it per process,
not per cell.
Ratios are measured
in the same run (the machine is shared: absolute times move with the load of
other processes; phase and floor are timed back to back, so their ratio moves less). It also
estimates the full ``benchmarks/sweeps/paper_privileged.yaml`` from the measured per-unit costs
(per demo, per batch, per rollout of each split) scaled to that sweep's sizes; a sweep split the
run did not measure is costed at the mean of the measured ones, and the estimate names them.
Results go to ``benchmarks/out/cell_phases.json`` (or ``--out``; merged under the method and
``--label``, written atomically); paper-size runs are kept in
``benchmarks/results/speed/cell_phases.json``.
"""

from __future__ import annotations

import argparse
import platform
import time
import warnings
from collections import Counter
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import torch

import transmask_gym  # noqa: F401  (registers the scenes)
from benchmarks._timing import write_results
from transmask_gym.data.collect import CollectConfig, collect_demonstrations
from transmask_gym.data.scene_config import make_scene_env
from transmask_gym.masking import fit_standardization
from transmask_gym.sweep.results import task_name
from transmask_gym.sweep.spec import load_sweep
from transmask_gym.sweep.tuning import search_grid
from transmask_gym.training.bc_train import TrainConfig, train_bc
from transmask_gym.training.evaluate import evaluate_policy_success
from transmask_gym.training.methods import get_method
from transmask_gym.training.policy import build_policy

OUT = Path(__file__).parent / "out" / "cell_phases.json"
SCENES = ("TransMask/metaworld-pick-place-v0", "TransMask/robosuite-lift-v0")
GOAL = 1.25
PAPER_SWEEP = Path(__file__).parent / "sweeps" / "paper_privileged.yaml"


def paper_sweep_sizes(path: Path = PAPER_SWEEP) -> dict[str, Any]:
    """The sizes of the sweep file the estimate costs, read from the file itself.

    ``scenes_per_simulator`` maps each simulator (``metaworld``, ``robosuite``: the scene id's
    part after ``TransMask/`` up to the first ``-``) to its scene count; demos are shared by the
    methods of a seed. ``epochs`` is the training each cell pays: under a validation search, one
    run per learning rate to the largest epoch count on the demos not held out (the smaller
    counts are scored on the way), plus the final policy, costed at the largest count.

    Example:
        >>> sizes = paper_sweep_sizes()
        >>> sizes["scenes_per_simulator"], sizes["methods"], sizes["seeds"], round(sizes["epochs"])
        ({'metaworld': 3, 'robosuite': 3}, 3, 3, 1020)
    """
    spec = load_sweep(path)
    settings = spec.settings
    grid = search_grid(settings.experiment, settings.epochs)
    epochs = float(settings.epochs)
    if grid is not None:
        longest = max(grid.epochs)
        epochs = longest + (1.0 - grid.holdout) * len(grid.lrs) * longest
    if len(set(spec.grid.n_demos)) != 1:
        raise ValueError(f"{path}: the estimate costs one demo count, got {spec.grid.n_demos}.")
    return {
        "scenes_per_simulator": dict(Counter(map(_simulator, spec.grid.scenes))),
        "methods": len(spec.grid.methods),
        "seeds": len(spec.grid.seeds),
        "demos": spec.grid.n_demos[0],
        "epochs": epochs,
        "rollouts": settings.n_rollouts,
        "splits": tuple(settings.splits),
    }


def _raw_env(scene_env: Any) -> tuple[Any, Any]:
    """The scene and the simulator's own env inside it (its ``step`` is the raw physics)."""
    scene = scene_env.unwrapped
    raw = getattr(scene, "metaworld_env", None) or scene.robosuite_env
    return scene, raw


RAW_METHODS = ("step", "reset")


def raw_simulator_class(scene_id: str) -> type:
    """The simulator's own env class inside ``scene_id`` (Meta-World's task env, robosuite's)."""
    env = make_scene_env(CollectConfig(scene=scene_id, distractors=4), "id")
    try:
        return type(_raw_env(env)[1])
    finally:
        env.close()


@contextmanager
def raw_simulator_timer(raw_class: type) -> Iterator[dict[str, float]]:
    """While open, accumulates the seconds spent in the simulator's own ``step`` and ``reset``.

    ``raw_class`` (see :func:`raw_simulator_class`) gets a timing wrapper on both methods; they
    are removed on exit. Yields
    ``{"step_s", "steps", "reset_s", "resets"}``, filled as the phase runs. Meta-World's own
    ``reset`` runs its ``reset_model`` twice (hand settling included): that is simulator time.
    """
    spent = {"step_s": 0.0, "steps": 0.0, "reset_s": 0.0, "resets": 0.0}
    originals = {
        name: (getattr(raw_class, name), name in raw_class.__dict__) for name in RAW_METHODS
    }

    def timed(name: str, inner: Any) -> Any:
        def wrapper(self: Any, *args: Any, **kwargs: Any) -> Any:
            start = time.perf_counter()
            try:
                return inner(self, *args, **kwargs)
            finally:
                spent[f"{name}_s"] += time.perf_counter() - start
                spent[f"{name}s"] += 1

        return wrapper

    for name, (inner, _) in originals.items():
        setattr(raw_class, name, timed(name, inner))
    try:
        yield spent
    finally:
        for name, (inner, had_own) in originals.items():
            if had_own:
                setattr(raw_class, name, inner)
            else:
                delattr(raw_class, name)


def optimiser_floor_seconds(config: TrainConfig, demos: Any, batches: int) -> float:
    """Seconds of ``batches`` bare Adam steps on the same policy, batch size and loss."""
    torch.manual_seed(0)
    observation_space, action_space = demos.spaces()
    policy = build_policy(
        get_method(config.method),
        config.head,
        observation_space,
        action_space,
        fit_standardization(demos.observations()),
        state_layout=demos.manifest["state_layout"],
        net_arch=config.net_arch,
    )
    obs = torch.as_tensor(np.concatenate([t.obs[:-1] for t in demos.trajectories]))
    acts = torch.as_tensor(
        policy.scale_action(np.concatenate([t.acts for t in demos.trajectories]))
    ).float()
    optimiser = torch.optim.Adam(policy.parameters(), lr=config.lr)
    generator = torch.Generator().manual_seed(0)
    start = time.perf_counter()
    for _ in range(batches):
        index = torch.randint(0, obs.shape[0], (config.batch_size,), generator=generator)
        predicted = policy._predict(obs[index], deterministic=True)  # the distribution's mode
        loss = 0.5 * ((predicted - acts[index]) ** 2).sum(-1).mean()
        optimiser.zero_grad(set_to_none=True)
        loss.backward()
        optimiser.step()
    return time.perf_counter() - start


def policy_forward_seconds(policy: Any, observation: np.ndarray, calls: int) -> float:
    """Mean seconds of one batched deterministic forward pass.

    The mean, not the median: the phase it is compared with is a wall time that includes every
    pause another process causes, and so must its floor.
    """
    batch = torch.as_tensor(observation)
    times = []
    with torch.no_grad():
        for _ in range(calls):
            start = time.perf_counter()
            policy._predict(batch, deterministic=True)
            times.append(time.perf_counter() - start)
    return float(np.mean(times))


_EVAL_ENVS = 4


def evaluate_split(
    policy: Any,
    config: CollectConfig,
    split: str,
    rollouts: int,
    forward_s: float,
    raw_class: type,
) -> dict[str, Any]:
    """One split's evaluation as the cell runs it, and its floor (simulator time + forwards)."""
    with raw_simulator_timer(raw_class) as raw:
        start = time.perf_counter()
        scores = evaluate_policy_success(
            policy, config, split, rollouts, n_envs=_EVAL_ENVS, progress=False
        )
        seconds = time.perf_counter() - start
    steps = int(sum(outcome["steps"] for outcome in scores["outcomes"]))
    step_s = raw["step_s"] / max(raw["steps"], 1)
    reset_s = raw["reset_s"] / max(raw["resets"], 1)
    vec_steps = int(np.ceil(steps / _EVAL_ENVS))
    floor_s = steps * step_s + rollouts * reset_s + vec_steps * forward_s
    return {
        "seconds": seconds,
        "floor_s": floor_s,
        "ratio": seconds / floor_s,
        "eval_steps": steps,
        "raw_step_ms": step_s * 1e3,
        "raw_reset_ms": reset_s * 1e3,
        "success_rate": scores["success_rate"],
        # A successful episode ends at its first success: its steps are its success step.
        "success_steps": [int(o["steps"]) for o in scores["outcomes"] if o["success"]],
    }


def bench_scene(scene_id: str, args: argparse.Namespace) -> dict[str, Any]:
    """The three phases of one cell and their floors."""
    collect_config = CollectConfig(
        scene=scene_id, distractors=4, n_demos=args.demos, seed=0, progress=False
    )
    raw_class = raw_simulator_class(scene_id)
    with raw_simulator_timer(raw_class) as collect_raw:
        start = time.perf_counter()
        demos = collect_demonstrations(collect_config)
        collect_s = time.perf_counter() - start
    collect_floor = collect_raw["step_s"] + collect_raw["reset_s"]

    batch_size = min(64, demos.n_transitions)
    config = TrainConfig(
        method=args.method, epochs=args.epochs, batch_size=batch_size, progress=False
    )
    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        trained = train_bc(config, demos)
    train_s = time.perf_counter() - start
    batches = int(sum(row["batches"] for row in trained.curve))
    train_floor = optimiser_floor_seconds(config, demos, batches)

    observation = np.repeat(demos.observations()[:1], _EVAL_ENVS, axis=0)
    forward_s = policy_forward_seconds(trained.policy, observation, 300)
    per_split = {
        split: evaluate_split(
            trained.policy, collect_config, split, args.rollouts, forward_s, raw_class
        )
        for split in args.splits
    }
    evaluate_s = sum(result["seconds"] for result in per_split.values())
    evaluate_floor = sum(result["floor_s"] for result in per_split.values())

    phases = {
        "collect": {"seconds": collect_s, "floor_s": collect_floor},
        "train": {"seconds": train_s, "floor_s": train_floor},
        "evaluate": {"seconds": evaluate_s, "floor_s": evaluate_floor},
    }
    for phase in phases.values():
        phase["ratio"] = phase["seconds"] / phase["floor_s"]
    return {
        "phases": phases,
        "demos": args.demos,
        "transitions": demos.n_transitions,
        "attempts": demos.manifest["attempts"],
        "epochs": args.epochs,
        "batches": batches,
        "rollouts": args.rollouts,
        "evaluate_splits": per_split,
        "collect_raw": collect_raw,
        "policy_forward_ms": forward_s * 1e3,
        "per_unit": {
            "collect_s_per_demo": collect_s / args.demos,
            "train_s_per_batch": train_s / batches,
            "evaluate_s_per_rollout": {
                split: result["seconds"] / args.rollouts for split, result in per_split.items()
            },
            "transitions_per_demo": demos.n_transitions / args.demos,
        },
    }


def estimate_paper_sweep(
    per_scene: dict[str, dict[str, Any]],
    sizes: dict[str, Any] | None = None,
    batch_size: int = 64,
) -> dict:
    """Seconds of the paper sweep on one worker, each simulator's tasks costed like its bench.

    Two estimates from the same per-unit costs: the phases as measured, and their floors (the
    same sweep if nothing but physics and optimiser steps took time). ``sizes`` are
    :func:`paper_sweep_sizes` (default: ``paper_privileged.yaml``'s). Each simulator's scenes in
    the sweep are costed at the mean of its benched scenes; a simulator without a benched scene
    is left out of the estimate and named in ``simulators_not_measured``.
    """
    sizes = paper_sweep_sizes() if sizes is None else sizes
    splits = sizes["splits"]
    benched = Counter(map(_simulator, per_scene))
    totals = {"measured": 0.0, "floor": 0.0}
    costed_like_measured: set[str] = set()
    for scene_id, result in per_scene.items():
        simulator = _simulator(scene_id)
        scenes = sizes["scenes_per_simulator"].get(simulator, 0) / benched[simulator]
        unit, phases = result["per_unit"], result["phases"]
        per_rollout = unit["evaluate_s_per_rollout"]
        fallback = float(np.mean(list(per_rollout.values())))
        costed_like_measured |= {split for split in splits if split not in per_rollout}
        eval_s_per_cell = sizes["rollouts"] * sum(
            per_rollout.get(split, fallback) for split in splits
        )
        batches = np.ceil(sizes["demos"] * unit["transitions_per_demo"] / batch_size)
        seeds, methods = sizes["seeds"], sizes["methods"]
        for kind in totals:
            share = {
                name: 1.0 if kind == "measured" else 1.0 / phases[name]["ratio"] for name in phases
            }
            cell_train = sizes["epochs"] * batches * unit["train_s_per_batch"] * share["train"]
            cell_eval = eval_s_per_cell * share["evaluate"]
            collect = sizes["demos"] * unit["collect_s_per_demo"] * share["collect"]  # per seed
            totals[kind] += scenes * seeds * (collect + methods * (cell_train + cell_eval))
    return {
        "one_worker_s": totals["measured"],
        "two_workers_s": totals["measured"] / 2,
        "floor_one_worker_s": totals["floor"],
        "floor_two_workers_s": totals["floor"] / 2,
        "goal_s": 3600,
        "splits": list(splits),
        "splits_not_measured": sorted(costed_like_measured),
        "simulators_not_measured": sorted(set(sizes["scenes_per_simulator"]) - set(benched)),
    }


def _simulator(scene_id: str) -> str:
    """``"metaworld"`` for ``"TransMask/metaworld-pick-place-v0"``."""
    return task_name(scene_id).split("-")[0]


def warm_up(scenes: list[str]) -> dict[str, float]:
    """Pays what a sweep worker pays once per process; returns the seconds of each part.

    The first optimiser imports ``torch._dynamo``; each scene's first build imports its
    simulator and compiles the model (then cached per process); one expert episode warms the
    rest. A sweep worker pays this once, so it is kept out of the per-cell phases.
    """
    seconds = {}
    start = time.perf_counter()
    torch.optim.Adam([torch.zeros(1, requires_grad=True)])
    seconds["first_optimizer"] = time.perf_counter() - start
    for scene_id in scenes:
        start = time.perf_counter()
        config = CollectConfig(scene=scene_id, distractors=4, n_demos=1, seed=10**6, progress=False)
        collect_demonstrations(config)
        seconds[scene_id] = time.perf_counter() - start
    return seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--scenes", nargs="+", default=list(SCENES))
    parser.add_argument("--demos", type=int, default=20)
    parser.add_argument("--epochs", type=int, default=30)
    parser.add_argument("--rollouts", type=int, default=20)
    parser.add_argument("--method", default="transmask")
    parser.add_argument("--out", type=Path, default=OUT, help=f"JSON to merge into ({OUT.name})")
    parser.add_argument(
        "--label", default="", help="kept beside the method in the JSON key, e.g. before / after"
    )
    sizes = paper_sweep_sizes()
    parser.add_argument("--splits", nargs="+", default=list(sizes["splits"]))
    args = parser.parse_args()
    torch.set_num_threads(1)
    warmup_s = warm_up(args.scenes)
    print(
        "paid once per worker process (timed apart): "
        + ", ".join(f"{name} {seconds:.1f} s" for name, seconds in warmup_s.items())
    )
    per_scene = {}
    for scene_id in args.scenes:
        result = bench_scene(scene_id, args)
        per_scene[scene_id] = result
        print(f"{scene_id}: {args.demos} demos, {args.epochs} epochs, {args.rollouts} rollouts")
        for name, phase in result["phases"].items():
            flag = "ok" if phase["ratio"] <= GOAL else f"over the {GOAL}x goal"
            print(
                f"  {name:9s} {phase['seconds']:8.2f} s   floor {phase['floor_s']:8.2f} s   "
                f"ratio {phase['ratio']:5.2f}x  ({flag})"
            )
        for split, split_result in result["evaluate_splits"].items():
            print(
                f"    {split:13s} {split_result['seconds']:8.2f} s   floor "
                f"{split_result['floor_s']:8.2f} s   ratio {split_result['ratio']:5.2f}x   "
                f"success {split_result['success_rate']:.2f}"
            )
    estimate = estimate_paper_sweep(per_scene, sizes)
    print(
        "paper_privileged.yaml estimate: "
        f"{estimate['one_worker_s'] / 60:.0f} min on one worker, "
        f"{estimate['two_workers_s'] / 60:.0f} min on two (goal 60 min); its floor "
        f"{estimate['floor_two_workers_s'] / 60:.0f} min on two"
        + (
            f" (splits costed at the measured mean: {', '.join(estimate['splits_not_measured'])})"
            if estimate["splits_not_measured"]
            else ""
        )
        + (
            f" (not costed, no scene benched: {', '.join(estimate['simulators_not_measured'])})"
            if estimate["simulators_not_measured"]
            else ""
        )
    )
    write_results(
        args.out,
        f"{args.method} {args.label}".strip(),
        {
            "scenes": per_scene,
            "paper_sweep_estimate": estimate,
            "warmup_s": warmup_s,
            "args": {
                key: str(value) if isinstance(value, Path) else value
                for key, value in vars(args).items()
            },
            "machine": platform.platform(),
            "note": "shared machine: compare ratios measured in the same run, not absolute times",
        },
    )


if __name__ == "__main__":
    main()
