"""robosuite scene data: table textures, split presets, task constants (imports no simulator).

- :data:`TABLE_TEXTURES`: table texture names, spelled as the file stems robosuite ships.
- :data:`MIX_TABLES`: the tables of the ``"mix"`` training mix
  (:mod:`~transmask_gym.data.table_mix`); :data:`UNSEEN_TABLES`: the held-out tables of the
  ``"ood-texture-unseen"`` split, which no preset or mix trains on.
- :data:`ROBOSUITE_PRESETS`: the split presets: ``"id"``, the combined ``"ood"`` and one split
  per OOD factor (:func:`~transmask_gym.scenes.options.factor_presets`).
- :data:`TASKS`: the task names a :class:`~transmask_gym.scenes.robosuite.scene.RobosuiteScene`
  accepts.
- :data:`SPAWN_CENTER`: xy centre of the spawn disc (robosuite's world frame: 5 cm from the
  table's centre towards the robot, so that the 0.2 m OOD disc stays within the Panda's reach).
- :data:`LIFT_HEIGHT`: how far above its start the Lift goal lies.

Example:
    >>> ROBOSUITE_PRESETS["id"].table, ROBOSUITE_PRESETS["ood"].spawn_radius
    ('light-wood', 0.2)
"""

from __future__ import annotations

from transmask_gym.scenes.options import SplitPreset, factor_presets

__all__ = [
    "CUBE_HALF_SIZE",
    "LIFT_HEIGHT",
    "MIX_TABLES",
    "ROBOSUITE_PRESETS",
    "SPAWN_CENTER",
    "TABLE_TEXTURES",
    "TASKS",
    "UNSEEN_TABLES",
]

# robosuite/models/assets/textures/<name>.png; the object textures (bread, can, cereal, lemon,
# soda) are left out.
TABLE_TEXTURES: tuple[str, ...] = (
    "ceramic",
    "light-wood",
    "dark-wood",
    "blue-wood",
    "red-wood",
    "green-wood",
    "gray-woodgrain",
    "wood-tiles",
    "wood-varnished-panels",
    "gray-felt",
    "white-plaster",
    "cream-plaster",
    "gray-plaster",
    "light-gray-plaster",
    "pink-plaster",
    "yellow-plaster",
    "white-bricks",
    "light-gray-floor-tile",
    "steel-brushed",
    "steel-scratched",
    "brass-ambra",
    "metal",
    "clay",
    "dirt",
    "glass",
)

# ID: a wooden table, 0.1 m; OOD: robosuite's white ceramic (marble-like) table, 0.2 m, as in the
# paper's protocol (wood for training, marble for OOD).
# The other splits change one of these factors each (see factor_presets).
# The training mix: the ID table and eight other textures of different materials; the OOD table
# (ceramic) and the held-out tables below stay out of every training mix.
MIX_TABLES: tuple[str, ...] = (
    "light-wood",
    "dark-wood",
    "blue-wood",
    "gray-woodgrain",
    "gray-felt",
    "white-plaster",
    "pink-plaster",
    "white-bricks",
    "steel-brushed",
)
UNSEEN_TABLES: tuple[str, ...] = (
    "red-wood",
    "wood-tiles",
    "yellow-plaster",
    "light-gray-floor-tile",
    "brass-ambra",
    "clay",
)

ROBOSUITE_PRESETS: dict[str, SplitPreset] = factor_presets(
    id_table="light-wood",
    ood_table="ceramic",
    id_radius=0.1,
    ood_radius=0.2,
    unseen_tables=UNSEEN_TABLES,
)

TASKS: tuple[str, ...] = ("Lift", "Stack", "Push")

SPAWN_CENTER: tuple[float, float] = (-0.05, 0.0)
LIFT_HEIGHT = 0.10
CUBE_HALF_SIZE = 0.02
