"""Off-screen rendering of a scene: RGB images and segmentation, from one GL context.

- :class:`SceneRenderer`: a lazily created ``mujoco.Renderer`` for a fixed camera and size.

Images come right side up (``mujoco.Renderer`` flips MuJoCo's bottom-up buffer). The GL back end
is whatever ``MUJOCO_GL`` names (``import transmask_gym`` picks OSMesa on a headless CPU machine;
set ``MUJOCO_GL=egl`` on a GPU). All textures are uploaded when the context is made; since MuJoCo
3.2 the context also keeps its own copy of the materials' texture ids (``MjrContext.mat_texid``),
so before each render the model's ``mat_texid`` is copied into it (80 integers): a table-texture
switch is a write to ``model.mat_texid`` and never re-uploads a texture.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from transmask_gym.observations.cameras import sync_material_textures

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
        self._renderer: Any = None

    def _get(self) -> Any:
        if self._renderer is None:
            import mujoco

            from transmask_gym._gl import require_gl

            require_gl("Rendering a Meta-World scene")

            self._renderer = mujoco.Renderer(self._model, height=self.height, width=self.width)
        sync_material_textures(self._renderer, self._model)
        return self._renderer

    def rgb(self, data: Any, camera: str | None = None) -> np.ndarray:
        """``(H, W, 3)`` uint8 image of ``camera`` (default: the renderer's)."""
        renderer = self._get()
        renderer.disable_segmentation_rendering()
        renderer.update_scene(data, camera=camera or self.camera)
        image: np.ndarray = renderer.render()
        return image

    def segmentation(self, data: Any, camera: str | None = None) -> np.ndarray:
        """``(H, W, 2)`` int32: MuJoCo object id and object type per pixel (``-1``: background)."""
        renderer = self._get()
        renderer.enable_segmentation_rendering()
        try:
            renderer.update_scene(data, camera=camera or self.camera)
            image: np.ndarray = renderer.render()
        finally:
            renderer.disable_segmentation_rendering()
        return image

    def close(self) -> None:
        """Frees the GL context (safe to call twice)."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
