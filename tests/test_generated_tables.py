"""The README's and the docs' result tables are what the tracked results store gives."""

from __future__ import annotations

from pathlib import Path

import pytest

from transmask_gym.sweep.tables import README_MARKERS, replace_block, update_tables

ROOT = Path(__file__).resolve().parents[1]


def test_the_generated_tables_match_the_results_store() -> None:
    differ = update_tables(ROOT, check=True)
    assert not differ, (
        f"generated tables differ from benchmarks/results/: {[str(p) for p in differ]}; run "
        "`python benchmarks/update_tables.py` and commit the result"
    )


def test_a_block_is_replaced_between_its_markers_only() -> None:
    start, end = README_MARKERS
    text = f"before\n{start}\nold\n{end}\nafter\n"
    assert replace_block(text, "new") == f"before\n{start}\nnew\n{end}\nafter\n"
    with pytest.raises(ValueError, match="missing or out of order"):
        replace_block("no markers here", "new")
