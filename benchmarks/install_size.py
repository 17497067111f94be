"""Install size and time of the core package against ``[all]``, from the locked versions.

Usage:
    uv run python benchmarks/install_size.py [--out benchmarks/results/install/install_size.json]

Builds the wheel (``uv build --wheel``), then for each variant (``core``: ``pip install
transmask-gym``; ``all``: ``pip install "transmask-gym[all]"``) exports the locked requirements
(``uv export --no-dev``, with ``--extra all`` for ``all``), makes a fresh virtual environment
(``uv venv``) in a temporary folder and installs the requirements and the wheel into it with
``uv pip install --link-mode copy`` (files copied, so the folder's size is what a new machine
gets; no byte-compilation). The timed installs run ``--offline`` from uv's cache, so no download
is timed; where the cache lacks a locked file, one untimed install of ``all`` fills it first.
Reported per variant: the seconds of ``uv pip install``, the MB of the environment folder, the
number of distributions, and what the core environment can do: import the extractor without any
simulator, and refuse a Meta-World scene with the extra's name. The ratios' baseline is ``all``.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks._timing import write_results  # noqa: E402

OUT = ROOT / "benchmarks" / "results" / "install" / "install_size.json"

CORE_CHECK = """
import json, sys
import transmask_gym
from transmask_gym import TransMask
from transmask_gym.rl import MaskObservation
loaded = [m for m in ("mujoco", "metaworld", "robosuite", "diffusers", "torchvision")
          if m in sys.modules]
try:
    import gymnasium
    gymnasium.make("TransMask/metaworld-pick-place-v0")
    refusal = None
except ImportError as error:
    refusal = f"{type(error).__name__}: {error}"
print(json.dumps({"simulators_loaded": loaded, "metaworld_scene": refusal}))
"""


def _run(*command: str, cwd: Path = ROOT, env: dict[str, str] | None = None) -> str:
    result = subprocess.run(
        command, cwd=cwd, capture_output=True, text=True, env=env or dict(os.environ)
    )
    if result.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} failed:\n{result.stderr[-3000:]}")
    return result.stdout


def _size_mb(folder: Path) -> float:
    total = sum(p.stat().st_size for p in folder.rglob("*") if p.is_file() and not p.is_symlink())
    return round(total / 2**20, 1)


def _variant(name: str, wheel: Path, work: Path, *, warm: bool = False) -> dict[str, Any]:
    extras = ["--extra", "all"] if name == "all" else []
    requirements = work / f"{name}-requirements.txt"
    exported = _run(
        "uv", "export", "--frozen", "--no-dev", "--no-hashes", "--no-emit-project",
        "--format", "requirements-txt", *extras,
    )  # fmt: skip
    requirements.write_text(exported)
    venv = work / f"venv-{name}{'-warm' if warm else ''}"
    python = sys.version_info
    _run("uv", "venv", "--quiet", "--python", f"{python.major}.{python.minor}", str(venv))
    env = {**os.environ, "UV_COMPILE_BYTECODE": "0"}
    env.pop("VIRTUAL_ENV", None)
    target = str(wheel) if name == "core" else f"transmask-gym[all] @ {wheel.as_uri()}"
    start = time.perf_counter()
    _run(
        "uv", "pip", "install", "--quiet", *(() if warm else ("--offline",)),
        "--link-mode", "hardlink" if warm else "copy",
        "--python", str(venv / "bin" / "python"), "-r", str(requirements), target,
        env=env,
    )  # fmt: skip
    seconds = time.perf_counter() - start
    if warm:
        shutil.rmtree(venv)
        return {}
    listed = _run("uv", "pip", "list", "--python", str(venv / "bin" / "python"), "--format", "json")
    result: dict[str, Any] = {
        "install_seconds": round(seconds, 1),
        "size_mb": _size_mb(venv),
        "distributions": len(json.loads(listed)),
    }
    if name == "core":
        check = _run(str(venv / "bin" / "python"), "-c", CORE_CHECK, cwd=work)
        result["check"] = json.loads(check.strip().splitlines()[-1])
    shutil.rmtree(venv, ignore_errors=True)
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--out", type=Path, default=OUT)
    args = parser.parse_args()
    work = Path(tempfile.mkdtemp(prefix="transmask_install_"))
    try:
        _run("uv", "build", "--wheel", "--quiet", "--out-dir", str(work / "dist"))
        (wheel,) = sorted((work / "dist").glob("transmask_gym-*.whl"))
        try:
            variants = {name: _variant(name, wheel, work) for name in ("all", "core")}
        except RuntimeError:  # uv's cache lacks a locked file: fill it once, untimed, then time
            _variant("all", wheel, work, warm=True)
            variants = {name: _variant(name, wheel, work) for name in ("all", "core")}
    finally:
        shutil.rmtree(work, ignore_errors=True)
    core, everything = variants["core"], variants["all"]
    payload = {
        "baseline": "all",
        "python": f"{sys.version_info.major}.{sys.version_info.minor}",
        "variants": variants,
        "core_over_all": {
            "size": round(core["size_mb"] / everything["size_mb"], 3),
            "install_seconds": round(core["install_seconds"] / everything["install_seconds"], 3),
            "distributions": round(core["distributions"] / everything["distributions"], 3),
        },
    }
    write_results(args.out, "install_size", payload)
    print(json.dumps(payload, indent=2))


if __name__ == "__main__":
    main()
