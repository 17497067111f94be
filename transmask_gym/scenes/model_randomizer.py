"""Applies a :class:`~transmask_gym.scenes.randomization.RandomizationDraw` to a MuJoCo model.

- :class:`ModelRandomizer`: recolours and hides distractor slots, scales and tilts the lights.
- :func:`rotate_vectors`: Rodrigues' rotation of vectors by rotation vectors.

Shared by the Meta-World and the robosuite scenes (each parks the hidden slots' bodies its own
way). Every write is to ``MjModel`` fields (``geom_rgba``, ``light_diffuse``, ...): no
recompilation and no re-upload to the GL context. The model's own values are kept at
construction and restored for what a draw leaves alone, so draws never accumulate. A hidden slot
has every geom's alpha set to 0, which MuJoCo neither draws nor counts in segmentation.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from transmask_gym.scenes.randomization import RandomizationDraw

__all__ = ["ModelRandomizer", "rotate_vectors"]


def rotate_vectors(vectors: np.ndarray, rotations: np.ndarray) -> np.ndarray:
    """Rodrigues' rotation of each row of ``vectors`` by the matching rotation vector.

    Example:
        >>> rotate_vectors(np.array([[1.0, 0.0, 0.0]]), np.array([[0.0, 0.0, np.pi / 2]])).round(6)
        array([[0., 1., 0.]])
    """
    angles = np.linalg.norm(rotations, axis=1, keepdims=True)
    axes = rotations / np.maximum(angles, 1e-12)
    cos, sin = np.cos(angles), np.sin(angles)
    dot = np.sum(axes * vectors, axis=1, keepdims=True)
    return vectors * cos + np.cross(axes, vectors) * sin + axes * dot * (1.0 - cos)


class ModelRandomizer:
    """Writes one episode's colours, visibility and lights into a ``mujoco.MjModel``.

    Args:
        model: The scene's ``MjModel``.
        distractor_bodies: Body ids of the distractor slots, in layout order.
    """

    def __init__(self, model: Any, distractor_bodies: Sequence[int]) -> None:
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
        """Sets colours, visibility and lights for the next episode (positions: the scene's)."""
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
            tilted = rotate_vectors(self._dir[self._directional], draw.light_rotations)
            model.light_dir[self._directional] = tilted / np.linalg.norm(
                tilted, axis=1, keepdims=True
            )


def _directional(model: Any) -> np.ndarray:
    # MuJoCo >= 3.3 has light_type (mjLIGHT_DIRECTIONAL = 1); older ones light_directional.
    if hasattr(model, "light_directional"):
        return np.asarray(model.light_directional, dtype=bool)
    return np.asarray(model.light_type) == 1
