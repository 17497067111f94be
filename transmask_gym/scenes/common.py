"""Helpers shared by the scenes of every MuJoCo-based simulator.

- :func:`material_id` / :func:`texture_id`: ids by name on a live ``mujoco.MjModel``, with errors
  that list the known names.
- :func:`set_material_texture`: switches the texture a material shows (``model.mat_texid``, and
  the copy in each rendering context), so a table texture changes without rebuilding the model.
- :func:`material_texture`: the name of the texture a material shows now.
- :func:`upright`: turns an image that MuJoCo's OpenGL read-back returns bottom-up right side up.
- :func:`canonical_quat`: a unit quaternion in the hemisphere of a reference (by default the
  identity: a non-negative scalar part); ``q`` and ``-q`` are the same rotation and the state
  should not jump between them. Pick a reference far from the orientations met: a gripper that
  points down has a scalar part near 0, so the identity's hemisphere flips it at random.

No texture needs uploading: MuJoCo uploads every texture of the model when a rendering context is
made. But the context keeps its own copy of ``mat_texid`` (``MjrContext.mat_texid``) and renders
from it, so a switch must update the live contexts too.

Example:
    >>> import mujoco
    >>> xml = '''<mujoco><asset>
    ...   <texture name="a" builtin="flat" rgb1="1 0 0" width="8" height="8"/>
    ...   <texture name="b" builtin="flat" rgb1="0 0 1" width="8" height="8"/>
    ...   <material name="table" texture="a"/></asset>
    ...   <worldbody><geom size="1 1 0.1" type="box" material="table"/></worldbody></mujoco>'''
    >>> model = mujoco.MjModel.from_xml_string(xml)
    >>> material_texture(model, "table")
    'a'
    >>> set_material_texture(model, "table", "b")
    >>> material_texture(model, "table")
    'b'
    >>> canonical_quat([-0.6, 0.0, 0.0, -0.8]).tolist()
    [0.6, -0.0, -0.0, 0.8]
    >>> canonical_quat([0.02, -0.7, -0.71, 0.0], reference=(0.0, 0.7071, 0.7071, 0.0)).tolist()
    [-0.02, 0.7, 0.71, -0.0]
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = [
    "canonical_quat",
    "material_id",
    "material_texture",
    "set_material_texture",
    "texture_id",
    "upright",
]

# mjtTextureRole.mjTEXROLE_RGB: the colour slot of a material's texture ids (MuJoCo >= 3.2).
_TEXROLE_RGB = 1


def _object_id(model: Any, kind: str, name: str) -> int:
    """The id of the named ``kind`` (``"material"``, ``"texture"``) element, or a clear error."""
    import mujoco

    obj_type = {"material": mujoco.mjtObj.mjOBJ_MATERIAL, "texture": mujoco.mjtObj.mjOBJ_TEXTURE}
    index = int(mujoco.mj_name2id(model, obj_type[kind], name))
    if index < 0:
        count = model.nmat if kind == "material" else model.ntex
        known = [mujoco.mj_id2name(model, obj_type[kind], i) for i in range(count)]
        raise KeyError(f"The model has no {kind} named {name!r}; known {kind}s: {known}.")
    return index


def material_id(model: Any, name: str) -> int:
    """Id of material ``name`` in ``model`` (a ``KeyError`` lists the known materials)."""
    return _object_id(model, "material", name)


def texture_id(model: Any, name: str) -> int:
    """Id of texture ``name`` in ``model`` (a ``KeyError`` lists the known textures)."""
    return _object_id(model, "texture", name)


def _texid_slot(model: Any, material: int) -> tuple[int, ...]:
    """Index of the colour-texture entry of a material in ``model.mat_texid`` (any MuJoCo 3.x)."""
    return (material, _TEXROLE_RGB) if np.ndim(model.mat_texid) == 2 else (material,)


def set_material_texture(
    model: Any, material: str, texture: str, contexts: Sequence[Any] = ()
) -> None:
    """Makes ``material`` show ``texture``, on the live model (no recompilation).

    A MuJoCo rendering context copies ``mat_texid`` when it is made and renders from its copy:
    pass every live ``mujoco.MjrContext`` that renders ``model`` so that it shows the switch too.

    Args:
        model: A ``mujoco.MjModel``; both names must be declared in it.
        material: Material name, e.g. the table's.
        texture: Texture name.
        contexts: Rendering contexts of ``model`` to update as well.
    """
    index = material_id(model, material)
    texture_index = texture_id(model, texture)
    model.mat_texid[_texid_slot(model, index)] = texture_index
    roles = model.mat_texid.shape[1] if np.ndim(model.mat_texid) == 2 else 1
    for context in contexts:
        context.mat_texid[index * roles + (_TEXROLE_RGB if roles > 1 else 0)] = texture_index


def material_texture(model: Any, material: str) -> str | None:
    """Name of the texture ``material`` shows now, or ``None`` when it has none."""
    import mujoco

    index = int(model.mat_texid[_texid_slot(model, material_id(model, material))])
    if index < 0:
        return None
    name: str = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_TEXTURE, index)
    return name


def upright(image: np.ndarray) -> np.ndarray:
    """An image read back from OpenGL bottom row first, turned right side up (a contiguous copy)."""
    return np.ascontiguousarray(image[::-1])


def canonical_quat(
    quat: Sequence[float] | np.ndarray, reference: Sequence[float] | None = None
) -> np.ndarray:
    """``quat`` (scalar first), negated where needed to lie in ``reference``'s hemisphere.

    Without a reference, the scalar part is made non-negative (the identity's hemisphere).
    """
    array = np.asarray(quat, dtype=np.float64)
    side = array[0] if reference is None else float(np.dot(array, reference))
    return -array if side < 0.0 else array.copy()
