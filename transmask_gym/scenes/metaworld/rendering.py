"""Off-screen rendering of a scene: RGB images and segmentation, from one GL context.

- :class:`SceneRenderer`: a scene's default camera and size over a
  :class:`~transmask_gym.observations.cameras.CameraRig` (created lazily).

Images come right side up. The GL back end is whatever ``MUJOCO_GL`` names (``import
transmask_gym`` picks OSMesa on a headless CPU machine; set ``MUJOCO_GL=egl`` on a GPU). The rig
copies the model's ``mat_texid`` into the rendering context before each render, so a
table-texture switch is a write to ``model.mat_texid`` and never re-uploads a texture. Unlike the
visual state's renders, these keep MuJoCo's shadows and reflections.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from transmask_gym._gl import require_gl
from transmask_gym.observations.cameras import CameraRig

__all__ = ["SceneRenderer"]


class SceneRenderer:
    """RGB and segmentation renders of one model from a named camera.

    Args:
        model: The ``mujoco.MjModel``.
        camera: Default camera name.
        width: Image width in pixels.
        height: Image height in pixels.

    Raises:
        ValueError: If the model has no camera called ``camera``.
    """

    def __init__(self, model: Any, *, camera: str, width: int, height: int) -> None:
        import mujoco

        cameras = [model.camera(i).name for i in range(model.ncam)]
        if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera) < 0:
            raise ValueError(f"Unknown camera {camera!r}; known cameras: {cameras}.")
        if width <= 0 or height <= 0:
            raise ValueError(f"Render size must be positive, got width={width}, height={height}.")
        self._model = model
        self.camera = camera
        self.width = width
        self.height = height
        self._rig = CameraRig(
            width, height=height, shadows=True, reflections=True, multisample=True
        )
        self._gl_checked = False

    def _check_gl(self) -> None:
        if not self._gl_checked:
            require_gl("Rendering a Meta-World scene")
            self._gl_checked = True

    def rgb(self, data: Any, camera: str | None = None) -> np.ndarray:
        """``(H, W, 3)`` uint8 image of ``camera`` (default: the renderer's)."""
        self._check_gl()
        return self._rig.rgb(self._model, data, camera or self.camera)

    def segmentation(self, data: Any, camera: str | None = None) -> np.ndarray:
        """``(H, W, 2)`` int32: MuJoCo object id and object type per pixel (``-1``: background)."""
        self._check_gl()
        return self._rig.segmentation(self._model, data, camera or self.camera)

    def close(self) -> None:
        """Frees the GL context (safe to call twice)."""
        self._rig.close()
