"""The ``transmask-gym`` console script: the CLI, or one line naming the extra it needs.

- :func:`main`: imports :mod:`transmask_gym.cli` and runs it. The command line drives every part
  of the package (scenes, sweeps, LeRobot export), so it needs the extras those parts need; on
  an install without one (``pip install transmask-gym`` alone) it says which to install instead
  of a traceback.
"""

from __future__ import annotations

import sys

from transmask_gym._optional import MissingExtraError

__all__ = ["main"]


def main() -> int:
    """Runs ``transmask-gym``; exits with status 2 and one line when an extra is missing."""
    try:
        from transmask_gym.cli import main as cli_main  # the extras' modules load here
    except MissingExtraError as error:
        print(f"transmask-gym: {error}", file=sys.stderr)
        return 2
    except ModuleNotFoundError as error:
        print(
            f"transmask-gym: the command line needs the package's extras ({error.name} is not "
            'installed): pip install "transmask-gym[all]"',
            file=sys.stderr,
        )
        return 2
    return cli_main()
