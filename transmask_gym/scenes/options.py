"""Scene options shared by every simulator: split presets, validation and table choice.

- :class:`SplitPreset`: what a split (``"id"``, ``"ood"``, ``"ood-texture"``, ...) sets (data).
- :func:`factor_presets`: the ID split, the combined OOD split and one split per OOD factor.
- :class:`SceneOptions`: the resolved, validated options of one scene instance.
- :func:`resolve_scene_options`: preset + keyword overrides -> validated :class:`SceneOptions`.
- :func:`check_distractors` / :func:`check_obs_mode`: the checks of those two options (also
  used before any scene is built, see :mod:`~transmask_gym.scenes.keywords`).
- :func:`reject_visual_mode`: the error for a visual mode asked of a bare scene class.
- :data:`MAX_DISTRACTORS`, :data:`OBS_MODES`, :data:`VISUAL_OBS_MODES`, :data:`FACTOR_SPLITS`.

Spawn regions: the target and the goal spawn in a disc of ``target_radius`` around the workspace
centre, the distractors in a disc of ``distractor_radius`` (both keep clear of each other). A
preset's ``spawn_radius`` is the radius of every object unless the preset names a role's own;
the keyword ``spawn_radius`` likewise sets *both* roles, and the keywords ``target_radius`` /
``distractor_radius`` then set one role each (they win over ``spawn_radius``).

Example:
    >>> presets = {"id": SplitPreset(table="wood", spawn_radius=0.1),
    ...            "ood": SplitPreset(table="marble", spawn_radius=0.2)}
    >>> options = resolve_scene_options(presets, ("wood", "marble"), split="ood", distractors=2)
    >>> options.tables, options.spawn_radius, options.distractors
    (('marble',), 0.2, 2)
    >>> factors = factor_presets(id_table="wood", ood_table="marble", id_radius=0.1, ood_radius=0.2,
    ...                          unseen_tables=("gen-8",))
    >>> options = resolve_scene_options(factors, ("wood", "marble"), split="ood-distractors")
    >>> options.tables, options.target_radius, options.distractor_radius, options.lookalike
    (('wood',), 0.1, 0.2, False)
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

__all__ = [
    "DEFAULT_DISTRACTORS",
    "FACTOR_SPLITS",
    "MAX_DISTRACTORS",
    "OBS_MODES",
    "VISUAL_OBS_MODES",
    "SceneOptions",
    "SplitPreset",
    "check_distractors",
    "check_obs_mode",
    "factor_presets",
    "reject_visual_mode",
    "resolve_scene_options",
    "same_as_by_construction",
]

MAX_DISTRACTORS = 8
DEFAULT_DISTRACTORS = 4
VISUAL_OBS_MODES = ("visual", "boxes", "pixels")
"""Modes built by wrapping the privileged scene (``transmask_gym.observations``)."""
OBS_MODES = ("privileged", "native", *VISUAL_OBS_MODES)
# The splits :func:`factor_presets` defines: ID, the combined OOD shift, then one factor each.
# ``ood-texture-unseen`` changes the table to held-out ones that no training preset or training
# mix (:mod:`~transmask_gym.data.table_mix`) draws from, one drawn per reset.
FACTOR_SPLITS = (
    "id",
    "ood",
    "ood-texture",
    "ood-distractors",
    "ood-target",
    "ood-lookalike",
    "ood-texture-unseen",
)


_TEXTURE_ONLY_SPLITS = ("ood-texture", "ood-texture-unseen")
_TEXTURE_BLIND_STATES = ("privileged", "native")


def same_as_by_construction(split: str, obs_mode: str) -> str | None:
    """The split whose episodes ``split`` repeats for a state by construction, or ``None``.

    ``ood-texture`` (and ``ood-texture-unseen``) changes only the table, which never reaches
    the privileged (or native) state: evaluated there, it is the ``id`` split on other
    episodes. Such a split is not evaluated; reports print "same as id by construction" in its
    column.

    Example:
        >>> same_as_by_construction("ood-texture", "privileged"), same_as_by_construction(
        ...     "ood-texture", "visual")
        ('id', None)
    """
    if split in _TEXTURE_ONLY_SPLITS and obs_mode in _TEXTURE_BLIND_STATES:
        return "id"
    return None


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
        table: Table texture name, or several (one is drawn per reset).
        spawn_radius: Radius in metres of the disc in which every object spawns, unless
            ``target_radius`` or ``distractor_radius`` names a role's own.
        target_radius: Spawn radius of the target and the goal; ``None``: ``spawn_radius``.
        distractor_radius: Spawn radius of the distractors; ``None``: ``spawn_radius``.
        lookalike: Distractors share the target's shape and colour.
    """

    table: str | tuple[str, ...]
    spawn_radius: float
    target_radius: float | None = None
    distractor_radius: float | None = None
    lookalike: bool = False

    @property
    def radii(self) -> tuple[float, float]:
        """``(target_radius, distractor_radius)`` with ``spawn_radius`` filled in."""
        target = self.spawn_radius if self.target_radius is None else self.target_radius
        distractor = self.spawn_radius if self.distractor_radius is None else self.distractor_radius
        return float(target), float(distractor)


