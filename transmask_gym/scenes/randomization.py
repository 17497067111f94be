"""Domain randomisation drawn per reset: distractor count and colours, light (data and draws).

- :class:`Randomization`: the validated randomisation options of one scene (plain data).
- :class:`RandomizationDraw`: one episode's draw; :meth:`RandomizationDraw.to_info` for ``info``.
- :func:`resolve_randomization`: scene keywords -> :class:`Randomization`, with clear errors.
- :func:`random_distractor_rgba`: distractor colours drawn away from the target's red.

The table texture per reset is the scene's ``table=[...]`` option
(:class:`~transmask_gym.scenes.options.SceneOptions`); this module adds the rest. Every draw comes
from the environment's ``np_random``, so a seeded reset reproduces it, and a scene without
randomisation draws nothing (its episodes stay as they were).

Distractor count. The scene is built with ``distractors`` bodies (the maximum) and the state keeps
all of them, so the observation size never changes. Per reset ``k`` of them, drawn uniformly from
``distractor_range = (low, high)`` (inclusive), are *active*: a random subset of the slots,
placed in the spawn disc. The others are *parked*: moved to a fixed slot out of the robot's
reach, where they rest still (Meta-World: on the table's far edge,
:mod:`~transmask_gym.scenes.metaworld.randomize`; robosuite: on the floor beside the table,
:mod:`~transmask_gym.scenes.robosuite.randomize`), made invisible (alpha 0: no pixels, no
segmentation). Their state group then reads that fixed parking pose;
``info["randomization"]["active"]`` names the active slots. The writes into the MuJoCo model
(colours, visibility, lights) are shared: :mod:`~transmask_gym.scenes.model_randomizer`.

Light. ``light_intensity = (low, high)`` scales the diffuse and specular colour of every light
of the model by one factor per reset; ``light_direction = degrees`` tilts every directional
light's direction by an angle drawn uniformly in ``[0, degrees]`` about a random axis.

Example:
    >>> r = resolve_randomization(4, distractor_range=(1, 3), light_intensity=(0.5, 1.5))
    >>> draw = r.draw(np.random.default_rng(0), n_lights=2)
    >>> 1 <= len(draw.active) <= 3, 0.5 <= draw.light_scale <= 1.5
    (True, True)
    >>> resolve_randomization(4, distractor_range=(3, 2))  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: distractor_range=(3, 2) is empty: use (low, high) with 0 <= low <= high <= 4 ...
"""

from __future__ import annotations

import colorsys
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = [
    "Randomization",
    "RandomizationDraw",
    "random_distractor_rgba",
    "resolve_randomization",
]

_RED_MARGIN_DEG = 40.0
"""Hues within this angle of red are never drawn (the targets are red)."""


def random_distractor_rgba(rng: np.random.Generator, count: int) -> np.ndarray:
    """``(count, 4)`` opaque colours: hue at least 40 degrees from red, saturation and value >= 0.5.

    Example:
        >>> rgba = random_distractor_rgba(np.random.default_rng(0), 3)
        >>> rgba.shape, bool(np.all(rgba[:, 3] == 1.0))
        ((3, 4), True)
    """
    out = np.ones((int(count), 4))
    for row in out:
        hue = rng.uniform(_RED_MARGIN_DEG, 360.0 - _RED_MARGIN_DEG) / 360.0
        row[:3] = colorsys.hsv_to_rgb(hue, rng.uniform(0.5, 1.0), rng.uniform(0.5, 1.0))
    return out


@dataclass(frozen=True)
class RandomizationDraw:
    """One episode's randomisation.

    Attributes:
        active: Indices of the active distractor slots (sorted).
        rgba: ``(distractors, 4)`` colours of every slot, or ``None`` to keep the model's.
        light_scale: Factor on every light's diffuse and specular colour.
        light_rotations: ``(n_lights, 3)`` rotation vectors (axis times angle, radians) applied
            to each light's direction, or ``None`` to keep them.
    """

    active: tuple[int, ...]
    rgba: np.ndarray | None
    light_scale: float
    light_rotations: np.ndarray | None

    def to_info(self) -> dict[str, Any]:
        """Plain data for ``info["randomization"]``."""
        return {
            "distractors": len(self.active),
            "active": list(self.active),
            "distractor_rgba": None if self.rgba is None else self.rgba.round(4).tolist(),
            "light_scale": float(self.light_scale),
            "light_tilt_deg": None
            if self.light_rotations is None
            else np.degrees(np.linalg.norm(self.light_rotations, axis=1)).round(3).tolist(),
        }


