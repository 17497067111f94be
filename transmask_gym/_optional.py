"""Optional dependencies, imported where a part needs them, failing with the extra to install.

- :func:`import_optional`: imports a module of an extra, or raises :class:`MissingExtraError`
  naming ``pip install "transmask-gym[<extra>]"``.
- :func:`require_extra`: checks, without importing them, that an extra's modules are installed.
- :class:`MissingExtraError`: an :class:`ImportError` that says which extra provides the module.
- :data:`EXTRAS`: what each extra of ``pyproject.toml`` gives, for the messages and the docs.

The core install (``pip install transmask-gym``) holds the extractor, its read-out and
:class:`~transmask_gym.rl.MaskObservation`; the simulators, the visual encoders, the diffusion
head, the baselines' libraries and the sweep's statistics are extras, Gymnasium's way
(``gymnasium[mujoco]``, ``DependencyNotInstalled``). A module of an extra is imported through
:func:`import_optional`, at the point the part is used, so that a missing one is reported where
it matters and with its fix.

Example:
    >>> import_optional("json", extra="sweep").__name__
    'json'
    >>> try:
    ...     import_optional("no_such_module_anywhere", extra="metaworld", purpose="Meta-World")
    ... except MissingExtraError as error:
    ...     print(error.extra, "|", str(error).split(": ", 1)[1].split(" (")[0])
    metaworld | pip install "transmask-gym[metaworld]"
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
from types import ModuleType

__all__ = ["EXTRAS", "MissingExtraError", "import_optional", "require_extra"]

EXTRAS: dict[str, str] = {
    "metaworld": "the Meta-World scenes and their scripted experts (Meta-World, MuJoCo)",
    "robosuite": "the robosuite scenes and their experts (robosuite, MuJoCo, h5py)",
    "visual": "camera-based state builders and pixel features (torchvision's ResNet-18)",
    "dp": "the diffusion-policy head (diffusers)",
    "baselines": "the comparison methods with their own libraries (VINN/BYOL, DTW pairs)",
    "sweep": "sweeps, their statistics, tables and reports (PyYAML, pandas, SciPy, ...)",
    "ray": "the Ray backend of the sweep runner",
    "tensorboard": "TensorBoard logs of `transmask-gym rl --tensorboard`",
    "lerobot": "exporting and reading LeRobot datasets (pyarrow, OpenCV)",
    "all": "every part above (what `uv sync` in a checkout installs)",
}
"""Each extra of the package and what it gives."""


class MissingExtraError(ImportError):
    """A part of the package was used whose extra is not installed.

    Attributes:
        extra: The extra that provides the missing module (a key of :data:`EXTRAS`).
    """

    def __init__(self, message: str, *, name: str, extra: str) -> None:
        super().__init__(message, name=name)
        self.extra = extra


def import_optional(module: str, *, extra: str, purpose: str | None = None) -> ModuleType:
    """Imports ``module``, which the extra ``extra`` installs.

    Args:
        module: The dotted module name (``"mujoco"``, ``"torchvision.models"``).
        extra: The extra of ``transmask-gym`` that provides it (a key of :data:`EXTRAS`).
        purpose: What needs it, for the message (default: the extra's description).

    Returns:
        The imported module.

    Raises:
        ValueError: When ``extra`` is not one of the package's extras (a bug in the caller).
        MissingExtraError: When the module (or a module it needs) is not installed, naming
            ``pip install "transmask-gym[<extra>]"``.
    """
    _check_extra(extra)
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as error:
        raise _missing(error.name or module, extra, purpose) from error


def require_extra(extra: str, *modules: str, purpose: str | None = None) -> None:
    """Checks that the top-level ``modules`` of ``extra`` are installed, without importing them.

    For a module that must not be imported yet (a simulator, before its GL back end is chosen).

    Args:
        extra: The extra of ``transmask-gym`` that provides them (a key of :data:`EXTRAS`).
        *modules: Top-level module names (``"mujoco"``, ``"metaworld"``).
        purpose: What needs them, for the message (default: the extra's description).

    Raises:
        ValueError: When ``extra`` is not one of the package's extras (a bug in the caller).
        MissingExtraError: For the first module that is not installed.
    """
    _check_extra(extra)
    for module in modules:
        blocked = module in sys.modules and sys.modules[module] is None  # Python's "not here"
        if blocked or importlib.util.find_spec(module) is None:
            raise _missing(module, extra, purpose)


def _check_extra(extra: str) -> None:
    if extra not in EXTRAS:
        raise ValueError(f"unknown extra {extra!r}; the extras are {sorted(EXTRAS)}.")


def _missing(module: str, extra: str, purpose: str | None) -> MissingExtraError:
    what = purpose or EXTRAS[extra]
    return MissingExtraError(
        f"The optional module {module!r} is not installed (for {what[0].lower()}{what[1:]}): "
        f'pip install "transmask-gym[{extra}]" (or, in a checkout, uv sync --extra {extra}).',
        name=module,
        extra=extra,
    )
