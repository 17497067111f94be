"""The environment resolves imitation's pins against Meta-World's, and BC needs nothing excluded."""

from __future__ import annotations

import os
import subprocess
import sys
from importlib import metadata

from packaging.version import Version

# What uv leaves out of imitation's requirements (tensorboard is the [tensorboard] extra, which
# `uv sync` installs with the others, so it may load here).
EXCLUDED = ("sacred", "huggingface_sb3", "optuna", "datasets", "seals")


def test_overridden_versions_are_installed_together():
    assert Version(metadata.version("imitation")) == Version("1.0.1")
    assert Version(metadata.version("gymnasium")) >= Version("1.1")
    assert Version(metadata.version("stable-baselines3")) >= Version("2.4")
    assert Version(metadata.version("metaworld")) == Version("3.1.1")
    assert Version(metadata.version("robosuite")) == Version("1.5.2")


def test_bc_and_the_package_import_without_the_excluded_dependencies():
    code = (
        "import sys, transmask_gym\n"
        "from transmask_gym._gl import prepare_simulator\n"
        "prepare_simulator('robosuite')  # what the scenes do before they import a simulator\n"
        "import robosuite.wrappers\n"
        "from imitation.algorithms import bc\n"
        "from imitation.data import rollout, types\n"
        "import metaworld\n"
        f"loaded = [m for m in {EXCLUDED!r} if m in sys.modules]\n"
        "print(','.join(loaded))\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=300
    )
    assert result.returncode == 0, result.stderr[-3000:]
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


CORE_IMPORT = """
import os, sys
before = os.environ.get("MUJOCO_GL")
import transmask_gym
from transmask_gym import TransMask
from transmask_gym.masking import column_importance
from transmask_gym.rl import MaskObservation
heavy = ("mujoco", "metaworld", "robosuite", "diffusers", "torchvision", "pandas", "yaml")
print("loaded", ",".join(m for m in heavy if m in sys.modules))
print("gl", before == os.environ.get("MUJOCO_GL"), "TRANSMASK_GYM_GL_UNAVAILABLE" in os.environ)
print("triton", "triton" in sys.modules)
"""


def test_the_core_imports_no_extra_and_changes_nothing_in_the_process():
    """``import transmask_gym`` loads no simulator nor extra; MUJOCO_GL and Triton stay put."""
    for gl in (None, "osmesa"):
        env = {**os.environ}
        env.pop("MUJOCO_GL", None)
        env.pop("TRANSMASK_GYM_GL_UNAVAILABLE", None)
        if gl:
            env["MUJOCO_GL"] = gl
        result = subprocess.run(
            [sys.executable, "-c", CORE_IMPORT],
            capture_output=True,
            text=True,
            env=env,
            timeout=300,
        )
        assert result.returncode == 0, result.stderr[-3000:]
        lines = result.stdout.strip().splitlines()
        assert lines == ["loaded ", "gl True False", "triton False"], (gl, lines)


MISSING_SIMULATOR = """
import sys
sys.modules["metaworld"] = None  # as if the [metaworld] extra were not installed
import gymnasium, transmask_gym
from transmask_gym._optional import MissingExtraError
try:
    gymnasium.make("TransMask/metaworld-pick-place-v0")
except MissingExtraError as error:
    print(error.extra, "|", error)
"""


def test_a_scene_without_its_extra_names_the_extra():
    result = subprocess.run(
        [sys.executable, "-c", MISSING_SIMULATOR], capture_output=True, text=True, timeout=300
    )
    assert result.returncode == 0, result.stderr[-3000:]
    extra, _, message = result.stdout.strip().splitlines()[-1].partition(" | ")
    assert extra == "metaworld"
    assert 'pip install "transmask-gym[metaworld]"' in message and "'metaworld'" in message


def test_the_extras_cover_every_optional_import():
    """Each extra in pyproject.toml is described in _optional.EXTRAS, and ``all`` holds them all."""
    from pathlib import Path

    import pytest

    from transmask_gym._optional import EXTRAS

    tomllib = pytest.importorskip("tomllib")
    project = tomllib.loads((Path(__file__).resolve().parents[1] / "pyproject.toml").read_text())
    extras = project["project"]["optional-dependencies"]
    assert set(extras) == set(EXTRAS)
    (everything,) = extras["all"]
    named = set(everything.partition("[")[2].rstrip("]").split(","))
    assert named == set(extras) - {"all"}
    core = {
        d.split(">")[0].split("=")[0].split(";")[0].strip()
        for d in project["project"]["dependencies"]
    }
    assert not core & {"metaworld", "mujoco", "robosuite", "diffusers", "torchvision", "pandas"}


def test_the_console_script_names_the_extra_when_the_cli_cannot_import():
    code = (
        "import sys\n"
        "sys.modules['pandas'] = None  # as on a core-only install\n"
        "from transmask_gym.console import main\n"
        "sys.exit(main())\n"
    )
    completed = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=300
    )
    assert completed.returncode == 2, completed.stderr
    assert "Traceback" not in completed.stderr
    assert 'pip install "transmask-gym[all]"' in completed.stderr
