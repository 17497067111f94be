"""Fills the tracked results store: runs the sweeps of ``benchmarks/queue.yaml`` in order.

    python benchmarks/run_queue.py --budget 2h [--workers 1] [--no-reproduce]

Each sweep resumes from its store (``benchmarks/results/<name>/``) and claims its cells, so this
can run in the background on several machines sharing the checkout; it starts no cell once the
budget is spent (running cells finish). Commit ``benchmarks/results/`` at every stop.

Before a sweep runs, the records of its store that a code change left stale are checked by
re-running one sample per group (:func:`~transmask_gym.sweep.reproduce.reproduce_stale`): a
group whose sample reproduces is re-stamped instead of run again cell by cell. That needs the
package committed; with uncommitted changes the check is skipped (and said so) and the sweep
runs the stale cells again.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import yaml

from transmask_gym.sweep.commands import parse_duration
from transmask_gym.sweep.reproduce import Reproduction, plan_reproduction, reproduce_stale
from transmask_gym.sweep.runner import run_sweep
from transmask_gym.sweep.spec import load_sweep

ROOT = Path(__file__).resolve().parents[1]
QUEUE = ROOT / "benchmarks" / "queue.yaml"


def main() -> int:
    """Runs the queue within the budget; returns 1 when a cell failed."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--budget", required=True, help="e.g. 2h, 90m, 600s")
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--queue", type=Path, default=QUEUE)
    parser.add_argument(
        "--no-reproduce", action="store_true", help="run stale cells again without the sample check"
    )
    args = parser.parse_args()
    deadline = time.monotonic() + parse_duration(args.budget)
    failed = False
    for entry in yaml.safe_load(args.queue.read_text()):
        left = deadline - time.monotonic()
        if left <= 0:
            break
        spec = load_sweep(ROOT / entry["file"], entry.get("set", []))
        store = ROOT / "benchmarks" / "results" / spec.name
        if not args.no_reproduce and store.is_dir() and plan_reproduction(spec, store):
            name = spec.name

            def report(result: Reproduction, name: str = name) -> None:
                print(f"{name}: {result.describe()}", flush=True)

            try:
                reproduce_stale(spec, store, budget_s=left, on_result=report)
            except ValueError as error:  # uncommitted changes: the sweep runs them again
                print(f"{spec.name}: stale records not checked: {error}", flush=True)
            left = deadline - time.monotonic()
            if left <= 0:
                break
        summary = run_sweep(
            spec,
            ROOT / "results" / spec.name,
            store=store,
            workers=args.workers,
            budget_s=left,
            progress=False,
            on_outcome=lambda o: print(
                f"{o.cell_id}: {'done' if o.ok else 'FAILED ' + o.error} ({o.wall_time_s:.0f} s)",
                flush=True,
            ),
        )
        print(f"{spec.name}: {summary.describe()}", flush=True)
        failed |= summary.failed > 0
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
