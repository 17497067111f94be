"""What a new user meets first: a machine without OSMesa, any import order, a scene without
distractors, and output that is not a terminal. Each crash is reproduced in a subprocess."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from transmask_gym.cli import main

SCENE = "TransMask/metaworld-pick-place-v0"

RENDER_THEN_TRAIN = """
import sys
if sys.argv[1] == "mujoco-first":
    import mujoco  # loads the GL back end (and Mesa's LLVM) before anything else
    import transmask_gym
else:
    import transmask_gym
    import mujoco
import gymnasium as gym
from transmask_gym.data import CollectConfig, load_or_collect
from transmask_gym.training import TrainConfig, train_bc

env = gym.make("TransMask/metaworld-pick-place-v0", distractors=1, render_mode="rgb_array",
               width=32, height=32)
env.reset(seed=0)
image = env.render()
env.close()
demos, _ = load_or_collect(CollectConfig(distractors=1, n_demos=1, cache_dir=sys.argv[2],
                                         progress=False))
train_bc(TrainConfig(method="transmask", epochs=1, batch_size=16, progress=False), demos)
print("ok", image.shape, float(image.mean()) > 0)
"""

SIMULATE_WITHOUT_GL = """
import gymnasium as gym, os, transmask_gym
env = gym.make("TransMask/metaworld-pick-place-v0", distractors=1, render_mode="rgb_array")
print("backend", os.environ.get("MUJOCO_GL"))
obs, _ = env.reset(seed=0)
env.step(env.action_space.sample())
try:
    env.render()
except Exception as error:
    print("error", type(error).__name__, error)
else:
    print("rendered")
