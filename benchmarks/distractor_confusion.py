"""Which distractor placement confuses plain BC: ``id`` vs ``ood-distractors`` per task.

For every task and placement, trains plain BC (the library's pipeline,
:func:`~transmask_gym.training.experiment.run_experiment`, method ``bc``, head ``mlp``) and
evaluates it, with the scripted expert on the same episodes, on ``id`` and ``ood-distractors``.
One small JSON per run goes to ``benchmarks/results/confusion/<task>__<placement>.json``
(written atomically; runs already there are skipped, so the script resumes); the policy and the
demonstration cache stay in ``--work`` (untracked). A table of all stored runs is printed last.

Placements: the range tasks' ``distractor_placement`` values (``region``, ``near-target``,
``near-path``, or ``preset``, which runs the task's preset placement and count of
:func:`~transmask_gym.scenes.metaworld.placement.distractor_preset`, and stores the record under
the placement it resolved to); ``disc`` for the hand-wired tasks (pick-place, push, dial-turn,
reach), which draw their distractors in the target's own disc. A pair that does not apply
(``disc`` on a range task or the reverse), or one whose distractors do not fit beside the
task (``SpawnError``), is skipped with a note.

Variations: ``--distractors``, ``--n-demos`` and ``--lookalike`` (hand-wired tasks only) away
from the defaults (4, 50, off) add a suffix to the record's name, e.g.
``handle-press-v3__near-target__d8__n10.json`` (``variation_suffix``); the defaults keep the
plain name.

``--shift-only`` trains nothing: per task and placement it resets the ``ood-distractors`` scene
``--resets`` times and prints the share of distractor starts outside the ID rectangle (how far
the split really moves them out of what the demonstrations saw).

    OMP_NUM_THREADS=1 uv run python benchmarks/distractor_confusion.py \
        --tasks push-back-v3 sweep-v3 --placements region near-target \
        --epochs 100 --n-rollouts 20 --seed 0
    OMP_NUM_THREADS=1 uv run python benchmarks/distractor_confusion.py \
        --tasks handle-press-v3 --placements near-target --distractors 8 --n-demos 10
    OMP_NUM_THREADS=1 uv run python benchmarks/distractor_confusion.py \
        --tasks push-v3 --placements disc --lookalike
    OMP_NUM_THREADS=1 uv run python benchmarks/distractor_confusion.py --shift-only
    OMP_NUM_THREADS=1 uv run python benchmarks/distractor_confusion.py --correlation --resets 200

``--correlation`` trains nothing either: for every (task, placement) of the stored records it
resets the ``id`` scene ``--resets`` times and measures how much the distractors' starts tell
about the target's and goal's (:func:`correlation`), into ``correlation/distractors.json``
beside the records; the confusion table shows it as ``proxy R2``.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from transmask_gym.atomic import atomic_write_json
from transmask_gym.scenes.keepout import DistractorRegion
from transmask_gym.scenes.metaworld.placement import DISC, distractor_preset
from transmask_gym.scenes.metaworld.scene import MetaWorldScene
from transmask_gym.scenes.metaworld.tasks import get_task
from transmask_gym.scenes.sampling import SpawnError
from transmask_gym.sweep.tables import DISTRACTOR_PROXY_FILE
from transmask_gym.training.experiment import ExperimentConfig, run_experiment

RESULTS = Path(__file__).parent / "results" / "confusion"
WORK = Path(__file__).parent / "out" / "confusion"
SPLITS = ("id", "ood-distractors")
DEFAULT_DISTRACTORS = 4
DEFAULT_N_DEMOS = 50
TASKS = (
    "push-back-v3",
    "sweep-v3",
    "coffee-push-v3",
    "plate-slide-v3",
    "basketball-v3",
    "pick-place-wall-v3",
    "hammer-v3",
    "button-press-topdown-v3",
)


def variation_suffix(distractors: int, n_demos: int, lookalike: bool) -> str:
    """The record name's suffix for settings away from the defaults (``""`` at the defaults).

    Example:
        >>> variation_suffix(8, 10, False), variation_suffix(4, 50, True)
        ('__d8__n10', '__lookalike')
        >>> variation_suffix(4, 50, False) == ""
        True
    """
    parts = []
    if distractors != DEFAULT_DISTRACTORS:
        parts.append(f"d{distractors}")
    if n_demos != DEFAULT_N_DEMOS:
        parts.append(f"n{n_demos}")
    if lookalike:
        parts.append("lookalike")
    return "".join(f"__{part}" for part in parts)


def record_path(
    results: Path,
    task: str,
    placement: str,
    distractors: int = DEFAULT_DISTRACTORS,
    n_demos: int = DEFAULT_N_DEMOS,
    lookalike: bool = False,
) -> Path:
    """Where the record of one (task, placement, variation) run is stored."""
    suffix = variation_suffix(distractors, n_demos, lookalike)
    return results / f"{task}__{placement}{suffix}.json"


def applies(task: str, placement: str) -> bool:
    """Whether ``placement`` is one ``task`` offers (``disc`` for the hand-wired tasks only)."""
    return (get_task(task).spawn == "range") == (placement != DISC)


def cell_config(
    task: str, placement: str, args: argparse.Namespace, distractors: int
) -> ExperimentConfig:
    """The experiment cell of one (task, placement) run with ``distractors`` distractors."""
    return ExperimentConfig(
        scene=f"TransMask/metaworld-{task.removesuffix('-v3')}-v0",
        distractors=distractors,
        lookalike=args.lookalike,
        scene_kwargs={} if placement == DISC else {"distractor_placement": placement},
        method="bc",
        head="mlp",
        n_demos=args.n_demos,
        seed=args.seed,
        epochs=args.epochs,
        n_rollouts=args.n_rollouts,
        splits=SPLITS,
        n_envs=args.n_envs,
        expert_ceiling=True,
        progress=False,
        cache_dir=str(args.work / "cache"),
    )


def compact(task: str, placement: str, result: dict[str, Any]) -> dict[str, Any]:
    """The stored record: config, per-split BC and expert success, outcomes and timings."""
    expert = result.get("expert") or {}
    config = result["config"]
    return {
        "task": task,
        "placement": placement,
        "variation": {
            "distractors": config["distractors"],
            "n_demos": config["n_demos"],
            "lookalike": config["lookalike"],
        },
        "config": config,
        "bc": {
            split: {
                "success_rate": value["success_rate"],
                "successes": value["successes"],
                "episodes": value["episodes"],
                "outcomes": value.get("outcomes"),
            }
            for split, value in result["splits"].items()
        },
        "expert": {split: value["success_rate"] for split, value in expert.items()},
        "demos": {key: result["demos"].get(key) for key in ("attempts", "n_transitions")},
        "train": result.get("train"),
        "versions": result.get("versions"),
        "wall_time_s": result["wall_time_s"],
    }


def table(results: Path) -> str:
    """A markdown table of every stored record: expert id, BC id / ood-distractors, drop."""
    lines = [
        "| task | placement | variation | expert id | expert ood-d | bc id | bc ood-d | drop |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for path in sorted(results.glob("*.json")):
        record = json.loads(path.read_text())
        bc, expert = record["bc"], record["expert"]
        bc_id, bc_ood = bc["id"]["success_rate"], bc["ood-distractors"]["success_rate"]
        config = record["config"]
        varied = variation_suffix(
            config["distractors"], config["n_demos"], config["lookalike"]
        ).strip("_")
        lines.append(
            f"| {record['task']} | {record['placement']} | {varied.replace('__', ' ') or '-'} "
            f"| {expert.get('id', float('nan')):.2f} "
            f"| {expert.get('ood-distractors', float('nan')):.2f} | {bc_id:.2f} | {bc_ood:.2f} "
            f"| {bc_id - bc_ood:+.2f} |"
        )
    return "\n".join(lines)


def distractor_starts(task: str, placement: str, split: str, resets: int) -> np.ndarray:
    """``(resets * 4, 2)`` distractor starts of ``split`` over seeds ``0..resets-1``."""
    env = MetaWorldScene(task, split=split, distractor_placement=placement)
    starts = []
    for seed in range(resets):
        env.reset(seed=seed)
        assert env.placement is not None
        starts.append(env.placement.distractors_xy)
    env.close()
    return np.concatenate(starts)


def shift(task: str, placement: str, resets: int) -> dict[str, float]:
    """How far ``ood-distractors`` moves the distractors from their ID starts.

    Returns:
        ``outside``: the share of OOD starts outside the ID starts' bounding box; ``beyond_2sd``:
        the share more than 2 ID standard deviations from the ID mean in x or y (the units the
        policy's normalised input sees); ``area_ratio``: ID / OOD rectangle area.
    """
    inside = distractor_starts(task, placement, "id", resets)
    moved = distractor_starts(task, placement, "ood-distractors", resets)
    low, high = inside.min(axis=0), inside.max(axis=0)
    z = np.abs(moved - inside.mean(axis=0)) / inside.std(axis=0)
    inner = MetaWorldScene(task, distractors=0, distractor_placement=placement).distractor_region
    outer = MetaWorldScene(
        task, split="ood-distractors", distractors=0, distractor_placement=placement
    ).distractor_region
    assert inner is not None and outer is not None
    return {
        "outside": float(np.mean(np.any((moved < low) | (moved > high), axis=1))),
        "beyond_2sd": float(np.mean(np.any(z > 2.0, axis=1))),
        "area_ratio": area(inner) / area(outer),
    }


def id_starts(task: str, placement: str, resets: int) -> tuple[np.ndarray, np.ndarray]:
    """ID starts over seeds ``0..resets-1`` (``placement`` :data:`DISC`: a hand-wired task).

    Returns:
        The target's and goal's xy ``(resets, 4)`` and the distractors' ``(resets, 8)``.
    """
    env = MetaWorldScene(
        task, split="id", distractor_placement=None if placement == DISC else placement
    )
    task_xy, distractor_xy = [], []
    for seed in range(resets):
        env.reset(seed=seed)
        placed = env.placement
        assert placed is not None
        goal = np.zeros(2) if placed.goal_xyz is None else np.asarray(placed.goal_xyz)[:2]
        task_xy.append(np.concatenate((placed.target_xy, goal)))
        distractor_xy.append(np.asarray(placed.distractors_xy).ravel())
    env.close()
    return np.asarray(task_xy), np.asarray(distractor_xy)


def correlation(task: str, placement: str, resets: int) -> dict[str, float]:
    """How much the distractors' ID starts tell about where the target and goal start.

    The scene draws the distractors outside the keep-out of the objects it has placed, so their
    starts can depend on the target's: a policy may then read a distractor as a proxy for it,
    and lose it when ``ood-target`` or ``ood-distractors`` breaks the link.

    Returns:
        ``max_abs_corr``: the largest |Pearson correlation| between a distractor coordinate and
        the target's or goal's x or y; ``r2_target``: the adjusted R^2 of a linear fit of the
        target's x and y (the mean of the two) on every distractor coordinate.
    """
    task_xy, distractor_xy = id_starts(task, placement, resets)
    moving = task_xy.std(axis=0) > 1e-9
    if not moving.any():
        return {"max_abs_corr": 0.0, "r2_target": 0.0, "resets": resets}
    corr = np.corrcoef(np.concatenate((task_xy[:, moving], distractor_xy), axis=1), rowvar=False)
    block = corr[: moving.sum(), moving.sum() :]
    design = np.column_stack((np.ones(resets), distractor_xy))
    r2 = []
    for column in range(2):
        target = task_xy[:, column]
        if target.std() <= 1e-9:
            continue
        fitted = design @ np.linalg.lstsq(design, target, rcond=None)[0]
        plain = 1.0 - np.sum((target - fitted) ** 2) / np.sum((target - target.mean()) ** 2)
        regressors = design.shape[1] - 1
        r2.append(1.0 - (1.0 - plain) * (resets - 1) / (resets - regressors - 1))
    return {
        "max_abs_corr": float(np.nanmax(np.abs(block))),
        "r2_target": float(np.mean(r2)) if r2 else 0.0,
        "resets": resets,
    }


def area(region: DistractorRegion) -> float:
    """The rectangle's area in square metres."""
    return float(np.prod(np.subtract(region.high, region.low)))


def write_correlations(results: Path, resets: int) -> None:
    """:func:`correlation` for every (task, placement) of the stored records, into one JSON."""
    records = [json.loads(path.read_text()) for path in sorted(results.glob("*.json"))]
    pairs = sorted({(record["task"], record["placement"]) for record in records})
    path = results / DISTRACTOR_PROXY_FILE
    kept: dict[str, Any] = json.loads(path.read_text()) if path.is_file() else {}
    found: dict[str, dict[str, float]] = dict(kept["pairs"]) if kept.get("resets") == resets else {}
    for task, placement in pairs:
        if f"{task}__{placement}" in found:  # measured before, at the same number of resets
            continue
        found[f"{task}__{placement}"] = correlation(task, placement, resets)
        print(task, placement, found[f"{task}__{placement}"], flush=True)
    atomic_write_json(path, {"resets": resets, "pairs": dict(sorted(found.items()))})


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", nargs="+", default=list(TASKS))
    parser.add_argument("--placements", nargs="+", default=["region", "near-target"])
    parser.add_argument("--distractors", type=int, default=None, help="default: 4 (preset: its)")
    parser.add_argument("--n-demos", type=int, default=DEFAULT_N_DEMOS)
    parser.add_argument("--lookalike", action="store_true", help="hand-wired tasks only")
    parser.add_argument("--epochs", type=int, default=100)
    parser.add_argument("--n-rollouts", type=int, default=20)
    parser.add_argument("--n-envs", type=int, default=4)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--results", type=Path, default=RESULTS)
    parser.add_argument("--work", type=Path, default=WORK)
    parser.add_argument("--shift-only", action="store_true")
    parser.add_argument("--resets", type=int, default=25)
    parser.add_argument(
        "--correlation",
        action="store_true",
        help="train nothing: how much the distractors' ID starts tell about the target's, per "
        f"stored record's task and placement, into {DISTRACTOR_PROXY_FILE}",
    )
    args = parser.parse_args()
    if args.correlation:
        write_correlations(args.results, args.resets)
        return
    if args.shift_only:
        print("| task | placement | OOD starts outside ID box | beyond 2 ID sd | ID/OOD area |")
        print("|---|---|---|---|---|")
        for task in args.tasks:
            for placement in args.placements:
                try:
                    moved = shift(task, placement, args.resets)
                except SpawnError:  # the placement leaves no room beside this task
                    print(f"| {task} | {placement} | does not fit | |", flush=True)
                    continue
                print(
                    f"| {task} | {placement} | {moved['outside']:.2f} | "
                    f"{moved['beyond_2sd']:.2f} | {moved['area_ratio']:.2f} |",
                    flush=True,
                )
        return
    for task in args.tasks:
        for asked in args.placements:
            placement, distractors = asked, args.distractors
            if asked == "preset":
                preset = distractor_preset(task)
                placement = preset.placement if get_task(task).spawn == "range" else DISC
                distractors = distractors if distractors is not None else preset.distractors
            distractors = DEFAULT_DISTRACTORS if distractors is None else distractors
            if not applies(task, placement):
                print(f"{task} {placement}: skipped (disc is for the hand-wired tasks only)")
                continue
            path = record_path(
                args.results, task, placement, distractors, args.n_demos, args.lookalike
            )
            if path.exists():
                continue
            started = time.perf_counter()
            config = cell_config(task, placement, args, distractors)
            try:
                result = run_experiment(config, args.work / path.stem)
            except SpawnError as error:  # the placement leaves this task too little room
                print(f"{task} {placement}: does not fit ({error})", flush=True)
                continue
            record = compact(task, placement, result)
            atomic_write_json(path, record)
            rates = {split: value["success_rate"] for split, value in record["bc"].items()}
            print(
                f"{task} {placement}: bc {rates} expert {record['expert']} "
                f"{time.perf_counter() - started:.0f}s",
                flush=True,
            )
    print(table(args.results))


if __name__ == "__main__":
    main()
