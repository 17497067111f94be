"""Re-runs one stale record per code path of each store and re-stamps the records it vouches for.

    OMP_NUM_THREADS=1 uv run python benchmarks/reproduce_stale.py [--sweeps test_privileged ...]
        [--budget 30m] [--groups metaworld/bc/mlp/privileged[@<commit>] ...]

After a refactor every record of ``benchmarks/results/<sweep>/`` reads as stale (a module it
loaded changed). For each sweep of ``benchmarks/queue.yaml`` (or ``--sweeps``) this re-runs the
cheapest stale cell of every code path (simulator, method, head, state) with the committed code;
where the re-run reproduces its record episode for episode, the path's records are re-stamped
as current (see :mod:`transmask_gym.sweep.reproduce`); a group that recurs in a later store is
re-stamped there from that sample, without a second re-run. Commit the store afterwards.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import yaml

from transmask_gym.sweep.commands import parse_duration
from transmask_gym.sweep.reproduce import (
    Reproduction,
    Vouch,
    plan_reproduction,
    reproduce_stale,
    select_groups,
)
from transmask_gym.sweep.spec import load_sweep

ROOT = Path(__file__).resolve().parents[1]
QUEUE = ROOT / "benchmarks" / "queue.yaml"


def main() -> int:
    """Re-runs the samples; returns 1 when a sample did not reproduce."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sweeps", nargs="*", help="store names (default: the queue's sweeps)")
    parser.add_argument(
        "--groups", nargs="*", help="only these groups (path@commit) or code paths (every commit)"
    )
    parser.add_argument("--budget", help="start no re-run after this long, e.g. 30m")
    parser.add_argument("--plan", action="store_true", help="print the plan, run nothing")
    args = parser.parse_args()
    budget = parse_duration(args.budget) if args.budget else None
    entries = yaml.safe_load(QUEUE.read_text())
    failed = False
    vouched: dict[str, Vouch] = {}  # a group in several stores needs one sample
    for entry in entries:
        spec = load_sweep(ROOT / entry["file"], entry.get("set", []))
        if args.sweeps and spec.name not in args.sweeps:
            continue
        store = ROOT / "benchmarks" / "results" / spec.name
        if not store.is_dir():
            continue
        plan = plan_reproduction(spec, store)
        for group, members in sorted(plan.items()):
            print(f"{spec.name}: {group}: {len(members)} stale, sample {members[0][0].cell_id}")
        if args.plan or not plan:
            continue
        groups = select_groups(plan, args.groups) if args.groups else None
        name = spec.name

        def report(result: Reproduction, name: str = name) -> None:
            print(f"{name}: {result.describe()}", flush=True)

        for result in reproduce_stale(
            spec, store, groups=groups, budget_s=budget, on_result=report, vouched=vouched
        ):
            failed |= not result.reproduced
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