env.close()
"""


def _run(code: str, *args: str, env: dict[str, str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-c", code, *args], capture_output=True, text=True, env=env, timeout=600
    )


def _unloadable(tmp_path: Path, *libraries: str) -> dict[str, str]:
    """An environment in which ``lib<name>.so*`` cannot be loaded (a broken file shadows it)."""
    shadow = tmp_path / "broken-libs"
    shadow.mkdir(exist_ok=True)
    for name in libraries:
        for suffix in ("", ".0", ".1", ".6", ".8"):
            (shadow / f"lib{name}.so{suffix}").write_text("not a shared library\n")
    env = {**os.environ, "LD_LIBRARY_PATH": str(shadow)}
    for variable in ("MUJOCO_GL", "PYOPENGL_PLATFORM", "DISPLAY", "TRANSMASK_GYM_GL_UNAVAILABLE"):
        env.pop(variable, None)
    return env


def test_a_scene_simulates_when_the_chosen_backend_cannot_load(tmp_path):
    """MUJOCO_GL=osmesa without a loadable libOSMesa: simulation works, rendering explains."""
    env = {**_unloadable(tmp_path, "OSMesa"), "MUJOCO_GL": "osmesa"}
    result = _run(SIMULATE_WITHOUT_GL, env=env)
    assert result.returncode == 0, result.stderr[-3000:]
    lines = result.stdout.strip().splitlines()
    assert lines[0] == "backend disable"
    assert lines[-1].startswith("error RenderingUnavailableError ")
    assert "apt-get install libosmesa6" in lines[-1]
    assert "MUJOCO_GL=egl" in lines[-1]


def test_without_any_headless_backend_rendering_is_off_with_the_fix(tmp_path):
    env = _unloadable(tmp_path, "OSMesa", "EGL")
    result = _run(SIMULATE_WITHOUT_GL, env=env)
    assert result.returncode == 0, result.stderr[-3000:]
    lines = result.stdout.strip().splitlines()
    assert lines[0] == "backend disable"
    assert "libosmesa6" in lines[-1] and "MUJOCO_GL=egl" in lines[-1]


def test_the_default_backend_falls_back_to_egl_without_osmesa(tmp_path):
    probe = _run("import ctypes; ctypes.CDLL('libEGL.so.1')", env=dict(os.environ))
    if probe.returncode != 0:
        pytest.skip("libEGL is not installed here")
    result = _run(SIMULATE_WITHOUT_GL, env=_unloadable(tmp_path, "OSMesa"))
    assert result.returncode == 0, result.stderr[-3000:]
    lines = result.stdout.strip().splitlines()
    assert lines[0] == "backend egl"
    assert lines[-1] == "rendered"


@pytest.mark.parametrize(
    ("order", "backend"),
    [
        ("mujoco-first", "osmesa"),
        pytest.param("package-first", "egl", marks=pytest.mark.slow),
        pytest.param("package-first", "osmesa", marks=pytest.mark.slow),
        pytest.param("mujoco-first", "egl", marks=pytest.mark.slow),
    ],
)
def test_render_then_train_in_one_process(tmp_path, backend, order):
    """Mesa's LLVM (OSMesa, software EGL) and Triton's crashed together with exit code 139.

    The default run keeps each back end and each import order once (each pair starts its own
    interpreter, collects and trains); the two crossed pairs run with ``-m slow``.
    """
    env = {**os.environ, "MUJOCO_GL": backend, "PYOPENGL_PLATFORM": backend}
    env.pop("TRANSMASK_GYM_GL_UNAVAILABLE", None)
    result = _run(RENDER_THEN_TRAIN, order, str(tmp_path / "cache"), env=env)
    if backend == "egl" and result.returncode == 1 and "EGL" in result.stderr:
        pytest.skip(f"No EGL here: {result.stderr.strip().splitlines()[-1]}")
    assert result.returncode == 0, f"exit {result.returncode}: {result.stderr[-3000:]}"
    assert result.stdout.strip().splitlines()[-1] == "ok (32, 32, 3) True"


def test_triton_is_not_importable_without_cuda_once_a_scene_is_built():
    code = (
        "import importlib.util, sys, gymnasium, torch, transmask_gym\n"
        "if torch.cuda.is_available(): print('cuda'); raise SystemExit\n"
        "assert 'triton' not in sys.modules, 'importing the package touched Triton'\n"
        "gymnasium.make('TransMask/metaworld-pick-place-v0').close()\n"
        "try:\n    import triton\nexcept ImportError:\n    print('blocked', "
        "importlib.util.find_spec('triton'))\n"
    )
    result = _run(code, env=dict(os.environ))
    assert result.returncode == 0, result.stderr[-3000:]
    if result.stdout.strip() == "cuda":
        pytest.skip("CUDA is available: Triton stays importable")
    assert result.stdout.strip() == "blocked None"


def test_evaluating_a_mask_without_distractors_keeps_every_result(tmp_path, capsys):
    """AUROC is undefined when every element is relevant: null with the reason, not a crash."""
    cache, run = tmp_path / "cache", tmp_path / "run"
    common = ["--scene", SCENE, "--distractors", "0", "--n-demos", "2", "--cache-dir", str(cache)]
    train = ["train", *common, "--method", "transmask", "--epochs", "1", "--batch-size", "16"]
    assert main([*train, "--out", str(run), "--no-progress"]) == 0
    evaluate = ["evaluate", "--policy", str(run), "--n-rollouts", "1", "--n-envs", "1"]
    assert main([*evaluate, "--no-progress"]) == 0
    result = json.loads((run / "evaluation.json").read_text())
    assert result["splits"]["id"]["episodes"] == 1 and result["splits"]["ood"]["episodes"] == 1
    assert result["auroc"] is None
    assert "every state element is relevant" in result["auroc_undefined"]
    assert set(result["importance"]) == {"robot", "target_pose", "goal"}
    capsys.readouterr()


def test_progress_is_one_line_per_phase_when_output_is_not_a_terminal(tmp_path):
    command = [
        *("-m", "transmask_gym.cli", "train", "--scene", SCENE, "--distractors", "1"),
        *("--n-demos", "2", "--epochs", "12", "--batch-size", "16", "--method", "bc"),
        *("--cache-dir", str(tmp_path / "cache"), "--out", str(tmp_path / "run")),
    ]
    result = subprocess.run([sys.executable, *command], capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-3000:]
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    phases = [line for line in lines if line.startswith(("collect ", "train "))]
    assert [line.split()[0] for line in phases] == ["collect", "train"], lines
    assert "\r" not in result.stderr and "it/s" not in result.stderr
    assert "12 epochs" in phases[-1]
