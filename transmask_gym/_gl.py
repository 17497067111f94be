"""Chooses MuJoCo's OpenGL back end before MuJoCo is imported.

- :func:`configure_default_gl`: sets ``MUJOCO_GL`` / ``PYOPENGL_PLATFORM`` where unset and headless.
- :func:`load_torch_compiler_before_osmesa`: the load order that keeps OSMesa and torch apart.
"""

from __future__ import annotations

import ctypes.util
import os

__all__ = ["configure_default_gl", "load_torch_compiler_before_osmesa"]


def configure_default_gl() -> str | None:
    """Picks a headless GL back end when the user chose none and there is no display.

    An explicit ``MUJOCO_GL`` always wins. Without one and without ``DISPLAY``, OSMesa is used
    where ``libOSMesa`` is installed (CPU rendering), else EGL where ``libEGL`` is (GPU, or
    Mesa's software EGL). With neither, nothing is set: simulation works, rendering will not.

    Returns:
        The back end now in ``MUJOCO_GL``, or ``None`` when none was chosen.
    """
    if "MUJOCO_GL" in os.environ:
        return os.environ["MUJOCO_GL"]
    if os.environ.get("DISPLAY"):
        return None
    if ctypes.util.find_library("OSMesa"):
        backend = "osmesa"
    elif ctypes.util.find_library("EGL"):
        backend = "egl"
    else:
        return None
    os.environ["MUJOCO_GL"] = backend
    os.environ.setdefault("PYOPENGL_PLATFORM", backend)
    return backend


def load_torch_compiler_before_osmesa() -> None:
    """Imports ``torch._dynamo`` (and with it Triton's LLVM) before MuJoCo can load OSMesa.

    torch imports its compiler stack on the first ``torch.optim.Adam`` step. If a MuJoCo scene
    has already loaded Mesa's OSMesa, whose LLVM differs, that import crashes the process with a
    segmentation fault (seen with Mesa's LLVM 15). Importing it first avoids the clash; it is
    only done when OSMesa is the back end.
    """
    if os.environ.get("MUJOCO_GL") == "osmesa":
        import torch._dynamo  # noqa: F401
