"""When do successful episodes succeed? The success-time distribution and the horizon it needs.

A failing episode runs the scene's whole horizon, so on robosuite most of a cell's evaluation
is spent on failures; the horizon only needs to be long enough for the episodes that will
succeed. Per scene this reads the success step of every successful episode

- of the scripted expert, measured here (``--episodes`` per split, at the scene's horizon), and
- of every trained policy in the tracked results stores (``benchmarks/results/*/cells/*.json``:
  each record keeps every episode's success and step),

and reports the distribution (quantiles, max) and the smallest horizon that keeps at least
``--keep`` (default 99.5 %) of the eventual successes, with the share of successes the current
horizon would have kept. Written as JSON (``--out``).

    python benchmarks/success_horizons.py --scenes TransMask/robosuite-lift-v0 --episodes 50
    python benchmarks/success_horizons.py --episodes 0 --scenes ...  # the stored records only

With the records it also reports the share of the stored policy episodes' steps that the
shorter horizon would not have run (failing episodes run the whole horizon).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

from transmask_gym.atomic import atomic_write_json

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_OUT = ROOT / "benchmarks" / "results" / "speed" / "success_horizons.json"


def horizon_keeping(steps: list[int], keep: float) -> int | None:
    """The smallest horizon ``h`` with at least ``keep`` of ``steps`` at or below it."""
    if not steps:
        return None
    ordered = sorted(steps)
    return int(ordered[max(0, math.ceil(keep * len(ordered)) - 1)])


def stored_episodes(results_root: Path) -> dict[str, list[tuple[str, bool, int]]]:
    """Scene -> ``(method, success, steps)`` of every stored policy episode, from the records."""
    found: dict[str, list[tuple[str, bool, int]]] = defaultdict(list)
    for path in sorted(results_root.glob("*/cells/*.json")):
        record = json.loads(path.read_text())
        config = record.get("config") or {}
        scene, method = str(config.get("scene")), str(config.get("method"))
        for scores in (record.get("splits") or {}).values():
            detail = scores.get("episodes_detail") if isinstance(scores, dict) else None
            if detail:
                found[scene] += [
                    (method, bool(success), int(step))
                    for success, step in zip(detail["success"], detail["steps"], strict=True)
                ]
    return found


def success_steps_by_method(episodes: list[tuple[str, bool, int]]) -> dict[str, list[int]]:
    """Source (``policy:<method>``) -> the success steps of one scene's stored episodes."""
    found: dict[str, list[int]] = defaultdict(list)
    for method, success, step in episodes:
        if success:
            found[f"policy:{method}"].append(step)
    return found


def evaluation_steps_saved(episode_steps: list[int], horizon: int | None) -> float | None:
    """The share of the stored episodes' steps that ``horizon`` would not have run.

    A failing episode runs the whole current horizon, so this is mostly what a shorter horizon
    saves on the failures (a success later than ``horizon`` is cut too, and counted as dropped
    by ``share_within_current_horizon`` of the new horizon).
    """
    if not episode_steps or horizon is None:
        return None
    array = np.asarray(episode_steps)
    return float(np.maximum(array - horizon, 0).sum() / array.sum())


def expert_success_steps(scene: str, splits: list[str], episodes: int, seed: int) -> list[int]:
    """The expert's success steps on ``splits`` (``episodes`` each), at the scene's horizon."""
    from transmask_gym.data.scene_config import SceneConfig
    from transmask_gym.training.ceiling import evaluate_expert_success

    steps: list[int] = []
    for split in splits:
        scores = evaluate_expert_success(SceneConfig(scene=scene), split, episodes, seed=seed)
        steps += [int(o["steps"]) for o in scores["outcomes"] if o["success"]]
    return steps


def summarize(steps: list[int], horizon: int | None, keep: float) -> dict[str, object]:
    """Quantiles, the horizon that keeps ``keep`` of them and the share the current one keeps."""
    if not steps:
        return {"successes": 0}
    array = np.asarray(steps)
    return {
        "successes": len(steps),
        "quantiles": {f"p{q}": float(np.percentile(array, q)) for q in (50, 90, 99, 99.5)},
        "max": int(array.max()),
        f"horizon_keeping_{keep}": horizon_keeping(steps, keep),
        "share_within_current_horizon": None
        if horizon is None
        else float(np.mean(array <= horizon)),
    }


def main() -> None:
    """Measures and writes the JSON."""
    from transmask_gym.scenes import scene_specs

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", nargs="+", default=["TransMask/robosuite-lift-v0"])
    parser.add_argument("--splits", nargs="+", default=["id", "ood"])
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--keep", type=float, default=0.995)
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = parser.parse_args()
    specs = scene_specs()
    stored = stored_episodes(ROOT / "benchmarks" / "results")
    report: dict[str, object] = {
        "benchmark": "success_horizons",
        "episodes_per_split": args.episodes,
        "splits": args.splits,
        "seed": args.seed,
        "keep": args.keep,
        "scenes": {},
    }
    for scene in args.scenes:
        horizon = specs[scene].max_episode_steps
        start = time.perf_counter()
        expert = (
            expert_success_steps(scene, args.splits, args.episodes, args.seed)
            if args.episodes
            else []
        )
        episodes = stored.get(scene, [])
        sources = {"expert": expert, **success_steps_by_method(episodes)}
        everything = [step for steps in sources.values() for step in steps]
        summary = summarize(everything, horizon, args.keep)
        shorter = summary.get(f"horizon_keeping_{args.keep}")
        report["scenes"][scene] = {  # type: ignore[index]
            "current_horizon": horizon,
            "expert_seconds": round(time.perf_counter() - start, 2),
            "all": summary,
            "stored_policy_episodes": len(episodes),
            "stored_steps_saved_at_that_horizon": evaluation_steps_saved(
                [step for _, _, step in episodes], shorter if isinstance(shorter, int) else None
            ),
            **{name: summarize(steps, horizon, args.keep) for name, steps in sources.items()},
        }
        print(scene, json.dumps(report["scenes"][scene]["all"]))  # type: ignore[index]
    atomic_write_json(args.out, report)
    print(f"-> {args.out}")


if __name__ == "__main__":
    main()
