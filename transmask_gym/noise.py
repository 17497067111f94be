"""Known noise of the simulators, filtered where it is raised; ``--verbose`` shows it again.

- :data:`ROBOSUITE_IMPORT_NOISE`: the five warnings robosuite logs on import (no private macro
  file, three lines; ``robosuite_models`` not installed; the mink-based whole-body IK not
  loadable), none of which concerns the single-arm scenes here.
- :data:`METAWORLD_POLICY_NOISE`: the warning Meta-World's scripted policies raise whenever an
  action saturates (``Constant(s) may be too high``), once per call site and process.
- :func:`quiet_robosuite`: a filter on robosuite's logger that drops exactly those messages.
- :func:`quiet_metaworld_policies`: a ``warnings`` filter for exactly that message.
- :func:`show_library_noise` / :func:`library_noise_shown`: turn the filtering off (what
  ``transmask-gym --verbose`` does), also in the worker processes this one starts.
- :func:`route_warnings_to_logging`: a context in which every other warning goes to
  :mod:`logging` (logger ``py.warnings``); the command line runs its commands in it.

The filters are installed by the modules that import the simulators
(:mod:`transmask_gym.scenes.robosuite`, :mod:`transmask_gym.experts.metaworld`); nothing else is
hidden.

Example:
    >>> import logging
    >>> quiet_robosuite()
    >>> logger = logging.getLogger(ROBOSUITE_LOGGER)
    >>> record = logger.makeRecord(ROBOSUITE_LOGGER, logging.WARNING, "", 0,
    ...                            "No private macro file found!", (), None)
    >>> bool(logger.filter(record)), library_noise_shown()
    (False, False)
"""

from __future__ import annotations

import contextlib
import logging
import os
import warnings
from collections.abc import Iterator
from typing import Any, cast

__all__ = [
    "METAWORLD_POLICY_NOISE",
    "ROBOSUITE_IMPORT_NOISE",
    "ROBOSUITE_LOGGER",
    "VERBOSE_ENV_VAR",
    "library_noise_shown",
    "quiet_metaworld_policies",
    "quiet_robosuite",
    "route_warnings_to_logging",
    "show_library_noise",
]

VERBOSE_ENV_VAR = "TRANSMASK_GYM_VERBOSE"
"""Set to ``1`` (by :func:`show_library_noise`) to show the filtered messages, in every process."""

ROBOSUITE_LOGGER = "robosuite_logs"
"""The name of robosuite's own logger (``robosuite.utils.log_utils.ROBOSUITE_DEFAULT_LOGGER``)."""

ROBOSUITE_IMPORT_NOISE: tuple[str, ...] = (
    "No private macro file found!",
    "It is recommended to use a private macro file",
    "To setup, run: python ",
    "Could not import robosuite_models. ",
    "Could not load the mink-based whole-body IK. ",
)
"""Starts of the messages robosuite logs on import (``macros.py`` and ``__init__.py``)."""

METAWORLD_POLICY_NOISE = r"Constant\(s\) may be too high\. Environments clip response to \[-1, 1\]"
"""The message (a regular expression) of ``metaworld.policies.policy``'s saturation warning."""

_METAWORLD_POLICY_MODULE = r"metaworld\.policies\.policy"


def library_noise_shown() -> bool:
    """Whether the known noise is shown (``$TRANSMASK_GYM_VERBOSE`` is ``1``)."""
    return os.environ.get(VERBOSE_ENV_VAR, "") == "1"


class _KnownNoise(logging.Filter):
    """Drops the records of :data:`ROBOSUITE_IMPORT_NOISE` unless the noise is shown."""

    def filter(self, record: logging.LogRecord) -> bool:
        if library_noise_shown():
            return True
        message = record.getMessage()
        if message.startswith("To setup, run: python "):
            return not message.endswith("setup_macros.py")
        return not message.startswith(ROBOSUITE_IMPORT_NOISE)


def quiet_robosuite() -> None:
    """Drops robosuite's import-time warnings from its logger; call before importing robosuite.

    The filter sits on the logger itself, so it holds for every handler robosuite attaches, and
    it reads :func:`library_noise_shown` per record, so ``--verbose`` given later still shows them.
    Calling it again adds nothing.
    """
    logger = logging.getLogger(ROBOSUITE_LOGGER)
    if not any(isinstance(existing, _KnownNoise) for existing in logger.filters):
        logger.addFilter(_KnownNoise())


def quiet_metaworld_policies() -> None:
    """Ignores the scripted policies' ``Constant(s) may be too high`` warning (that one only).

    Does nothing while the noise is shown (:func:`show_library_noise`).
    """
    if not library_noise_shown():
        warnings.filterwarnings(
            "ignore",
            message=METAWORLD_POLICY_NOISE,
            category=UserWarning,
            module=_METAWORLD_POLICY_MODULE,
        )


def show_library_noise() -> None:
    """Shows the filtered messages again, here and in the processes started from here."""
    os.environ[VERBOSE_ENV_VAR] = "1"
    filters = cast(list[Any], warnings.filters)  # typeshed calls it a Sequence; it is a list
    filters[:] = [entry for entry in filters if not _is_metaworld_filter(entry)]


def _is_metaworld_filter(entry: tuple[object, ...]) -> bool:
    message = entry[1]
    return entry[0] == "ignore" and getattr(message, "pattern", None) == METAWORLD_POLICY_NOISE


@contextlib.contextmanager
def route_warnings_to_logging() -> Iterator[None]:
    """Within the block, every warning that is not filtered goes to :mod:`logging`.

    The logger ``py.warnings`` gets one handler to standard error (unless it has one), so the
    warnings still show where a library has configured logging without one for them; configure
    that logger to send them elsewhere. Python's own warning display is restored at the end.
    """
    logger = logging.getLogger("py.warnings")
    if not logger.handlers:
        handler = logging.StreamHandler()
        handler.setFormatter(logging.Formatter("%(message)s"))
        logger.addHandler(handler)
        logger.propagate = False
    logging.captureWarnings(True)
    try:
        yield
    finally:
        logging.captureWarnings(False)
