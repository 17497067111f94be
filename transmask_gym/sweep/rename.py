"""Renaming a method in a results store: its records keep their numbers under the new name.

- :func:`rename_method`: every record of one method in a store is moved to another method name
  (file name, cell id, config, config hash), the store's grid and method options name the new
  one, and each moved record says what it was called (``record.renamed_from``).
- :class:`Renaming`: what a rename moved.

Use it when a name moves to another recipe. The default mask's re-check on the dev tasks
(``docs/design/choosing-the-default.md``) gave the name ``transmask`` to the winner; the
records of the recipe it replaced were run under that name and are renamed to the recipe's own
name, so that no table mixes the two. A rename changes no number, but the registry that gives a
name its recipe is code every cell loads, so the moved records read as stale until
``benchmarks/reproduce_stale.py`` re-runs a sample under the new name: a sample that reproduces
its record episode for episode shows the new name runs what the old one ran.

Only the grid's BC-style cells are moved; a store of an RL sweep is refused (its warm starts
name methods in other sections). Records are written before the store's grid is replaced and
the old files removed last, so a rename cut short leaves a store whose grid still reads the
records it names; running it again finishes it.

Example:
    >>> import tempfile
    >>> from transmask_gym.sweep.spec import parse_sweep
    >>> from transmask_gym.sweep.store import init_store
    >>> spec = parse_sweep({"grid": {"scenes": ["TransMask/metaworld-reach-v0"],
    ...     "methods": ["bc", "transmask"], "heads": ["mlp"], "n_demos": [1], "seeds": [0]},
    ...     "settings": {"epochs": 1, "n_rollouts": 1}})
    >>> store = init_store(tempfile.mkdtemp(), spec).parent
    >>> rename_method(store, "transmask", "transmask-softmax").grid_methods
    ('bc', 'transmask-softmax')
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from transmask_gym.sweep.cells import read_json, validate_result
from transmask_gym.sweep.spec import expand_cells, parse_sweep
from transmask_gym.sweep.store import (
    config_hash,
    init_store,
    read_store_spec,
    record_path,
    write_record,
)

__all__ = ["Renaming", "rename_method"]


@dataclass(frozen=True)
class Renaming:
    """What :func:`rename_method` did to one store.

    Attributes:
        store: The store.
        moved: Cell ids (new names) whose records were moved.
        grid_methods: The store's grid methods afterwards.
    """

    store: Path
    moved: tuple[str, ...]
    grid_methods: tuple[str, ...]


def _renamed_sweep(sweep: Mapping[str, Any], old: str, new: str) -> dict[str, Any]:
    data = copy.deepcopy(dict(sweep))
    grid = data["grid"]
    methods = [str(method) for method in grid["methods"]]
    if old not in methods and new in methods:
        return data  # renamed before
    if old not in methods:
        raise ValueError(f"the store's grid runs no method {old!r} (its methods: {methods}).")
    if new in methods:
        raise ValueError(
            f"the store's grid already runs {new!r} beside {old!r}: renaming would put two "
            "recipes under one name; drop one of them from the sweep first."
        )
    grid["methods"] = [new if method == old else method for method in methods]
    options = data.get("settings", {}).get("method_kwargs", {})
    if old in options:
        options[new] = options.pop(old)
    return data


def rename_method(store: str | Path, old: str, new: str) -> Renaming:
    """Moves every record of method ``old`` in ``store`` to method ``new``.

    Args:
        store: A results store (``store.json`` and ``cells/``).
        old: The method name the records were run under.
        new: The registered method name that runs the same recipe now.

    Returns:
        What was moved, and the grid's methods afterwards.

    Raises:
        ValueError: When the store is an RL sweep's, its grid does not run ``old``, already
            runs ``new`` beside it, ``new`` is not a registered method, or a record would
            overwrite a different record of ``new``.
    """
    store = Path(store)
    sweep = read_store_spec(store)
    if sweep.get("rl") is not None:
        raise ValueError(f"{store} is an RL sweep's store; rename_method moves BC cells only.")
    renamed = _renamed_sweep(sweep, old, new)
    spec = parse_sweep(renamed, source=str(store))  # refuses an unregistered ``new``
    moved, stale_files = [], []
    for cell in expand_cells(spec):
        if cell.method != new:
            continue
        before = dataclasses.replace(cell, method=old)
        source, target = record_path(store, before.cell_id), record_path(store, cell.cell_id)
        if not source.exists():
            continue
        record = dict(read_json(source))
        validate_result(before, record)
        record["config"] = {**record["config"], "method": new}
        record["record"] = {
            **record["record"],
            "cell_id": cell.cell_id,
            "config_hash": config_hash(cell.config_fields()),
            "renamed_from": old,
        }
        if target.exists() and read_json(target) != record:
            raise ValueError(
                f"{target} already holds another record of {new!r}; remove one of the two "
                "before renaming."
            )
        write_record(store, record)
        moved.append(cell.cell_id)
        stale_files.append(source)
    init_store(store, spec, replace_grid=True)
    for path in stale_files:
        path.unlink()
    return Renaming(store, tuple(moved), tuple(spec.grid.methods))
