"""Scene options shared by every simulator: split presets, validation and table choice.

- :class:`SplitPreset`: what a split (``"id"`` / ``"ood"``) sets, per simulator (data).
- :class:`SceneOptions`: the resolved, validated options of one scene instance.
- :func:`resolve_scene_options`: preset + keyword overrides -> validated :class:`SceneOptions`.
- :func:`reject_visual_mode`: the error for a visual mode asked of a bare scene class.
- :data:`MAX_DISTRACTORS`, :data:`OBS_MODES`, :data:`VISUAL_OBS_MODES`.

Example:
    >>> presets = {"id": SplitPreset(table="wood", spawn_radius=0.1),
    ...            "ood": SplitPreset(table="marble", spawn_radius=0.2)}
    >>> options = resolve_scene_options(presets, ("wood", "marble"), split="ood", distractors=2)
    >>> options.tables, options.spawn_radius, options.distractors
    (('marble',), 0.2, 2)
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

__all__ = [
    "DEFAULT_DISTRACTORS",
    "MAX_DISTRACTORS",
    "OBS_MODES",
    "VISUAL_OBS_MODES",
    "SceneOptions",
    "SplitPreset",
    "reject_visual_mode",
    "resolve_scene_options",
]

MAX_DISTRACTORS = 8
DEFAULT_DISTRACTORS = 4
VISUAL_OBS_MODES = ("visual", "boxes")
"""Modes built by wrapping the privileged scene (``transmask_gym.observations``)."""
OBS_MODES = ("privileged", "native", *VISUAL_OBS_MODES)


def reject_visual_mode(obs_mode: str) -> None:
    """A scene class builds only ``privileged`` / ``native``; visual modes wrap it (make_scene)."""
    if obs_mode in VISUAL_OBS_MODES:
        raise ValueError(
            f"obs_mode={obs_mode!r} is built by wrapping the scene: use "
            f"transmask_gym.make_scene(scene_id, obs_mode={obs_mode!r}) (or gymnasium.make), or "
            "wrap a privileged scene in transmask_gym.observations.VisualObservation."
        )


@dataclass(frozen=True)
class SplitPreset:
    """What one evaluation split sets.

    Attributes:
        table: Table texture name.
        spawn_radius: Radius in metres of the disc in which the target, goal and distractors spawn.
    """

    table: str
    spawn_radius: float


@dataclass(frozen=True)
class SceneOptions:
    """Resolved options of one scene.

    Attributes:
        split: The preset the options started from (``"id"`` or ``"ood"``).
        distractors: Number of distractor objects.
        tables: Table textures; with more than one, a texture is drawn per reset.
        spawn_radius: Spawn disc radius in metres.
        lookalike: Distractors share the target's shape and colour.
        obs_mode: ``"privileged"`` (flat state with a layout), ``"native"`` (the simulator's
            own), or a visual mode (``"visual"``, ``"boxes"``: made by wrapping the scene).
    """

    split: str
    distractors: int
    tables: tuple[str, ...]
    spawn_radius: float
    lookalike: bool
    obs_mode: str

    def choose_table(self, rng: np.random.Generator) -> str:
        """The table texture for the next episode (drawn from ``rng`` when several are given)."""
        if len(self.tables) == 1:
            return self.tables[0]
        return self.tables[int(rng.integers(len(self.tables)))]


def resolve_scene_options(
    presets: Mapping[str, SplitPreset],
    known_tables: Sequence[str],
    *,
    split: str = "id",
    distractors: int = DEFAULT_DISTRACTORS,
    table: str | Sequence[str] | None = None,
    spawn_radius: float | None = None,
    lookalike: bool = False,
    obs_mode: str = "privileged",
) -> SceneOptions:
    """Starts from the split's preset and applies keyword overrides, validating each.

    Args:
        presets: Split name to its preset, for one simulator.
        known_tables: Table texture names this simulator offers.
        split: ``"id"`` or ``"ood"``.
        distractors: Number of distractors, ``0..MAX_DISTRACTORS``.
        table: A texture name, or several to draw one per reset; ``None`` keeps the preset's.
        spawn_radius: Spawn disc radius in metres; ``None`` keeps the preset's.
        lookalike: Distractors look like the target.
        obs_mode: One of :data:`OBS_MODES`.

    Returns:
        The validated options.

    Raises:
        ValueError: For an unknown split, table or observation mode, a distractor count out of
            range or a non-positive radius.
    """
    if split not in presets:
        raise ValueError(f"Unknown split {split!r}; known splits: {sorted(presets)}.")
    preset = presets[split]
    if isinstance(distractors, bool) or not isinstance(distractors, (int, np.integer)):
        raise TypeError(f"distractors must be an int, actual type: {type(distractors).__name__}.")
    if not 0 <= int(distractors) <= MAX_DISTRACTORS:
        raise ValueError(
            f"distractors={distractors} is out of range; use 0 to {MAX_DISTRACTORS} distractors."
        )
    tables: tuple[str, ...]
    if table is None:
        tables = (preset.table,)
    elif isinstance(table, str):
        tables = (table,)
    else:
        tables = tuple(table)
    if not tables:
        raise ValueError("table must name at least one texture.")
    for name in tables:
        if name not in known_tables:
            raise ValueError(
                f"Unknown table texture {name!r}; known textures: {list(known_tables)}."
            )
    radius = preset.spawn_radius if spawn_radius is None else float(spawn_radius)
    if not np.isfinite(radius) or radius <= 0.0:
        raise ValueError(f"spawn_radius must be a positive number of metres, got {spawn_radius!r}.")
    if obs_mode not in OBS_MODES:
        raise ValueError(f"Unknown obs_mode {obs_mode!r}; choose one of {list(OBS_MODES)}.")
    return SceneOptions(
        split=split,
        distractors=int(distractors),
        tables=tables,
        spawn_radius=radius,
        lookalike=bool(lookalike),
        obs_mode=obs_mode,
    )