def factor_presets(
    *,
    id_table: str,
    ood_table: str,
    id_radius: float,
    ood_radius: float,
    unseen_tables: Sequence[str],
) -> dict[str, SplitPreset]:
    """The presets of :data:`FACTOR_SPLITS` from a simulator's ID and OOD table and radius.

    ``id`` trains and tests in distribution; ``ood`` changes the table and widens every spawn
    region; each ``ood-<factor>`` split changes one factor and keeps the others at ID:
    ``ood-texture`` the table, ``ood-distractors`` the distractors' region, ``ood-target`` the
    target's and the goal's region, ``ood-lookalike`` the distractors' look (the target's shape
    and colour); ``ood-texture-unseen`` shows one of ``unseen_tables`` per reset (tables the
    simulator keeps out of every training mix).

    Raises:
        ValueError: When ``unseen_tables`` is empty or names the ID or the OOD table.

    Example:
        >>> presets = factor_presets(id_table="wood", ood_table="marble", id_radius=0.1,
        ...                          ood_radius=0.2, unseen_tables=("gen-8", "gen-9"))
        >>> presets["ood-texture-unseen"].table
        ('gen-8', 'gen-9')
        >>> presets["ood-target"]
        SplitPreset(table='wood', spawn_radius=0.1, target_radius=0.2, distractor_radius=None, \
lookalike=False)
    """
    unseen = tuple(str(name) for name in unseen_tables)
    if not unseen or {id_table, ood_table} & set(unseen):
        raise ValueError(
            f"unseen_tables must name at least one table other than the ID table {id_table!r} "
            f"and the OOD table {ood_table!r}, got {list(unseen)}."
        )
    return {
        "id": SplitPreset(table=id_table, spawn_radius=id_radius),
        "ood": SplitPreset(table=ood_table, spawn_radius=ood_radius),
        "ood-texture": SplitPreset(table=ood_table, spawn_radius=id_radius),
        "ood-distractors": SplitPreset(
            table=id_table, spawn_radius=id_radius, distractor_radius=ood_radius
        ),
        "ood-target": SplitPreset(table=id_table, spawn_radius=id_radius, target_radius=ood_radius),
        "ood-lookalike": SplitPreset(table=id_table, spawn_radius=id_radius, lookalike=True),
        "ood-texture-unseen": SplitPreset(table=unseen, spawn_radius=id_radius),
    }


