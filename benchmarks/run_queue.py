"""Fills the tracked results store: runs the sweeps of ``benchmarks/queue.yaml`` in order.

    python benchmarks/run_queue.py --budget 2h [--workers 1]

Each sweep resumes from its store (``benchmarks/results/<name>/``) and claims its cells, so this
can run in the background on several machines sharing the checkout; it starts no cell once the
budget is spent (running cells finish). Commit ``benchmarks/results/`` at every stop.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import yaml

from transmask_gym.sweep.commands import parse_duration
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
    args = parser.parse_args()
    deadline = time.monotonic() + parse_duration(args.budget)
    failed = False
    for entry in yaml.safe_load(args.queue.read_text()):
        left = deadline - time.monotonic()
        if left <= 0:
            break
        spec = load_sweep(ROOT / entry["file"], entry.get("set", []))
        summary = run_sweep(
            spec,
            ROOT / "results" / spec.name,
            store=ROOT / "benchmarks" / "results" / spec.name,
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
