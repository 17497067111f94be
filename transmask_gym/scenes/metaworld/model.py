"""The MjSpec edit that turns a Meta-World model into a TransMask scene model.

- :class:`SceneEdit`: what the edit adds (data).
- :func:`edit_spec`: adds distractors, table textures and cameras to a Meta-World ``MjSpec``.
- :func:`distractor_name`, :func:`table_texture_name`: names of the added elements.
- :func:`calibrate_wrist_camera`: fixes the wrist camera's world-frame offset and orientation.
- :data:`FRONT_CAMERA`, :data:`WRIST_CAMERA`, :data:`TABLE_MATERIAL`, :data:`BLOCK_HALF_SIZE`.

What the edit does:

- Distractors: ``distractor_i`` bodies with a free joint, appended after every Meta-World body, so
  that the object's ``qpos`` slots (Meta-World hard-codes ``qpos[9:12]``) are unchanged. Each has
  an explicit inertial (the scene's ``inertiagrouprange`` leaves new geoms without mass). Plain
  distractors are cubes of :data:`BLOCK_HALF_SIZE` in the colours of
  :func:`transmask_gym.scenes.colors.distractor_rgba`; look-alike distractors copy the target's
  geoms (shape, size, material, colour), with their collision geoms made to collide with the
  table. They are parked off the workspace until the scene places them at reset.
- Table textures: every texture of :data:`~transmask_gym.scenes.metaworld.tasks.METAWORLD_TABLES`
  is declared once (Meta-World's ``T_table`` serves ``"wood"``), and every generated one of
  :data:`~transmask_gym.scenes.generated_tables.GENERATED_TABLES` from its pixels. Switching
  the table material's ``mat_texid`` then changes the table without re-uploading anything to
  the GL context.
- Cameras: Meta-World's ``corner`` camera renders upside down (its y axis points down); its axes
  are negated, which turns the image by 180 degrees into the right orientation. A
  :data:`FRONT_CAMERA` is added that looks at the workspace from across the table, and a
  :data:`WRIST_CAMERA` on the hand body that looks down and ahead past the fingers. The wrist
  camera tracks the hand (MuJoCo's ``track`` mode: it moves with the hand, its orientation stays
  fixed in the world, as the Sawyer hand's does), right side up: the image's top is away from
  the robot. :func:`calibrate_wrist_camera` sets its offset and orientation on the compiled model.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from transmask_gym._gl import prepare_simulator

prepare_simulator("metaworld")  # the extra is there, the GL back end chosen: then MuJoCo

import mujoco  # noqa: E402

from transmask_gym.scenes.colors import distractor_rgba  # noqa: E402
from transmask_gym.scenes.generated_tables import (  # noqa: E402
    GENERATED_TABLES,
    generated_table_image,
)
from transmask_gym.scenes.metaworld.tasks import METAWORLD_TABLES, WORKSPACE_CENTER  # noqa: E402

__all__ = [
    "BLOCK_HALF_SIZE",
    "BLOCK_MASS",
    "FRONT_CAMERA",
    "TABLE_MATERIAL",
    "WRIST_CAMERA",
    "SceneEdit",
    "calibrate_wrist_camera",
    "distractor_name",
    "edit_spec",
    "table_texture_name",
]

BLOCK_HALF_SIZE = 0.02
"""Half edge length (m) of a plain distractor cube: the size of Meta-World's puck."""

BLOCK_MASS = 0.1
"""Mass (kg) of every distractor."""

TABLE_MATERIAL = "table_wood"
"""Meta-World's table material, whose texture the scene switches."""

FRONT_CAMERA = "transmask_front"
"""Name of the added static camera; the scene's default camera."""

WRIST_CAMERA = "transmask_wrist"
"""Name of the added wrist camera, on Meta-World's ``hand`` body."""

_WRIST_BODY = "hand"
_WRIST_OFFSET = (0.0, -0.03, 0.05)  # world frame, from the hand body's origin
_WRIST_LOOK = (0.0, 0.35, -1.0)  # viewing direction, world frame
_WRIST_FOVY = 80.0
_FRONT_CAMERA_POS = (0.0, 1.25, 0.6)
_FRONT_CAMERA_LOOKAT = (WORKSPACE_CENTER[0], WORKSPACE_CENTER[1] - 0.05, 0.0)
_PARKING_XY = tuple((x, 0.3 + 0.12 * j) for x in (0.45, 0.6) for j in range(4))
_TEXTURE_DIR_NAME = "textures"


