"""Applies a :class:`~transmask_gym.scenes.randomization.RandomizationDraw` to a Meta-World model.

- :class:`MetaWorldRandomizer`: parks inactive distractors, recolours distractors, sets lights.
- :func:`parked_xy`: the parking slot of distractor ``i``.

Parked distractors (see :mod:`transmask_gym.scenes.randomization`) rest on the table at a fixed
slot beyond the hand's reach (``|x| = 0.65`` m; Meta-World clips the hand to ``|x| <= 0.525``),
with every geom's alpha set to 0, which MuJoCo does not draw (nor count in segmentation). Every
write is to ``MjModel`` fields (``geom_rgba``, ``light_diffuse``, ...): no recompilation and no
re-upload to the GL context. The model's own values are kept and restored for active slots.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from transmask_gym.scenes.randomization import RandomizationDraw

__all__ = ["PARKED_X", "MetaWorldRandomizer", "parked_xy"]

PARKED_X = 0.65
"""|x| (m) of the parking slots: on the table, beyond the hand's reach."""

_PARKED_Y = (0.45, 0.6, 0.75, 0.9)


def parked_xy(index: int) -> tuple[float, float]:
    """The parking slot of distractor ``index`` (right edge of the table, then the left edge)."""
    side = 1.0 if (index // len(_PARKED_Y)) % 2 == 0 else -1.0
    return side * PARKED_X, _PARKED_Y[index % len(_PARKED_Y)]


def _rotate(vectors: np.ndarray, rotations: np.ndarray) -> np.ndarray:
    """Rodrigues' rotation of each row of ``vectors`` by the matching rotation vector."""
    angles = np.linalg.norm(rotations, axis=1, keepdims=True)
    axes = rotations / np.maximum(angles, 1e-12)
    cos, sin = np.cos(angles), np.sin(angles)
    dot = np.sum(axes * vectors, axis=1, keepdims=True)
    return vectors * cos + np.cross(axes, vectors) * sin + axes * dot * (1.0 - cos)


class MetaWorldRandomizer:
    """Writes one episode's randomisation into the model of a Meta-World scene.

    Args:
        model: The scene's ``MjModel``.
        distractor_bodies: Body ids of the distractor slots, in layout order.
    """

    def __init__(self, model: Any, distractor_bodies: list[int]) -> None:
        self.model = model
        self._geoms = [np.flatnonzero(model.geom_bodyid == body) for body in distractor_bodies]
        self._rgba = model.geom_rgba.copy()
        self._diffuse = model.light_diffuse.copy()
        self._specular = model.light_specular.copy()
        self._dir = model.light_dir.copy()
        self._directional = np.flatnonzero(_directional(model))

    @property
    def n_lights(self) -> int:
        """Number of directional lights (each gets its own tilt)."""
        return int(self._directional.size)

    def apply(self, draw: RandomizationDraw) -> None:
        """Sets colours, visibility and lights for the next episode (positions: see the scene)."""
        model = self.model
        active = set(draw.active)
        for index, geoms in enumerate(self._geoms):
            rgba = self._rgba[geoms].copy()
            if draw.rgba is not None:
                rgba[:] = draw.rgba[index]
            if index not in active:
                rgba[:, 3] = 0.0
            model.geom_rgba[geoms] = rgba
        model.light_diffuse[:] = self._diffuse * draw.light_scale
        model.light_specular[:] = self._specular * draw.light_scale
        model.light_dir[:] = self._dir
        if draw.light_rotations is not None and self._directional.size:
            tilted = _rotate(self._dir[self._directional], draw.light_rotations)
            model.light_dir[self._directional] = tilted / np.linalg.norm(
                tilted, axis=1, keepdims=True
            )


def _directional(model: Any) -> np.ndarray:
    # MuJoCo >= 3.3 has light_type (mjLIGHT_DIRECTIONAL = 1); older ones light_directional.
    if hasattr(model, "light_directional"):
        return np.asarray(model.light_directional, dtype=bool)
    return np.asarray(model.light_type) == 1
