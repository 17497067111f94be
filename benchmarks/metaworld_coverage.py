"""Meta-World coverage: the scripted expert's success per MT50 task, and the scene's step cost.

Usage:
    uv run python benchmarks/metaworld_coverage.py [--episodes 50] [--tasks push-v3,...]
        [--write-coverage] [--resume] [--no-timing] [--out FILE] [--resume-from A.json,B.json]

On a shared machine the tasks can be split over processes (``--tasks`` and ``--out`` per shard,
``--no-timing``), then one run with ``--resume-from`` the shards' files measures nothing new and
writes the merged JSON, the table, the coverage file and the step-time ratios.

Per task (every MT50 task by default), on the TransMask scene (``MetaWorldScene``: the hand-wired
disc scenes for pick-place / push / dial-turn / reach, Meta-World's own ranges for the others),
Meta-World's scripted policy acting on the privileged state runs ``--episodes`` seeded episodes
(seeds 0..N-1 for ID, 100000.. for OOD) in four conditions: 0 and 4 distractors, ``id`` and
``ood`` split. An episode stops at the first success or after ``--horizon`` steps (Meta-World's
500). A task is covered when its ID success with 4 distractors is at least 90 %.

Per task family (the first task of each, :func:`~transmask_gym.scenes.metaworld.mt50.task_family`)
it also times ``step`` of the scene with 4 distractors against Meta-World's own env of the same
task (``metaworld.MT1``), with the same seeded random actions, in alternating rounds (the
baseline measured in the same run), and prints the ratio.

Outputs: ``benchmarks/out/metaworld_coverage.json`` (written after every task, atomically;
``--resume`` skips tasks already there), ``benchmarks/out/metaworld_coverage.md`` (the table,
beside the JSON),
and with ``--write-coverage`` the checked-in ``transmask_gym/scenes/metaworld/coverage.json``
that the registry reads.
"""

from __future__ import annotations

import argparse
import json
import platform
import time
import warnings
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks._timing import interleaved, write_results
from benchmarks.scene_overhead import make_raw_metaworld, ratio, step_batch
from transmask_gym.atomic import atomic_write_json, atomic_write_text
from transmask_gym.scenes.metaworld.coverage import COVERAGE_FILE, COVERAGE_THRESHOLD
from transmask_gym.scenes.metaworld.mt50 import MT50_TASKS, task_family

OUT = Path(__file__).parent / "out" / "metaworld_coverage.json"
CONDITIONS = (("id", 4), ("id", 0), ("ood", 4), ("ood", 0))
SEED_BASE = {"id": 0, "ood": 100_000}


def run_condition(
    task: str, split: str, distractors: int, episodes: int, horizon: int
) -> dict[str, Any]:
    """The expert's success rate on one task, split and distractor count."""
    from transmask_gym.experts.metaworld import make_metaworld_expert
    from transmask_gym.scenes.metaworld.scene import MetaWorldScene

    start = time.perf_counter()
    try:
        env = MetaWorldScene(task, split=split, distractors=distractors)
    except ValueError as error:  # SpawnError included: the scene cannot be built
        return {"success_rate": None, "episodes": 0, "error": f"{type(error).__name__}: {error}"}
    expert = make_metaworld_expert(env)
    successes, lengths = [], []
    for episode in range(episodes):
        obs, _ = env.reset(seed=SEED_BASE[split] + episode)
        expert.reset()
        success, steps = False, 0
        while steps < horizon and not success:
            obs, _, _, _, info = env.step(expert(obs))
            steps += 1
            success = bool(info["success"])
        successes.append(success)
        lengths.append(steps)
    env.close()
    return {
        "success_rate": float(np.mean(successes)),
        "episodes": episodes,
        "mean_steps": float(np.mean(lengths)),
        "seconds": time.perf_counter() - start,
    }


def step_ratio(task: str, rounds: int, steps: int) -> dict[str, Any]:
    """Step time of the scene with 4 distractors against Meta-World's own env (same actions)."""
    from transmask_gym.scenes.metaworld.scene import MetaWorldScene

    actions = np.random.default_rng(0).uniform(-1.0, 1.0, size=(steps, 4)).astype(np.float32)
    raw = make_raw_metaworld(task)
    scene = MetaWorldScene(task, distractors=4)
    scene.reset(seed=0)
    timings = interleaved(
        rounds,
        {"raw": partial(step_batch, raw, actions), "scene": partial(step_batch, scene, actions)},
    )
    raw.close()
    scene.close()
    return {
        "task": task,
        "step": {name: timing.to_dict() for name, timing in timings.items()},
        "step_ratio": ratio(timings["scene"], timings["raw"]),
    }