@dataclass(frozen=True)
class Randomization:
    """What a scene randomises per reset (see the module docstring).

    Attributes:
        distractors: The scene's distractor slots (the maximum count).
        distractor_range: ``(low, high)`` active distractors per reset, or ``None``: all active.
        distractor_colors: Draw the distractors' colours per reset.
        light_intensity: ``(low, high)`` factor on the lights, or ``None``.
        light_direction: Largest tilt of the directional lights in degrees, or ``None``.
    """

    distractors: int
    distractor_range: tuple[int, int] | None = None
    distractor_colors: bool = False
    light_intensity: tuple[float, float] | None = None
    light_direction: float | None = None

    @property
    def enabled(self) -> bool:
        """Whether anything is drawn per reset."""
        return (
            self.distractor_range is not None
            or self.distractor_colors
            or self.light_intensity is not None
            or self.light_direction is not None
        )

    def draw(self, rng: np.random.Generator, n_lights: int) -> RandomizationDraw:
        """Draws one episode's randomisation from ``rng`` (nothing is drawn when disabled)."""
        active: tuple[int, ...] = tuple(range(self.distractors))
        if self.distractor_range is not None:
            low, high = self.distractor_range
            count = int(rng.integers(low, high + 1))
            active = tuple(
                sorted(int(i) for i in rng.choice(self.distractors, count, replace=False))
            )
        rgba = random_distractor_rgba(rng, self.distractors) if self.distractor_colors else None
        scale = 1.0
        if self.light_intensity is not None:
            scale = float(rng.uniform(*self.light_intensity))
        rotations = None
        if self.light_direction is not None:
            axes = rng.normal(size=(n_lights, 3))
            axes /= np.maximum(np.linalg.norm(axes, axis=1, keepdims=True), 1e-12)
            angles = np.radians(rng.uniform(0.0, self.light_direction, size=(n_lights, 1)))
            rotations = axes * angles
        return RandomizationDraw(
            active=active, rgba=rgba, light_scale=scale, light_rotations=rotations
        )


def _pair(value: Sequence[float], name: str) -> tuple[float, float]:
    if isinstance(value, (str, bytes)) or len(value) != 2:
        raise ValueError(f"{name} must be a (low, high) pair, got {value!r}.")
    return float(value[0]), float(value[1])


def resolve_randomization(
    distractors: int,
    *,
    distractor_range: Sequence[int] | None = None,
    distractor_colors: bool = False,
    light_intensity: Sequence[float] | None = None,
    light_direction: float | None = None,
    lookalike: bool = False,
) -> Randomization:
    """Validates the randomisation keywords of a scene with ``distractors`` slots.

    Raises:
        ValueError: For an empty or out-of-range distractor range, colour randomisation of
            look-alike distractors, an empty or non-positive light range, or a negative angle.
    """
    count_range: tuple[int, int] | None = None
    if distractor_range is not None:
        low_f, high_f = _pair(distractor_range, "distractor_range")
        low, high = int(low_f), int(high_f)
        if low != low_f or high != high_f:
            raise ValueError(f"distractor_range must hold whole numbers, got {distractor_range!r}.")
        if not 0 <= low <= high <= distractors:
            raise ValueError(
                f"distractor_range=({low}, {high}) is empty: use (low, high) with "
                f"0 <= low <= high <= {distractors} (the scene's distractors)."
            )
        count_range = (low, high)
    if distractor_colors and lookalike:
        raise ValueError(
            "distractor_colors=True would recolour look-alike distractors; use one or the other."
        )
    intensity: tuple[float, float] | None = None
    if light_intensity is not None:
        intensity = _pair(light_intensity, "light_intensity")
        if not (np.isfinite(intensity).all() and 0.0 <= intensity[0] <= intensity[1]):
            raise ValueError(
                f"light_intensity={light_intensity!r} is empty or negative: use (low, high) with "
                "0 <= low <= high, e.g. (0.5, 1.5)."
            )
    direction: float | None = None
    if light_direction is not None:
        direction = float(light_direction)
        if not (np.isfinite(direction) and 0.0 <= direction <= 90.0):
            raise ValueError(
                f"light_direction={light_direction!r} must be an angle in degrees in [0, 90]."
            )
    return Randomization(
        distractors=int(distractors),
        distractor_range=count_range,
        distractor_colors=bool(distractor_colors),
        light_intensity=intensity,
        light_direction=direction,
    )
