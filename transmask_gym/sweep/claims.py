"""Claims on cells: a lock file with a heartbeat, so that no two processes run one cell.

- :class:`Claim`: one held claim (``claims/<cell_id>.claim`` in a store).
- :func:`try_claim`: takes a cell's claim, or returns ``None`` when a live process holds it; a
  claim whose heartbeat is older than ``stale_after_s`` is taken over.
- :class:`Heartbeat`: a background thread that refreshes every held claim's heartbeat.
- :func:`claim_owner`: ``host:pid`` of this process, the owner written into claims.

A claim is created with ``O_CREAT | O_EXCL``, which is atomic on a local file system and on NFS
v3+, so of two processes only one creates it. Its heartbeat is the file's modification time,
refreshed every ``interval_s`` by :class:`Heartbeat`. A process that dies stops refreshing; once
the heartbeat is ``stale_after_s`` old, another process renames the dead claim aside (only one
rename can succeed) and takes the cell.

Example:
    >>> import tempfile
    >>> directory = Path(tempfile.mkdtemp())
    >>> first = try_claim(directory, "cell-a", owner="one")
    >>> try_claim(directory, "cell-a", owner="two") is None
    True
    >>> first.release()
    >>> try_claim(directory, "cell-a", owner="two").owner
    'two'
"""

from __future__ import annotations

import json
import os
import socket
import threading
import time
from dataclasses import dataclass
from pathlib import Path

__all__ = ["DEFAULT_STALE_AFTER_S", "Claim", "Heartbeat", "claim_owner", "try_claim"]

DEFAULT_STALE_AFTER_S = 600.0
_SUFFIX = ".claim"


def claim_owner() -> str:
    """``host:pid`` of this process."""
    return f"{socket.gethostname()}:{os.getpid()}"


@dataclass
class Claim:
    """A held claim on one cell.

    Attributes:
        path: The claim file.
        owner: Who holds it.
    """

    path: Path
    owner: str

    def beat(self) -> None:
        """Refreshes the heartbeat (the file's modification time)."""
        try:
            os.utime(self.path)
        except FileNotFoundError:
            pass  # released or taken over; the runner finds out when it releases

    def release(self) -> None:
        """Removes the claim if this owner still holds it."""
        try:
            data = json.loads(self.path.read_text())
        except (FileNotFoundError, json.JSONDecodeError):
            return
        if data.get("owner") == self.owner:
            self.path.unlink(missing_ok=True)


def _create(path: Path, owner: str) -> Claim | None:
    try:
        handle = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
    except FileExistsError:
        return None
    with os.fdopen(handle, "w") as file:
        json.dump({"owner": owner, "started": time.strftime("%Y-%m-%dT%H:%M:%S%z")}, file)
    return Claim(path, owner)


def try_claim(
    directory: str | Path,
    cell_id: str,
    owner: str | None = None,
    stale_after_s: float = DEFAULT_STALE_AFTER_S,
) -> Claim | None:
    """Takes the claim on ``cell_id`` in ``directory``.

    Args:
        directory: The claims folder (created).
        cell_id: The cell.
        owner: Written into the claim (default :func:`claim_owner`).
        stale_after_s: A claim whose heartbeat is older than this is taken over.

    Returns:
        The claim, or ``None`` when another live owner holds it.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / f"{cell_id}{_SUFFIX}"
    owner = owner or claim_owner()
    claim = _create(path, owner)
    if claim is not None:
        return claim
    try:
        age = time.time() - path.stat().st_mtime
    except FileNotFoundError:
        return _create(path, owner)  # released in between
    if age < stale_after_s:
        return None
    aside = path.with_name(f"{path.name}.stale-{owner.replace(':', '-')}")
    try:
        os.rename(path, aside)  # of several takers, one rename succeeds
    except FileNotFoundError:
        return None
    aside.unlink(missing_ok=True)
    return _create(path, owner)


class Heartbeat:
    """Refreshes the heartbeat of every held claim from a daemon thread.

    Use as a context manager around the runs; :meth:`hold` and :meth:`drop` add and remove
    claims while it runs.
    """

    def __init__(self, interval_s: float = 30.0) -> None:
        """Starts nothing yet; ``interval_s``: seconds between refreshes (below staleness)."""
        self.interval_s = interval_s
        self._claims: dict[str, Claim] = {}
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="claim-heartbeat", daemon=True)

    def hold(self, claim: Claim) -> None:
        """Starts refreshing ``claim``."""
        with self._lock:
            self._claims[str(claim.path)] = claim

    def drop(self, claim: Claim) -> None:
        """Stops refreshing ``claim`` and releases it."""
        with self._lock:
            self._claims.pop(str(claim.path), None)
        claim.release()

    def _run(self) -> None:
        while not self._stop.wait(self.interval_s):
            with self._lock:
                claims = list(self._claims.values())
            for claim in claims:
                claim.beat()

    def __enter__(self) -> Heartbeat:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()
        with self._lock:
            claims = list(self._claims.values())
            self._claims.clear()
        for claim in claims:
            claim.release()