def coverage_record(task: str, result: dict[str, Any]) -> dict[str, Any]:
    """The checked-in record of one task: covered or not, and why."""
    condition = result["conditions"]["id-4"]
    rate = condition["success_rate"]
    if rate is None:
        reason = f"the scene with 4 distractors cannot be built ({condition['error']})"
    elif rate < COVERAGE_THRESHOLD:
        reason = (
            f"its scripted expert succeeds in {rate:.0%} of {condition['episodes']} ID episodes "
            f"with 4 distractors (>= {COVERAGE_THRESHOLD:.0%} needed)"
        )
    else:
        reason = ""
    return {
        "covered": rate is not None and rate >= COVERAGE_THRESHOLD,
        "id_success": rate,
        "episodes": condition["episodes"],
        "reason": reason,
    }


def markdown_table(results: dict[str, Any]) -> str:
    """The coverage table: success per condition, covered mark."""

    def cell(condition: dict[str, Any]) -> str:
        rate = condition["success_rate"]
        return "n/a" if rate is None else f"{rate:.2f}"

    lines = [
        "| task | family | ID, 0 distr. | ID, 4 distr. | OOD, 0 distr. | OOD, 4 distr. | covered |",
        "|---|---|---|---|---|---|---|",
    ]
    for task in MT50_TASKS:
        if task not in results:
            continue
        conditions = results[task]["conditions"]
        record = coverage_record(task, results[task])
        lines.append(
            f"| {task} | {task_family(task)} | {cell(conditions['id-0'])} | "
            f"{cell(conditions['id-4'])} | {cell(conditions['ood-0'])} | "
            f"{cell(conditions['ood-4'])} | {'yes' if record['covered'] else 'no'} |"
        )
    return "\n".join(lines) + "\n"


def write_coverage(results: dict[str, Any], episodes: int) -> None:
    """Writes the checked-in coverage file the registry reads (every measured task)."""
    payload = {
        "generated_by": "benchmarks/metaworld_coverage.py --write-coverage",
        "threshold": COVERAGE_THRESHOLD,
        "episodes": episodes,
        "horizon": results["_meta"]["horizon"],
        "tasks": {
            task: coverage_record(task, results[task]) for task in MT50_TASKS if task in results
        },
    }
    atomic_write_json(COVERAGE_FILE, payload)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--horizon", type=int, default=500)
    parser.add_argument("--tasks", default=",".join(MT50_TASKS))
    parser.add_argument("--resume", action="store_true", help="skip tasks already in the JSON")
    parser.add_argument("--out", type=Path, default=OUT, help="the JSON results file")
    parser.add_argument(
        "--resume-from", default="", help="comma-separated result files whose tasks are kept"
    )
    parser.add_argument("--write-coverage", action="store_true")
    parser.add_argument("--no-timing", action="store_true", help="skip the step-time ratios")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--steps-per-round", type=int, default=200)
    args = parser.parse_args()
    warnings.filterwarnings("ignore", message=".*Constant\\(s\\) may be too high.*")
    tasks = [task.strip() for task in args.tasks.split(",") if task.strip()]
    unknown = sorted(set(tasks) - set(MT50_TASKS))
    if unknown:
        raise SystemExit(f"Unknown tasks {unknown}; MT50 tasks: {list(MT50_TASKS)}.")
    results: dict[str, Any] = {}
    sources = [Path(name) for name in args.resume_from.split(",") if name.strip()]
    if args.resume:
        sources.insert(0, args.out)
    for source in sources:
        if source.is_file():
            results.update(json.loads(source.read_text()).get("coverage", {}))
    results["_meta"] = {
        "episodes": args.episodes,
        "horizon": args.horizon,
        "machine": platform.platform(),
        "threshold": COVERAGE_THRESHOLD,
    }
    for task in tasks:
        if task in results and results[task].get("episodes") == args.episodes:
            continue
        conditions = {
            f"{split}-{count}": run_condition(task, split, count, args.episodes, args.horizon)
            for split, count in CONDITIONS
        }
        results[task] = {"episodes": args.episodes, "conditions": conditions}
        rates = {name: condition["success_rate"] for name, condition in conditions.items()}
        print(f"{task}: {rates}", flush=True)
        write_results(args.out, "coverage", results)
    measured = {task: results[task] for task in MT50_TASKS if task in results}
    table = markdown_table(measured)
    atomic_write_text(args.out.with_suffix(".md"), table)
    print(table)
    covered = [task for task in measured if coverage_record(task, measured[task])["covered"]]
    print(f"covered: {len(covered)} of {len(measured)} measured tasks")
    if args.write_coverage:
        write_coverage(results, args.episodes)
        print(f"wrote {COVERAGE_FILE}")
    if args.no_timing:
        return
    families: dict[str, str] = {}
    for task in tasks:
        families.setdefault(task_family(task), task)
    ratios = {}
    for family, task in families.items():
        ratios[family] = step_ratio(task, args.rounds, args.steps_per_round)
        print(f"step ratio {family} ({task}): {ratios[family]['step_ratio']:.2f}x", flush=True)
        write_results(args.out, "step_ratio", ratios)


if __name__ == "__main__":
    main()
