"""A mix of tables for the training demonstrations (VINN and CLASS train on two, as in the paper).

- :class:`SceneTables`: the table textures a scene offers, and its ID and OOD split's tables.
- :func:`scene_tables`: those of a scene id (from the simulator's data modules; no simulator
  is imported).
- :func:`resolve_table_mix`: a mix as texture names (``"id"`` / ``"ood"`` stand for the split's
  table, ``"mix"`` for the simulator's training mix), checked; an unknown texture lists the
  known ones.
- :func:`table_counts`: how many demonstrations each table of a mix gets.

A mix ``(t_1, ..., t_k)`` collects ``n_demos`` split as evenly as possible over the tables,
in that order (the first ones get one more when it does not divide), each part with the
scene's ``table`` keyword set to its texture and every other keyword of the collection's split
unchanged. The paper trains VINN and CLASS half on the ID table and half on the OOD table.
The ``"mix"`` of a simulator (Meta-World: the ID table, granite, darkwood and ``gen-0`` ...
``gen-7``; robosuite: nine of its textures) leaves out the OOD table and the held-out tables of
the ``ood-texture-unseen`` split, so that split tests on tables no training demonstration saw.

Example:
    >>> resolve_table_mix("TransMask/metaworld-pick-place-v0", ("id", "ood"))
    ('wood', 'marble')
    >>> len(resolve_table_mix("TransMask/metaworld-pick-place-v0", ("mix",)))
    11
    >>> table_counts(5, 2)
    [3, 2]
"""

from __future__ import annotations

import importlib
from collections.abc import Sequence
from dataclasses import dataclass

from transmask_gym.scenes.registry import scene_specs

__all__ = ["SceneTables", "resolve_table_mix", "scene_tables", "table_counts"]

# simulator -> ("module", "known textures", "split presets", "training mix") attributes
_TABLE_DATA = {
    "metaworld": (
        "transmask_gym.scenes.metaworld.tasks",
        "METAWORLD_TABLE_NAMES",
        "METAWORLD_PRESETS",
        "METAWORLD_MIX_TABLES",
    ),
    "robosuite": (
        "transmask_gym.scenes.robosuite.presets",
        "TABLE_TEXTURES",
        "ROBOSUITE_PRESETS",
        "MIX_TABLES",
    ),
}


@dataclass(frozen=True)
class SceneTables:
    """The tables of one scene.

    Attributes:
        known: Every table texture the scene offers.
        id: The ID split's table.
        ood: The OOD split's table.
        mix: The simulator's training mix (``"mix"`` in a table mix).
        unseen: The held-out tables of the ``ood-texture-unseen`` split.
    """

    known: tuple[str, ...]
    id: str
    ood: str
    mix: tuple[str, ...] = ()
    unseen: tuple[str, ...] = ()


def scene_tables(scene: str) -> SceneTables:
    """The table textures of ``scene`` and its ID / OOD tables.

    Raises:
        ValueError: For an unknown scene id (the message lists the known ones).
    """
    specs = scene_specs()
    if scene not in specs:
        raise ValueError(f"Unknown scene {scene!r}; known scenes: {sorted(specs)}.")
    module_name, known_name, presets_name, mix_name = _TABLE_DATA[specs[scene].simulator]
    module = importlib.import_module(module_name)
    presets = getattr(module, presets_name)
    return SceneTables(
        known=tuple(getattr(module, known_name)),
        id=presets["id"].table,
        ood=presets["ood"].table,
        mix=tuple(getattr(module, mix_name)),
        unseen=tuple(presets["ood-texture-unseen"].table),
    )


def resolve_table_mix(scene: str, table_mix: Sequence[str]) -> tuple[str, ...]:
    """``table_mix`` as texture names of ``scene``, checked.

    Args:
        scene: A scene id.
        table_mix: Texture names, ``"id"`` / ``"ood"`` for the split's table, or ``"mix"`` for
            the simulator's training mix (:attr:`SceneTables.mix`); at least two tables, all
            different.

    Raises:
        ValueError: For an unknown texture (the message lists the scene's textures), fewer
            than two tables or a table named twice.
    """
    tables = scene_tables(scene)
    aliases = {"id": (tables.id,), "ood": (tables.ood,), "mix": tables.mix}
    names = tuple(
        resolved for name in table_mix for resolved in aliases.get(str(name), (str(name),))
    )
    unknown = [name for name in names if name not in tables.known]
    if unknown:
        raise ValueError(
            f"table_mix names unknown table texture(s) {unknown} for {scene}; known textures: "
            f"{list(tables.known)} (or 'id' / 'ood' for the split's table, 'mix' for the "
            "training mix)."
        )
    if len(names) < 2 or len(set(names)) != len(names):
        raise ValueError(
            f"table_mix needs at least two different tables, got {list(table_mix)} "
            f"(resolved: {list(names)}); e.g. table_mix=[{tables.id}, {tables.ood}]."
        )
    return names


def table_counts(n_demos: int, n_tables: int) -> list[int]:
    """Demonstrations per table: ``n_demos`` split evenly, the first tables taking the rest."""
    base, rest = divmod(int(n_demos), int(n_tables))
    return [base + (1 if i < rest else 0) for i in range(int(n_tables))]
