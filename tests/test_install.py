"""The environment resolves imitation's pins against Meta-World's, and BC needs nothing excluded."""

from __future__ import annotations

import subprocess
import sys
from importlib import metadata

from packaging.version import Version

EXCLUDED = ("sacred", "tensorboard", "huggingface_sb3", "optuna", "datasets", "seals")


def test_overridden_versions_are_installed_together():
    assert Version(metadata.version("imitation")) == Version("1.0.1")
    assert Version(metadata.version("gymnasium")) >= Version("1.1")
    assert Version(metadata.version("stable-baselines3")) >= Version("2.4")
    assert Version(metadata.version("metaworld")) == Version("3.1.1")
    assert Version(metadata.version("robosuite")) == Version("1.5.2")


def test_bc_and_the_package_import_without_the_excluded_dependencies():
    code = (
        "import sys, transmask_gym, robosuite.wrappers\n"
        "from imitation.algorithms import bc\n"
        "from imitation.data import rollout, types\n"
        "import metaworld\n"
        f"loaded = [m for m in {EXCLUDED!r} if m in sys.modules]\n"
        "print(','.join(loaded))\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=300
    )
    assert result.stdout.strip().splitlines()[-1:] in ([], [""]), result.stdout


def test_importing_the_package_imports_no_simulator():
    code = (
        "import sys, transmask_gym\n"
        "print(','.join(m for m in ('metaworld', 'robosuite', 'mujoco') if m in sys.modules))\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=300
    )
    assert result.stdout.strip() == "", result.stdout
    import gymnasium

    import transmask_gym

    ids = set(transmask_gym.scene_specs())
    assert {"TransMask/metaworld-pick-place-v0", "TransMask/robosuite-lift-v0"} <= ids
    assert ids <= set(gymnasium.registry)


def test_tensorboard_comes_only_with_its_extra():
    """imitation's tensorboard requirement is overridden away; only ``[tensorboard]`` brings it."""
    from pathlib import Path

    import pytest

    tomllib = pytest.importorskip("tomllib")
    lock = tomllib.loads((Path(__file__).resolve().parents[1] / "uv.lock").read_text())
    packages = {package["name"]: package for package in lock["package"]}
    needs = [
        name
        for name, package in packages.items()
        if "tensorboard" in {d["name"] for d in package.get("dependencies", [])}
    ]
    assert needs == [], f"{needs} pull tensorboard into the default install"
    extra = packages["transmask-gym"]["optional-dependencies"]["tensorboard"]
    assert [d["name"] for d in extra] == ["tensorboard"]
