"""Progress output that suits where it goes: bars on a terminal, one line per phase elsewhere.

- :func:`bars_enabled`: whether progress bars should be drawn (asked for, and on a terminal).
- :func:`phase_done`: where progress was asked for but bars are off (a log file, CI), one line
  for a finished phase (collection, training, an evaluation split).

A progress bar written to a file or a pipe leaves one line per refresh (one per training epoch
with imitation's bar), so bars are drawn only when standard error is a terminal.

Example:
    >>> import io
    >>> log = io.StringIO()
    >>> bars_enabled(True, stream=log)
    False
    >>> phase_done(True, "train bc: 3 epochs", stream=log)
    >>> log.getvalue().splitlines()
    ['train bc: 3 epochs']
"""

from __future__ import annotations

import sys
from typing import TextIO

__all__ = ["bars_enabled", "phase_done"]


def _is_terminal(stream: TextIO | None) -> bool:
    stream = sys.stderr if stream is None else stream
    isatty = getattr(stream, "isatty", None)
    return bool(isatty and isatty())


def bars_enabled(requested: bool, stream: TextIO | None = None) -> bool:
    """Whether to draw progress bars: ``requested`` and ``stream`` (standard error) is a terminal.

    Args:
        requested: The caller's ``progress`` option.
        stream: Where the bars would go (default: ``sys.stderr``).
    """
    return bool(requested) and _is_terminal(stream)


def phase_done(requested: bool, message: str, stream: TextIO | None = None) -> None:
    """Prints ``message`` as one line when progress is ``requested`` but no bar was drawn.

    Args:
        requested: The caller's ``progress`` option.
        message: What finished, e.g. ``"collect pick-place: 50 demos in 9.8 s"``.
        stream: Where to print (default: ``sys.stderr``).
    """
    if requested and not _is_terminal(stream):
        print(message, file=sys.stderr if stream is None else stream, flush=True)