@dataclass(frozen=True)
class SceneOptions:
    """Resolved options of one scene.

    Attributes:
        split: The preset the options started from (``"id"`` or ``"ood"``).
        distractors: Number of distractor objects.
        tables: Table textures; with more than one, a texture is drawn per reset.
        spawn_radius: Radius of the disc that holds every object (the larger of the two below).
        lookalike: Distractors share the target's shape and colour.
        obs_mode: ``"privileged"`` (flat state with a layout), ``"native"`` (the simulator's
            own), or a visual mode (``"visual"``, ``"boxes"``: made by wrapping the scene).
        target_radius: Spawn disc radius of the target and the goal.
        distractor_radius: Spawn disc radius of the distractors.
    """

    split: str
    distractors: int
    tables: tuple[str, ...]
    spawn_radius: float
    lookalike: bool
    obs_mode: str
    target_radius: float
    distractor_radius: float

    def choose_table(self, rng: np.random.Generator) -> str:
        """The table texture for the next episode (drawn from ``rng`` when several are given)."""
        if len(self.tables) == 1:
            return self.tables[0]
        return self.tables[int(rng.integers(len(self.tables)))]


def check_distractors(distractors: object) -> None:
    """Raises for a distractor count that is not an int in ``0..MAX_DISTRACTORS``.

    Raises:
        TypeError: For a non-integer (``True`` included).
        ValueError: For a count out of range.
    """
    if isinstance(distractors, bool) or not isinstance(distractors, (int, np.integer)):
        raise TypeError(f"distractors must be an int, actual type: {type(distractors).__name__}.")
    if not 0 <= int(distractors) <= MAX_DISTRACTORS:
        raise ValueError(
            f"distractors={distractors} is out of range; use 0 to {MAX_DISTRACTORS} distractors."
        )


def check_obs_mode(obs_mode: object) -> None:
    """Raises ``ValueError`` for an observation mode not in :data:`OBS_MODES`."""
    if obs_mode not in OBS_MODES:
        raise ValueError(f"Unknown obs_mode {obs_mode!r}; choose one of {list(OBS_MODES)}.")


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
    target_radius: float | None = None,
    distractor_radius: float | None = None,
) -> SceneOptions:
    """Starts from the split's preset and applies keyword overrides, validating each.

    Args:
        presets: Split name to its preset, for one simulator.
        known_tables: Table texture names this simulator offers.
        split: A split of ``presets`` (``"id"``, ``"ood"``, ``"ood-texture"``, ...).
        distractors: Number of distractors, ``0..MAX_DISTRACTORS``.
        table: A texture name, or several to draw one per reset; ``None`` keeps the preset's.
        spawn_radius: Spawn disc radius in metres of every object (target, goal and
            distractors); ``None`` keeps the preset's radii.
        lookalike: Distractors look like the target in every split; ``False`` leaves it to the
            preset.
        obs_mode: One of :data:`OBS_MODES`.
        target_radius: Spawn radius of the target and the goal alone; wins over
            ``spawn_radius``; ``None`` keeps the value set above.
        distractor_radius: Spawn radius of the distractors alone; wins over ``spawn_radius``.

    Returns:
        The validated options.

    Raises:
        ValueError: For an unknown split, table or observation mode, a distractor count out of
            range or a non-positive radius.
    """
    if split not in presets:
        raise ValueError(f"Unknown split {split!r}; known splits: {sorted(presets)}.")
    preset = presets[split]
    check_distractors(distractors)
    tables: tuple[str, ...]
    if table is None:
        tables = (preset.table,) if isinstance(preset.table, str) else tuple(preset.table)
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
    target, distractor = preset.radii
    if spawn_radius is not None:
        target = distractor = _radius(spawn_radius, "spawn_radius")
    if target_radius is not None:
        target = _radius(target_radius, "target_radius")
    if distractor_radius is not None:
        distractor = _radius(distractor_radius, "distractor_radius")
    check_obs_mode(obs_mode)
    return SceneOptions(
        split=split,
        distractors=int(distractors),
        tables=tables,
        spawn_radius=max(target, distractor),
        lookalike=preset.lookalike or bool(lookalike),
        obs_mode=obs_mode,
        target_radius=target,
        distractor_radius=distractor,
    )


def _radius(value: float, name: str) -> float:
    radius = float(value)
    if not np.isfinite(radius) or radius <= 0.0:
        raise ValueError(f"{name} must be a positive number of metres, got {value!r}.")
    return radius