@dataclass(frozen=True)
class SceneEdit:
    """What :func:`edit_spec` adds to a Meta-World model.

    Attributes:
        distractors: Number of distractor bodies.
        lookalike: Copy the target's geoms instead of using coloured cubes.
        target_joint: The target's joint (its body's geoms are copied for look-alikes); ``None``
            where the task names none (look-alikes are then refused by the scene).
        rest_z: Height of a distractor body's origin when it rests on the table.
        width: Offscreen framebuffer width in pixels.
        height: Offscreen framebuffer height in pixels.
    """

    distractors: int
    lookalike: bool
    target_joint: str | None
    rest_z: float
    width: int
    height: int


def distractor_name(index: int) -> str:
    """Body (and joint prefix) name of distractor ``index``."""
    return f"distractor_{index}"


def table_texture_name(table: str) -> str:
    """Texture name in the compiled model of the table texture ``table``."""
    return "T_table" if table == "wood" else f"T_table_{table}"


def edit_spec(spec: mujoco.MjSpec, edit: SceneEdit, textures_dir: Path) -> None:
    """Adds distractors, table textures and cameras to a Meta-World model spec, in place.

    Args:
        spec: The spec of a Meta-World task model (``MjSpec.from_file(env.model_name)``).
        edit: What to add.
        textures_dir: Meta-World's ``assets/textures`` folder.
    """
    _add_table_textures(spec, textures_dir)
    _fix_corner_camera(spec)
    _add_front_camera(spec)
    _add_wrist_camera(spec)
    footprint = None
    if edit.lookalike and edit.target_joint is not None:
        footprint = _target_geoms(spec, edit.target_joint)
    for index in range(edit.distractors):
        _add_distractor(spec, index, footprint, edit.rest_z)
    spec.visual.global_.offwidth = max(spec.visual.global_.offwidth, edit.width)
    spec.visual.global_.offheight = max(spec.visual.global_.offheight, edit.height)


def _add_table_textures(spec: mujoco.MjSpec, textures_dir: Path) -> None:
    for table, filename in METAWORLD_TABLES.items():
        if table == "wood":
            continue
        path = textures_dir / filename
        if not path.is_file():
            raise FileNotFoundError(f"Meta-World texture {path} is missing; reinstall metaworld.")
        spec.add_texture(
            name=table_texture_name(table), type=mujoco.mjtTexture.mjTEXTURE_CUBE, file=str(path)
        )
    for table in GENERATED_TABLES:
        face = generated_table_image(table)
        texture = spec.add_texture(
            name=table_texture_name(table),
            type=mujoco.mjtTexture.mjTEXTURE_CUBE,
            width=face.shape[1],
            height=6 * face.shape[0],
            nchannel=3,
        )
        texture.data = np.ascontiguousarray(np.tile(face, (6, 1, 1))).tobytes()


def _fix_corner_camera(spec: mujoco.MjSpec) -> None:
    camera = spec.camera("corner")
    if camera is None:
        return
    # xyaxes="-1 1 0 -0.2 -0.2 -1" in Meta-World: negating both axes turns the image by 180 deg.
    camera.alt.type = mujoco.mjtOrientation.mjORIENTATION_XYAXES
    camera.alt.xyaxes = [1.0, -1.0, 0.0, 0.2, 0.2, 1.0]


