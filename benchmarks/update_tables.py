"""Regenerates the README's headline table and the docs' results pages from the results store.

    python benchmarks/update_tables.py          # rewrite what differs
    python benchmarks/update_tables.py --check  # exit 1 and name the files that differ

The tables come from ``benchmarks/results/<sweep>/`` alone (see ``transmask_gym.sweep.tables``);
``tests/test_generated_tables.py`` runs the check.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from transmask_gym.sweep.tables import update_tables

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    """Rewrites (or checks) the generated tables; returns the exit status."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="Compare only; write nothing.")
    args = parser.parse_args()
    changed = update_tables(ROOT, check=args.check)
    for path in changed:
        print(f"{'differs' if args.check else 'rewrote'}: {path.relative_to(ROOT)}")
    return 1 if args.check and changed else 0


if __name__ == "__main__":
    sys.exit(main())
