"""Off-screen rendering of a scene's cameras: RGB images and segmentation from one GL context.

- :class:`CameraRig`: renders named cameras of a live MuJoCo model at one size (square unless
  ``height`` is given), with shadows and reflections off by default, right side up. The visual
  state and the Meta-World scenes' own ``render`` (:mod:`transmask_gym.scenes.metaworld.rendering`)
  both render through it.
- :func:`check_image_size`: the accepted image sizes (:data:`MIN_IMAGE_SIZE` to
  :data:`MAX_IMAGE_SIZE` pixels).
- :func:`check_cameras`: a clear error for a camera the model lacks.
- :func:`sync_material_textures`: copies the model's material texture ids into a renderer's
  context (the scenes' own renderers use it too).

Both simulators share it: the rig renders through ``mujoco.Renderer`` from the scene's ``MjModel``
and ``MjData``, never through a simulator's own renderer. Before every render the model's
material texture ids are copied into the rendering context (MuJoCo's context keeps its own copy),
so a table-texture switch on the model shows at once without re-uploading a texture. A model that
was replaced (robosuite's ``hard_reset=True`` rebuilds it) gets a fresh context.

The segmentation render reuses the scene that the RGB render of the same camera built (one
``mjv_updateScene`` per camera and step).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = [
    "DEFAULT_IMAGE_SIZE",
    "MAX_IMAGE_SIZE",
    "MIN_IMAGE_SIZE",
    "CameraRig",
    "check_cameras",
    "check_image_size",
    "sync_material_textures",
]

DEFAULT_IMAGE_SIZE = 84
MIN_IMAGE_SIZE = 32
MAX_IMAGE_SIZE = 512


def check_image_size(size: int) -> int:
    """``size`` as an int, or a ``ValueError`` naming the accepted range.

    >>> check_image_size(84)
    84
    """
    if isinstance(size, bool) or not isinstance(size, (int, np.integer)):
        raise TypeError(f"image_size must be an int, actual type: {type(size).__name__}.")
    if not MIN_IMAGE_SIZE <= int(size) <= MAX_IMAGE_SIZE:
        raise ValueError(
            f"image_size={size} is out of range: use {MIN_IMAGE_SIZE} to {MAX_IMAGE_SIZE} pixels "
            f"(default {DEFAULT_IMAGE_SIZE}); ResNet-18 needs at least {MIN_IMAGE_SIZE}."
        )
    return int(size)


def check_cameras(model: Any, cameras: Sequence[str]) -> None:
    """Raises a ``ValueError`` listing the model's cameras if one of ``cameras`` is missing."""
    import mujoco

    known = [model.camera(i).name for i in range(model.ncam)]
    for camera in cameras:
        if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera) < 0:
            raise ValueError(
                f"The scene has no camera {camera!r}; its cameras: {known}. Pass an existing "
                "camera name (env_camera= / ego_camera=) or add the camera to the scene's model."
            )


def sync_material_textures(renderer: Any, model: Any) -> None:
    """Makes ``renderer`` (a ``mujoco.Renderer``) show the textures ``model.mat_texid`` names.

    MuJoCo's rendering context keeps its own copy of the materials' texture ids; a texture switch
    written to the model (a table swap) shows only after this copy (tens of integers).
    """
    texids = model.mat_texid.ravel()
    # mujoco.Renderer exposes no public handle on its MjrContext.
    renderer._mjr_context.mat_texid[: texids.size] = texids


class CameraRig:
    """RGB and segmentation renders of named cameras, all at one size.

    Args:
        size: Image width (and height, unless ``height`` is given) in pixels.
        height: Image height in pixels, if not ``size``.
        geom_groups: Geom groups to show (robosuite hides its collision group 0).
        site_groups: Site groups to show.
        shadows: Render shadows (off by default: they cost about 5x on a CPU).
        reflections: Render reflections (off by default).
        multisample: Multisample as the model's ``vis.quality.offsamples`` says (off by
            default: the rig's context is made with 0 samples, ~40 % faster RGB on a CPU).
    """

    def __init__(
        self,
        size: int,
        *,
        height: int | None = None,
        geom_groups: Sequence[int] = (0, 1, 2),
        site_groups: Sequence[int] = (0, 1, 2),
        shadows: bool = False,
        reflections: bool = False,
        multisample: bool = False,
    ) -> None:
        import mujoco

        for label, value in (("size", size), ("height", size if height is None else height)):
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
                raise ValueError(f"CameraRig {label} must be a positive int, got {value!r}.")
        self.size = self.width = int(size)
        self.height = int(size if height is None else height)
        self.option = mujoco.MjvOption()
        self.option.geomgroup[:] = 0
        self.option.geomgroup[list(geom_groups)] = 1
        self.option.sitegroup[:] = 0
        self.option.sitegroup[list(site_groups)] = 1
        self.shadows = bool(shadows)
        self.reflections = bool(reflections)
        self.multisample = bool(multisample)
        self._renderer: Any = None
        self._model: Any = None
        self._scene_camera: str | None = None

    def _get(self, model: Any) -> Any:
        import mujoco

        if self._renderer is None or self._model is not model:
            self.close()
            view = model.vis.global_
            view.offwidth = max(view.offwidth, self.width)
            view.offheight = max(view.offheight, self.height)
            samples = view_samples = model.vis.quality.offsamples
            if not self.multisample:
                view_samples = 0  # read when the context is made: set it for this one only
            model.vis.quality.offsamples = view_samples
            try:
                self._renderer = mujoco.Renderer(model, height=self.height, width=self.width)
            finally:
                model.vis.quality.offsamples = samples
            flags = self._renderer.scene.flags
            flags[mujoco.mjtRndFlag.mjRND_SHADOW] = self.shadows
            flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = self.reflections
            self._model = model
        sync_material_textures(self._renderer, model)
        return self._renderer

    def rgb(self, model: Any, data: Any, camera: str) -> np.ndarray:
        """``(height, width, 3)`` uint8 image of ``camera``, right side up."""
        renderer = self._get(model)
        renderer.disable_segmentation_rendering()
        renderer.update_scene(data, camera=camera, scene_option=self.option)
        self._scene_camera = camera
        image: np.ndarray = renderer.render()
        return image

    def segmentation(
        self, model: Any, data: Any, camera: str, *, reuse: bool = False
    ) -> np.ndarray:
        """``(height, width, 2)`` int32: object id and object type per pixel (``-1``: background).

        Args:
            model: The live model.
            data: The live data.
            camera: Camera name.
            reuse: Render the scene the last :meth:`rgb` call of the same camera built, without
                updating it (the caller guarantees ``data`` has not changed since).
        """
        renderer = self._get(model)
        if not (reuse and self._scene_camera == camera):
            renderer.update_scene(data, camera=camera, scene_option=self.option)
            self._scene_camera = camera
        renderer.enable_segmentation_rendering()
        try:
            image: np.ndarray = renderer.render()
        finally:
            renderer.disable_segmentation_rendering()
        return image

    def close(self) -> None:
        """Frees the GL context (safe to call twice)."""
        if self._renderer is not None:
            self._renderer.close()
        self._renderer = None
        self._model = None
        self._scene_camera = None