def _look_axes(backward: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Camera x (right), y (up), z (backward) axes for a view along ``-backward``, level."""
    backward = backward / np.linalg.norm(backward)
    right = np.cross(np.array([0.0, 0.0, 1.0]), backward)
    right /= np.linalg.norm(right)
    return right, np.cross(backward, right), backward


def _add_front_camera(spec: mujoco.MjSpec) -> None:
    position = np.asarray(_FRONT_CAMERA_POS)
    right, up, _ = _look_axes(position - np.asarray(_FRONT_CAMERA_LOOKAT))
    camera = spec.worldbody.add_camera(name=FRONT_CAMERA, pos=position.tolist(), fovy=50.0)
    camera.alt.type = mujoco.mjtOrientation.mjORIENTATION_XYAXES
    camera.alt.xyaxes = [*right.tolist(), *up.tolist()]


def _add_wrist_camera(spec: mujoco.MjSpec) -> None:
    hand = spec.body(_WRIST_BODY)
    if hand is None:
        raise ValueError(f"The Meta-World model has no body {_WRIST_BODY!r} for the wrist camera.")
    hand.add_camera(name=WRIST_CAMERA, mode=mujoco.mjtCamLight.mjCAMLIGHT_TRACK, fovy=_WRIST_FOVY)


def calibrate_wrist_camera(model: mujoco.MjModel) -> None:
    """Sets :data:`WRIST_CAMERA`'s world offset from the hand and its fixed world orientation.

    A ``track`` camera keeps ``cam_pos0`` (offset from its body, world frame) and ``cam_mat0``
    (world orientation), which the compiler derives from the model's reference pose; they are
    set here directly so the view does not depend on that pose.
    """
    camera = model.camera(WRIST_CAMERA).id
    right, up, backward = _look_axes(-np.asarray(_WRIST_LOOK, dtype=np.float64))
    model.cam_pos0[camera] = _WRIST_OFFSET
    model.cam_mat0[camera] = np.column_stack((right, up, backward)).ravel()


@dataclass(frozen=True)
class _GeomCopy:
    kwargs: dict[str, Any]
    collides: bool


def _target_geoms(spec: mujoco.MjSpec, target_joint: str) -> list[_GeomCopy]:
    """The geoms of the target joint's body, as keyword sets for ``add_geom``."""
    joint = spec.joint(target_joint)
    if joint is None:
        raise ValueError(f"The Meta-World model has no joint {target_joint!r}.")
    copies: list[_GeomCopy] = []
    for geom in joint.parent.geoms:
        copies.append(
            _GeomCopy(
                kwargs={
                    "type": geom.type,
                    "size": np.array(geom.size).tolist(),
                    "pos": np.array(geom.pos).tolist(),
                    "quat": np.array(geom.quat).tolist(),
                    "meshname": geom.meshname,
                    "material": geom.material,
                    "rgba": np.array(geom.rgba).tolist(),
                    "group": geom.group,
                    "friction": np.array(geom.friction).tolist(),
                    "condim": geom.condim,
                    "solref": np.array(geom.solref).tolist(),
                    "solimp": np.array(geom.solimp).tolist(),
                },
                collides=bool(geom.contype or geom.conaffinity),
            )
        )
    return copies


def _add_distractor(
    spec: mujoco.MjSpec, index: int, footprint: list[_GeomCopy] | None, rest_z: float
) -> None:
    x, y = _PARKING_XY[index % len(_PARKING_XY)]
    body = spec.worldbody.add_body(name=distractor_name(index), pos=[x, y, rest_z])
    body.add_freejoint(name=f"{distractor_name(index)}_joint")
    inertia = BLOCK_MASS * (2.0 * BLOCK_HALF_SIZE) ** 2 / 6.0
    body.mass = BLOCK_MASS
    body.inertia = [inertia, inertia, inertia]
    # A set `ipos` marks the inertial as given (NaN means "compute it from the geoms").
    centre = [0.0, 0.0, 0.0]
    if footprint is not None:
        centre = np.mean([copy.kwargs["pos"] for copy in footprint], axis=0).tolist()
    body.ipos = centre
    body.iquat = [1.0, 0.0, 0.0, 0.0]
    body.explicitinertial = True
    if footprint is None:
        body.add_geom(
            name=f"{distractor_name(index)}_geom",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[BLOCK_HALF_SIZE] * 3,
            rgba=list(distractor_rgba(index)),
            contype=1,
            conaffinity=1,
            condim=4,
            friction=[1.0, 0.1, 0.002],
            solref=[0.01, 1.0],
            solimp=[0.99, 0.99, 0.01, 0.5, 2.0],
        )
        return
    for number, copy in enumerate(footprint):
        flag = 1 if copy.collides else 0
        body.add_geom(
            name=f"{distractor_name(index)}_geom{number}",
            contype=flag,
            conaffinity=flag,
            **copy.kwargs,
        )
