"""What produced a file: package versions recorded in manifests and results.

- :func:`package_versions`: the installed versions of the packages that shape the numbers.

Example:
    >>> "numpy" in package_versions()
    True
"""

from __future__ import annotations

import platform
from importlib import metadata

__all__ = ["TRACKED_PACKAGES", "package_versions"]

TRACKED_PACKAGES = (
    "transmask-gym",
    "numpy",
    "torch",
    "gymnasium",
    "stable-baselines3",
    "imitation",
    "mujoco",
    "metaworld",
    "robosuite",
)


def package_versions() -> dict[str, str]:
    """Python's and each tracked package's version (``"missing"`` where not installed)."""
    versions = {"python": platform.python_version()}
    for name in TRACKED_PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = "missing"
    return versions
