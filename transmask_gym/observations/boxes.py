"""Bounding boxes of a scene's objects per camera: from a segmentation render, or projected.

- :data:`BOX_SIZE`: numbers per (object, camera) box: ``[x0, y0, x1, y1, visible]``.
- :func:`segmentation_boxes`: boxes of the visible pixels of each object in a segmentation image.
- :class:`BoxProjector`: boxes from each object's geometry bounds through the camera's pinhole
  model, without rendering.
- :func:`box_iou`: intersection over union of two boxes.

The box code. Coordinates are normalised to the image, ``x`` from the left edge and ``y`` from
the top edge, both in ``[0, 1]``; pixel ``(row r, column c)`` covers ``[c/W, (c+1)/W]`` by
``[r/H, (r+1)/H]``. ``visible`` is 1 when the object covers at least one pixel. An object that is
not visible (outside the view, or hidden behind others in a rendered box) is coded as **all five
numbers 0**: a zero-area box in the top-left corner with the flag off, which the flag tells apart
from any real box.

Projected boxes bound the 8 corners of every geom's (and site's) axis-aligned box in its own frame
after projection, rounded to the pixel grid as the renderer rasterises (a pixel counts when its
centre is covered), so they contain the rendered silhouette: tight for boxes, looser for meshes
and cylinders, and blind to occlusion. Spheres are bounded exactly (tangent planes through the
camera centre). A geom that straddles the camera plane (part in front, part
behind: a table seen from the wrist) is bounded by the whole image.

Example:
    >>> seg = np.full((4, 4, 2), -1, dtype=np.int32)
    >>> seg[1:3, 2, :] = (7, 5)          # geom 7 (type mjOBJ_GEOM) in rows 1-2, column 2
    >>> geom_map = np.full(11, -1); geom_map[7] = 0
    >>> segmentation_boxes(seg, geom_map, np.full(1, -1), 2).tolist()
    [[0.5, 0.25, 0.75, 0.75, 1.0], [0.0, 0.0, 0.0, 0.0, 0.0]]
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from transmask_gym.observations.objects import VisualObject

__all__ = ["BOX_SIZE", "BoxProjector", "box_iou", "segmentation_boxes"]

BOX_SIZE = 5
_OBJ_GEOM = 5  # mujoco.mjtObj.mjOBJ_GEOM
_OBJ_SITE = 6  # mujoco.mjtObj.mjOBJ_SITE
_SPHERE = 2  # mujoco.mjtGeom.mjGEOM_SPHERE
_SIGNS = np.array(
    [[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=np.float64
)


def segmentation_boxes(
    segmentation: np.ndarray, geom_map: np.ndarray, site_map: np.ndarray, n_objects: int
) -> np.ndarray:
    """The box of each object's visible pixels.

    Args:
        segmentation: ``(H, W, 2)`` object id and object type per pixel (``mujoco.Renderer``'s
            segmentation output, right side up).
        geom_map: Object index per geom id (``-1``: none), with a trailing ``-1``.
        site_map: Object index per site id, likewise.
        n_objects: Number of objects.

    Returns:
        ``(n_objects, 5)`` float32 boxes in the module's code.
    """
    ids = segmentation[..., 0]
    types = segmentation[..., 1]
    height, width = ids.shape
    owner = np.where(types == _OBJ_GEOM, geom_map[np.where(types == _OBJ_GEOM, ids, -1)], -1)
    if site_map.size > 1:
        site_owner = site_map[np.where(types == _OBJ_SITE, ids, -1)]
        owner = np.where(types == _OBJ_SITE, site_owner, owner)
    out = np.zeros((n_objects, BOX_SIZE), dtype=np.float32)
    present = np.unique(owner)
    for index in present[present >= 0]:
        hit = owner == index
        rows = np.flatnonzero(hit.any(axis=1))
        cols = np.flatnonzero(hit.any(axis=0))
        out[index] = (
            cols[0] / width,
            rows[0] / height,
            (cols[-1] + 1) / width,
            (rows[-1] + 1) / height,
            1.0,
        )
    return out


def _site_half_extents(model: Any, site: int) -> np.ndarray:
    size = np.asarray(model.site_size[site], dtype=np.float64)
    kind = int(model.site_type[site])
    if kind == 2:  # sphere
        return np.full(3, size[0])
    if kind in (3, 5):  # capsule, cylinder: radius, radius, half length (+ radius for capsule)
        return np.array([size[0], size[0], size[1] + (size[0] if kind == 3 else 0.0)])
    if kind == 4:  # ellipsoid
        return size.copy()
    return size.copy()  # box (6) and anything else: half sizes


class BoxProjector:
    """Projected boxes of fixed objects for fixed cameras (no rendering).

    Args:
        model: The ``mujoco.MjModel``.
        objects: The objects, in output order.
        cameras: Camera names, in output order.
        size: Square image size in pixels (only the aspect matters: 1).
    """

    def __init__(
        self, model: Any, objects: Sequence[VisualObject], cameras: Sequence[str], size: int
    ) -> None:
        import mujoco

        self.n_objects = len(objects)
        self.size = int(size)
        self._cameras = np.array(
            [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, c) for c in cameras], np.int64
        )
        half_tan = np.tan(np.deg2rad(np.asarray(model.cam_fovy)[self._cameras]) / 2.0)
        self._focal = 0.5 / half_tan  # normalised focal length (image height 1)
        self._near = float(model.vis.map.znear * model.stat.extent)
        geoms: list[int] = []
        sites: list[int] = []
        owners: list[int] = []
        corners: list[np.ndarray] = []
        radii: list[float] = []  # spheres are bounded exactly, others by their box's corners
        for index, obj in enumerate(objects):
            for geom in obj.geoms:
                aabb = np.asarray(model.geom_aabb[geom], dtype=np.float64)
                corners.append(aabb[:3] + _SIGNS * aabb[3:])
                geoms.append(int(geom))
                owners.append(index)
                sphere = int(model.geom_type[geom]) == _SPHERE
                radii.append(float(model.geom_size[geom][0]) if sphere else 0.0)
        for index, obj in enumerate(objects):
            for site in obj.sites:
                corners.append(_SIGNS * _site_half_extents(model, int(site)))
                sites.append(int(site))
                owners.append(index)
                sphere = int(model.site_type[site]) == _SPHERE
                radii.append(float(model.site_size[site][0]) if sphere else 0.0)
        owner_array = np.asarray(owners, dtype=np.int64)
        # Elements come geoms first, then sites: order them by object once, here.
        order = np.argsort(owner_array, kind="stable")
        self._elements = np.asarray(geoms + sites, dtype=np.int64)[order]
        self._is_site = (np.arange(len(owners)) >= len(geoms))[order]
        self._geoms = self._elements[~self._is_site]
        self._sites = self._elements[self._is_site]
        self._corners = (np.stack(corners) if corners else np.zeros((0, 8, 3)))[order]
        radius = np.asarray(radii, dtype=np.float64)[order]
        self._spheres = np.flatnonzero(radius > 0)
        self._radii = radius[self._spheres]
        sorted_owner = owner_array[order]
        self._has = np.isin(np.arange(self.n_objects), sorted_owner)
        present = np.flatnonzero(self._has)
        self._starts = np.searchsorted(sorted_owner, present)
        self._corner_counts = 8 * np.bincount(sorted_owner, minlength=self.n_objects)[present]

    def boxes(self, data: Any) -> np.ndarray:
        """``(n_cameras, n_objects, 5)`` float32 boxes in the module's code."""
        if self._sites.size:
            positions = np.empty((self._elements.size, 3))
            rotations = np.empty((self._elements.size, 9))
            positions[~self._is_site] = data.geom_xpos[self._geoms]
            positions[self._is_site] = data.site_xpos[self._sites]
            rotations[~self._is_site] = data.geom_xmat[self._geoms]
            rotations[self._is_site] = data.site_xmat[self._sites]
        else:
            positions = data.geom_xpos[self._geoms]
            rotations = data.geom_xmat[self._geoms]
        rotations = rotations.reshape(-1, 3, 3)
        world = positions[:, None, :] + np.matmul(self._corners, rotations.transpose(0, 2, 1))
        world = world.reshape(-1, 3)  # (E * 8, 3), grouped by object
        cam_rot = np.asarray(data.cam_xmat[self._cameras]).reshape(-1, 3, 3)
        cam_pos = np.asarray(data.cam_xpos[self._cameras])
        # Camera-frame coordinates of every corner, for every camera: (C, E * 8, 3).
        local = np.matmul(world[None] - cam_pos[:, None, :], cam_rot)
        depth = -local[..., 2]
        front = depth > self._near
        scale = self._focal[:, None] / np.where(front, depth, 1.0)
        u = 0.5 + local[..., 0] * scale
        v = 0.5 - local[..., 1] * scale
        cameras, elements = local.shape[0], self._elements.size
        lo = np.stack((np.where(front, u, np.inf), np.where(front, v, np.inf)), axis=-1)
        hi = np.stack((np.where(front, u, -np.inf), np.where(front, v, -np.inf)), axis=-1)
        lo = lo.reshape(cameras, elements, 8, 2).min(axis=2)  # per element: (C, E, 2)
        hi = hi.reshape(cameras, elements, 8, 2).max(axis=2)
        if self._spheres.size:
            self._bound_spheres(positions[self._spheres], cam_pos, cam_rot, lo, hi)
        starts = self._starts
        box_lo = np.minimum.reduceat(lo, starts, axis=1)  # (C, objects with elements, 2)
        box_hi = np.maximum.reduceat(hi, starts, axis=1)
        n_front = np.add.reduceat(front.reshape(cameras, elements, 8).sum(axis=2), starts, axis=1)
        # Rasterise like the renderer: a pixel counts when its centre is covered.
        grid = float(self.size)
        box = np.concatenate((box_lo, box_hi), axis=-1)
        box = np.clip(np.round(np.clip(box, -1.0, 2.0) * grid) / grid, 0.0, 1.0)
        box[(n_front > 0) & (n_front < self._corner_counts)] = (0.0, 0.0, 1.0, 1.0)
        visible = (n_front > 0) & (box[..., 2] > box[..., 0]) & (box[..., 3] > box[..., 1])
        out = np.zeros((self._cameras.size, self.n_objects, BOX_SIZE), dtype=np.float32)
        rows = np.flatnonzero(self._has)
        out[:, rows, :4] = np.where(visible[..., None], box, 0.0)
        out[:, rows, 4] = visible
        return out

    def _bound_spheres(
        self,
        centres: np.ndarray,
        cam_pos: np.ndarray,
        cam_rot: np.ndarray,
        lo: np.ndarray,
        hi: np.ndarray,
    ) -> None:
        """Replaces the corner bounds of spheres in front of a camera by their exact bounds.

        A sphere's image extent along u is set by the two planes through the camera's centre
        and its y axis that touch the sphere: ``tan(atan2(x, d) +- asin(r / hypot(x, d)))``,
        which is ``(x s +- r d) / (d s -+ x r)`` with ``s = sqrt(x^2 + d^2 - r^2)``; v likewise.
        """
        local = np.matmul(centres[None] - cam_pos[:, None, :], cam_rot)  # (C, S, 3)
        depth = -local[..., 2:3]
        radius = self._radii[None, :, None]
        along = local[..., :2]
        root = np.sqrt(np.maximum(along**2 + depth**2 - radius**2, 0.0))
        focal = self._focal[:, None, None]
        low = focal * (along * root - radius * depth) / (depth * root + along * radius)
        high = focal * (along * root + radius * depth) / (depth * root - along * radius)
        ok = (depth > radius + self._near)[..., 0:1]
        exact_lo = np.stack((0.5 + low[..., 0], 0.5 - high[..., 1]), axis=-1)
        exact_hi = np.stack((0.5 + high[..., 0], 0.5 - low[..., 1]), axis=-1)
        lo[:, self._spheres] = np.where(ok, exact_lo, lo[:, self._spheres])
        hi[:, self._spheres] = np.where(ok, exact_hi, hi[:, self._spheres])


def box_iou(a: Sequence[float] | np.ndarray, b: Sequence[float] | np.ndarray) -> float:
    """Intersection over union of two ``[x0, y0, x1, y1, ...]`` boxes (0 when either is empty).

    >>> box_iou([0, 0, 1, 1], [0.5, 0, 1, 1])
    0.5
    """
    ax0, ay0, ax1, ay1 = (float(v) for v in a[:4])
    bx0, by0, bx1, by1 = (float(v) for v in b[:4])
    inter = max(0.0, min(ax1, bx1) - max(ax0, bx0)) * max(0.0, min(ay1, by1) - max(ay0, by0))
    union = (ax1 - ax0) * (ay1 - ay0) + (bx1 - bx0) * (by1 - by0) - inter
    return inter / union if union > 0 else 0.0
