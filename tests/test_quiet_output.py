"""A CLI command prints its own lines only: the simulators' known noise is filtered where raised.

robosuite logs five warnings when it is imported, and Meta-World's scripted policies warn on
saturated actions; ``transmask-gym --verbose`` shows them again. The commands run in fresh
processes, as a user runs them, so the import-time messages are really raised.
"""

from __future__ import annotations

import logging
import os
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

from transmask_gym.noise import (
    ROBOSUITE_LOGGER,
    VERBOSE_ENV_VAR,
    quiet_metaworld_policies,
    quiet_robosuite,
)

NOISE = (
    "No private macro file found",
    "It is recommended to use a private macro file",
    "setup_macros.py",
    "robosuite_models",
    "mink-based whole-body IK",
    "Constant(s) may be too high",
)

# Both simulators in one process: a robosuite scene (imports robosuite) and a Meta-World one
# (its scripted expert saturates its actions within the first episode).
COLLECT_BOTH = """
import sys
from transmask_gym.cli import main
flags, cache = sys.argv[1:-1], sys.argv[-1]
for scene in ("TransMask/robosuite-lift-v0", "TransMask/metaworld-push-v0"):
    main([*flags, "collect", "--scene", scene, "--n-demos", "1", "--no-progress",
          "--cache-dir", cache])
"""


def run_cli(tmp_path: Path, *flags: str) -> str:
    env = {k: v for k, v in os.environ.items() if k != VERBOSE_ENV_VAR}
    env.update(OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    done = subprocess.run(
        [sys.executable, "-c", COLLECT_BOTH, *flags, str(tmp_path / "cache")],
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
        check=False,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    return done.stdout + done.stderr


def test_cli_output_has_no_known_noise(tmp_path: Path) -> None:
    output = run_cli(tmp_path)
    lines = output.splitlines()
    assert len(lines) == 2, output
    assert all(line.startswith("collected: 1 demos of TransMask/") for line in lines), output


@pytest.mark.slow
def test_verbose_shows_the_noise(tmp_path: Path) -> None:
    output = run_cli(tmp_path, "--verbose")
    for message in NOISE:
        assert message in output, f"{message!r} missing with --verbose:\n{output}"


def test_filters_drop_exactly_the_known_messages(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(VERBOSE_ENV_VAR, raising=False)
    quiet_robosuite()
    logger = logging.getLogger(ROBOSUITE_LOGGER)

    def passes(message: str) -> bool:
        record = logger.makeRecord(ROBOSUITE_LOGGER, logging.WARNING, "", 0, message, (), None)
        return bool(logger.filter(record))

    assert not passes("No private macro file found!")
    assert not passes("To setup, run: python /x/robosuite/scripts/setup_macros.py")
    assert passes("To setup, run: python something_else.py")
    assert passes("Gripper command out of range")
    monkeypatch.setenv(VERBOSE_ENV_VAR, "1")
    assert passes("No private macro file found!")


def test_metaworld_filter_is_that_message_only(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(VERBOSE_ENV_VAR, raising=False)

    def shown(message: str) -> bool:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            quiet_metaworld_policies()
            warnings.warn_explicit(
                message, UserWarning, "policy.py", 49, module="metaworld.policies.policy"
            )
        return bool(caught)

    assert not shown("Constant(s) may be too high. Environments clip response to [-1, 1]")
    assert shown("Some other warning of the policies")
