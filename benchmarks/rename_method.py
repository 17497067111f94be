"""Moves the records of one method in results stores to another method name.

    uv run python benchmarks/rename_method.py --from transmask --to transmask-sparsemax-3rows \
        --stores dev_default dev_default_0d

For each store under ``benchmarks/results/`` (or a path) it runs
:func:`transmask_gym.sweep.rename.rename_method` and prints how many records moved. Change the
sweep files to the new name too (their grid must match the store's), then re-stamp the moved
records with ``benchmarks/reproduce_stale.py`` and commit the stores.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from transmask_gym.sweep.rename import rename_method

RESULTS = Path(__file__).resolve().parent / "results"


def main() -> int:
    """Renames; returns 1 (with the reason) when a store refuses."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--from", dest="old", required=True, help="the records' method now")
    parser.add_argument("--to", dest="new", required=True, help="the registered method to move to")
    parser.add_argument("--stores", nargs="+", required=True, help="store names or paths")
    args = parser.parse_args()
    for name in args.stores:
        store = Path(name) if Path(name).is_dir() else RESULTS / name
        try:
            renaming = rename_method(store, args.old, args.new)
        except (ValueError, FileNotFoundError) as error:
            print(f"{store}: {error}", file=sys.stderr)
            return 1
        print(
            f"{store.name}: {len(renaming.moved)} records {args.old} -> {args.new}; grid "
            f"methods {list(renaming.grid_methods)}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
