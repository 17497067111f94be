"""The grid of a sweep file: its axes, checked against the registries.

- :class:`GridSpec`: the axes (scenes x states x methods x heads x demo counts x seeds;
  ``states`` is optional); every combination is one BC cell.
- :func:`parse_grid`: the file's ``grid`` mapping -> :class:`GridSpec`.

Names are checked against the real registries (scenes, observation modes, methods, heads), so a
typo fails before anything runs; the message lists the known names.

Example:
    >>> parse_grid({"scenes": ["TransMask/metaworld-pick-place-v0"], "methods": ["bc"],
    ...             "heads": ["mlp"], "n_demos": [2], "seeds": [0, 1]}, "grid").seeds
    (0, 1)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from transmask_gym.policies import HEADS
from transmask_gym.scenes import scene_specs
from transmask_gym.scenes.options import OBS_MODES
from transmask_gym.sweep.schema import check_int, check_keys, check_list, name_in
from transmask_gym.training.methods import METHODS

__all__ = ["GridSpec", "parse_grid"]


@dataclass(frozen=True)
class GridSpec:
    """The axes of the grid; every combination is one cell.

    Attributes:
        scenes: Gymnasium ids of TransMask scenes.
        methods: Method names of the methods registry (``"bc"``, ``"transmask"``, ...).
        heads: Policy head names (``"mlp"``, ...).
        n_demos: Numbers of training demonstrations.
        seeds: Random seeds (one per repetition).
        states: Observation modes (``privileged``, ``boxes``, ``visual``, ...) as an axis; empty:
            the one of ``settings.scene_kwargs`` (``obs_mode``, default ``privileged``).
    """

    scenes: tuple[str, ...]
    methods: tuple[str, ...]
    heads: tuple[str, ...]
    n_demos: tuple[int, ...]
    seeds: tuple[int, ...]
    states: tuple[str, ...] = ()


def _known_scenes() -> list[str]:
    return sorted(scene_specs())


def _known_methods() -> list[str]:
    return list(METHODS)


def parse_grid(data: Any, path: str) -> GridSpec:
    """The ``grid`` mapping at key path ``path``, validated.

    Raises:
        SweepSpecError: For a missing or unknown key, an unknown name, a value listed twice.
    """
    check_keys(data, path, ("scenes", "methods", "heads", "n_demos", "seeds"), ("states",))
    states: tuple[str, ...] = ()
    if "states" in data:
        states = check_list(data["states"], f"{path}.states", name_in(lambda: OBS_MODES, "state"))
    return GridSpec(
        scenes=check_list(data["scenes"], f"{path}.scenes", name_in(_known_scenes, "scene")),
        methods=check_list(data["methods"], f"{path}.methods", name_in(_known_methods, "method")),
        heads=check_list(data["heads"], f"{path}.heads", name_in(lambda: sorted(HEADS), "head")),
        n_demos=check_list(data["n_demos"], f"{path}.n_demos", lambda v, p: check_int(v, p, 1)),
        seeds=check_list(data["seeds"], f"{path}.seeds", lambda v, p: check_int(v, p, 0)),
        states=states,
    )
