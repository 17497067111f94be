"""Chooses MuJoCo's OpenGL back end before MuJoCo is imported, and keeps Triton out of the way.

- :func:`prepare_simulator`: what a module calls before it imports a simulator: checks that the
  simulator's extra is installed, blocks Triton without CUDA and picks the GL back end.
- :func:`configure_default_gl`: picks a headless back end where none was chosen, and checks that
  the chosen one can load; when it cannot, rendering is switched off with a clear reason.
- :func:`gl_unavailable_reason`: why rendering is off (``None`` when it is available).
- :func:`require_gl`: raises :class:`RenderingUnavailableError` (what to install, which
  ``MUJOCO_GL`` to pick) before anything tries to render without a back end.
- :func:`block_triton_without_cuda`: keeps Triton from being imported on a machine without CUDA.
- :class:`RenderingUnavailableError`.

Why the back end is checked. ``import mujoco`` imports the back end that ``MUJOCO_GL`` names,
and with ``MUJOCO_GL=osmesa`` on a machine without ``libOSMesa`` it fails deep in PyOpenGL
(``'NoneType' object has no attribute 'glGetError'``), even for a scene that never renders. The
library is loaded here the way PyOpenGL loads it; when that fails, ``MUJOCO_GL`` is set to
``disable`` (simulation works, rendering does not) and the reason is kept in the environment
variable ``TRANSMASK_GYM_GL_UNAVAILABLE``, so worker processes know it too.

Why Triton is blocked. Mesa's OSMesa and software EGL load Mesa's LLVM; Triton, which torch
imports with ``torch._dynamo`` (on the first optimiser step), loads its own LLVM. In one process
the second to load crashes with a segmentation fault, whichever comes first. Triton is of no use
without a CUDA device, so there (once a scene is built, or a scene's demonstrations are loaded)
``sys.modules["triton"]`` is set to ``None``: ``import triton``
raises ``ImportError`` and ``importlib.util.find_spec("triton")`` returns ``None``, which torch
treats as "Triton is not installed". ``TRANSMASK_GYM_ALLOW_TRITON=1`` keeps Triton importable.

When. Nothing here runs on ``import transmask_gym``: a process that never builds a scene keeps
its ``MUJOCO_GL`` and its Triton. :func:`prepare_simulator` runs at the top of each module that
imports a simulator (so before MuJoCo, whichever scene is built first), and
:func:`block_triton_without_cuda` also where demonstrations are loaded from the cache (a run
that trains on cached demonstrations would otherwise import Triton before its first scene).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import sys

import torch

from transmask_gym._optional import require_extra
from transmask_gym.noise import quiet_robosuite

__all__ = [
    "GL_UNAVAILABLE_VARIABLE",
    "RenderingUnavailableError",
    "block_triton_without_cuda",
    "configure_default_gl",
    "gl_unavailable_reason",
    "prepare_simulator",
    "require_gl",
]

_SIMULATOR_MODULES: dict[str, tuple[str, ...]] = {
    "metaworld": ("mujoco", "metaworld"),
    "robosuite": ("mujoco", "robosuite", "h5py"),
}
"""The modules each simulator extra must provide before its scenes can be built."""

GL_UNAVAILABLE_VARIABLE = "TRANSMASK_GYM_GL_UNAVAILABLE"
"""Environment variable with the reason rendering is off (set by :func:`configure_default_gl`)."""

_DISABLED = ("disable", "disabled", "off", "false", "0")

# Back end -> (library PyOpenGL loads, what provides it on Debian/Ubuntu).
_HEADLESS_LIBRARIES: dict[str, tuple[str, str]] = {
    "osmesa": ("OSMesa", "apt-get install libosmesa6"),
    "egl": ("EGL", "apt-get install libegl1 (with a GPU driver, or libegl-mesa0 for CPU)"),
}


class RenderingUnavailableError(RuntimeError):
    """Rendering was asked for, but no OpenGL back end could be loaded."""


def _library_loads(name: str) -> bool:
    """Whether the library ``lib<name>.so`` loads, looked up the way PyOpenGL looks it up.

    Once Triton is imported, loading Mesa would crash the process (see the module docstring), so
    then the library is only looked up, not loaded.
    """
    found = ctypes.util.find_library(name)
    if sys.modules.get("triton") is not None:
        return found is not None
    candidates = [f"lib{name}.so"]
    if found:
        candidates.append(found)
    candidates += [f"lib{name}.so.{version}" for version in range(12, 0, -1)]
    for candidate in candidates:
        try:
            ctypes.CDLL(candidate, mode=ctypes.RTLD_GLOBAL)
        except OSError:
            continue
        return True
    return False


def _mujoco_imported() -> bool:
    return "mujoco" in sys.modules


def configure_default_gl() -> str | None:
    """Picks a headless GL back end when none was chosen, and checks that it loads.

    An explicit ``MUJOCO_GL`` is kept when its library loads. Without one and without
    ``DISPLAY``, OSMesa is used where it loads (CPU rendering), else EGL (GPU, or Mesa's
    software EGL). When the chosen back end cannot load, or none can, ``MUJOCO_GL`` becomes
    ``disable`` so that MuJoCo, Meta-World and robosuite import and simulate, and
    :func:`require_gl` explains what to install when something asks to render. Nothing changes
    once MuJoCo has been imported (its back end is fixed then).

    Returns:
        The back end now in ``MUJOCO_GL`` (``"disable"`` when none loads), or ``None`` when
        ``DISPLAY`` is set and nothing was chosen (MuJoCo's own default, GLFW, applies).
    """
    requested = os.environ.get("MUJOCO_GL", "").strip().lower()
    if requested in _DISABLED:
        return requested
    if _mujoco_imported():
        return requested or None
    if requested:
        if requested not in _HEADLESS_LIBRARIES:
            return requested  # glfw, glx, ...: a display back end, MuJoCo checks it
        library, package = _HEADLESS_LIBRARIES[requested]
        if _library_loads(library):
            return requested
        _disable_rendering(
            f"MUJOCO_GL={requested} was chosen, but lib{library} cannot be loaded: {package}, "
            f"or choose another back end ({_other_backends(requested)})."
        )
        return "disable"
    if os.environ.get("DISPLAY"):
        return None
    platform = os.environ.get("PYOPENGL_PLATFORM", "").strip().lower()
    order = sorted(_HEADLESS_LIBRARIES, key=lambda backend: backend != platform)
    for backend in order:
        library = _HEADLESS_LIBRARIES[backend][0]
        if _library_loads(library):
            os.environ["MUJOCO_GL"] = backend
            os.environ["PYOPENGL_PLATFORM"] = backend
            return backend
    _disable_rendering(
        "No headless OpenGL back end loads on this machine: install OSMesa for CPU rendering "
        "(apt-get install libosmesa6, then MUJOCO_GL=osmesa) or EGL for a GPU (MUJOCO_GL=egl)."
    )
    return "disable"


def _other_backends(backend: str) -> str:
    others = [f"MUJOCO_GL={name}" for name in _HEADLESS_LIBRARIES if name != backend]
    return ", ".join(others)


def _disable_rendering(reason: str) -> None:
    os.environ["MUJOCO_GL"] = "disable"
    os.environ.pop("PYOPENGL_PLATFORM", None)
    os.environ[GL_UNAVAILABLE_VARIABLE] = reason


def gl_unavailable_reason() -> str | None:
    """Why rendering is switched off in this process, or ``None`` when a back end is set."""
    reason = os.environ.get(GL_UNAVAILABLE_VARIABLE)
    if reason:
        return reason
    if os.environ.get("MUJOCO_GL", "").strip().lower() in _DISABLED:
        return "MUJOCO_GL disables rendering; set MUJOCO_GL=osmesa (CPU) or MUJOCO_GL=egl (GPU)."
    return None


def require_gl(what: str = "Rendering") -> None:
    """Raises :class:`RenderingUnavailableError` when no back end can render.

    Args:
        what: What needs rendering, for the message (e.g. ``"render_mode='rgb_array'"``).

    Raises:
        RenderingUnavailableError: With the reason and the fix.
    """
    reason = gl_unavailable_reason()
    if reason is not None:
        raise RenderingUnavailableError(f"{what} needs OpenGL. {reason}")


def _cuda_available() -> bool:
    return bool(torch.cuda.is_available())


def block_triton_without_cuda() -> bool:
    """Makes ``import triton`` fail on a machine without a CUDA device (see the module docstring).

    Nothing happens when Triton is already imported, when ``TRANSMASK_GYM_ALLOW_TRITON=1``, or
    when CUDA is available.

    Returns:
        Whether Triton is blocked in this process.
    """
    if sys.modules.get("triton", ...) is None:
        return True
    if "triton" in sys.modules or os.environ.get("TRANSMASK_GYM_ALLOW_TRITON") == "1":
        return False
    if _cuda_available():
        return False
    sys.modules["triton"] = None  # type: ignore[assignment]
    return True


def prepare_simulator(extra: str) -> None:
    """Readies this process for the simulator of ``extra`` (``"metaworld"`` or ``"robosuite"``).

    Called at the top of every module that imports a simulator, before the import: raises
    :class:`~transmask_gym._optional.MissingExtraError` when the extra is not installed, then
    (robosuite) drops robosuite's import-time warnings,
    :func:`block_triton_without_cuda` and :func:`configure_default_gl`. Calling it again costs
    nothing once MuJoCo is imported.

    Args:
        extra: The simulator's extra.

    Raises:
        ValueError: When ``extra`` is not a simulator extra.
        MissingExtraError: Naming ``pip install "transmask-gym[<extra>]"``.
    """
    if extra not in _SIMULATOR_MODULES:
        known = sorted(_SIMULATOR_MODULES)
        raise ValueError(f"{extra!r} is not a simulator extra: one of {known}.")
    require_extra(extra, *_SIMULATOR_MODULES[extra])
    if extra == "robosuite":
        quiet_robosuite()  # its import-time warnings are noise
    block_triton_without_cuda()
    configure_default_gl()
