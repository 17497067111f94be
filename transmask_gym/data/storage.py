"""The on-disk format of a demonstration set, written atomically and checked on load.

- :class:`DemoSet`: successful demonstrations (imitation ``Trajectory`` objects) and manifest.
- :class:`DemoFileError`: a missing, partial, corrupt or mismatching demonstration file.
- :func:`save_demoset` / :func:`load_demoset`: write / read one demonstration directory.
- :data:`FORMAT_VERSION`, :data:`DATA_FILE`, :data:`MANIFEST_FILE`, :data:`IMAGES_FILE`.

Format (version 1). A demonstration set is a directory with two files:

``demos.npz`` (``numpy.savez``, uncompressed), the episodes concatenated:

- ``obs``: float32 ``(sum(T_i + 1), n)``: every episode's observations, including the last one;
- ``acts``: float32 ``(sum(T_i), m)``: every episode's actions;
- ``lengths``: int64 ``(N,)``: ``T_i``, the number of actions of episode ``i``;
- ``terminal``: bool ``(N,)``: whether episode ``i`` ended in a terminal state;
- ``seeds``: int64 ``(N,)``: the ``env.reset(seed=...)`` of episode ``i``.

``manifest.json``: ``format_version``, ``scene``, ``keywords`` (the ``gymnasium.make`` keywords,
which include ``split``), ``split``, ``seed``, ``n_demos``, ``state_layout``
(``StateLayout.to_dict``), ``action_space`` (``{"low", "high"}``), ``expert``, ``attempts`` /
``discarded`` (episodes tried / thrown away because the expert failed), ``versions`` (package
versions), ``created``, and ``data_file``:
``{"name", "bytes", "sha256"}`` of ``demos.npz``. Loading recomputes the size and hash, so a
truncated or corrupt file raises :class:`DemoFileError` instead of being used.

A set collected with ``store_images=True`` also holds ``images.npz`` (camera frames per episode,
compressed) and a manifest ``"images"`` entry with its own ``file`` size and hash; see
:mod:`transmask_gym.data.images` for that format and its loader.

The directory is written as a temporary sibling and renamed into place, so a crash never leaves
a half-written set under the final name.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
from imitation.data.types import Trajectory

from transmask_gym.atomic import atomic_write_json
from transmask_gym.layout import StateLayout

__all__ = [
    "DATA_FILE",
    "FORMAT_VERSION",
    "IMAGES_FILE",
    "MANIFEST_FILE",
    "DemoFileError",
    "DemoSet",
    "check_file",
    "load_demoset",
    "read_manifest",
    "save_demoset",
]

# 2: the robosuite end-effector quaternion no longer flips sign within an episode.
FORMAT_VERSION = 2
DATA_FILE = "demos.npz"
MANIFEST_FILE = "manifest.json"
IMAGES_FILE = "images.npz"
"""The camera frames' archive beside the data (written by :mod:`transmask_gym.data.images`)."""
_ARRAYS = ("obs", "acts", "lengths", "terminal", "seeds")


class DemoFileError(RuntimeError):
    """A demonstration directory that is missing, partial, corrupt or does not match."""

    def __init__(self, path: Path | str, problem: str) -> None:
        super().__init__(
            f"Demonstration set {str(path)!r} cannot be used: {problem}. Delete the directory "
            "and collect again (`transmask-gym collect ... --refresh`)."
        )
        self.path = Path(path)


@dataclass
class DemoSet:
    """Successful demonstrations of one scene and their manifest.

    Attributes:
        trajectories: One imitation ``Trajectory`` per episode (``infos`` is ``None``).
        manifest: The JSON-ready description (see the module docstring); ``data_file`` is filled
            in by :func:`save_demoset`.
        seeds: The reset seed of each episode.
        path: Where the set was loaded from or saved to, if anywhere.
        pending_images: A freshly collected image archive not yet saved with the set (moved
            into the set's directory by :func:`save_demoset`).
    """

    trajectories: list[Trajectory]
    manifest: dict[str, Any]
    seeds: list[int] = field(default_factory=list)
    path: Path | None = None
    pending_images: Path | None = None

    @property
    def layout(self) -> StateLayout:
        """The state layout the demonstrations were recorded with."""
        return StateLayout.from_dict(self.manifest["state_layout"])

    @property
    def n_transitions(self) -> int:
        """Total number of (observation, action) pairs."""
        return int(sum(len(t) for t in self.trajectories))

    def spaces(self) -> tuple[gymnasium.spaces.Box, gymnasium.spaces.Box]:
        """Observation space (unbounded, the layout's size) and action space (from the manifest)."""
        n = self.layout.size
        observation_space = gymnasium.spaces.Box(-np.inf, np.inf, shape=(n,), dtype=np.float32)
        bounds = self.manifest.get("action_space")
        if bounds is None:
            raise DemoFileError(self.path or "<in memory>", "the manifest has no action_space")
        action_space = gymnasium.spaces.Box(
            np.asarray(bounds["low"], np.float32), np.asarray(bounds["high"], np.float32)
        )
        return observation_space, action_space

    def observations(self) -> np.ndarray:
        """Every observation that has an action, stacked: ``(n_transitions, n)``."""
        return np.concatenate([np.asarray(t.obs[:-1]) for t in self.trajectories], axis=0)


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as stream:
        for block in iter(lambda: stream.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def save_demoset(demos: DemoSet, directory: Path | str) -> Path:
    """Writes ``demos`` to ``directory`` atomically (temporary sibling, then rename).

    If ``directory`` already exists it is replaced.

    Args:
        demos: The demonstrations; ``manifest`` must hold the fields listed in the module docs.
        directory: The target directory.

    Returns:
        The directory; ``demos.path`` and ``demos.manifest["data_file"]`` are updated.
    """
    directory = Path(directory)
    if not demos.trajectories:
        raise ValueError("Refusing to save an empty demonstration set.")
    directory.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{directory.name}.", dir=directory.parent))
    try:
        lengths = np.array([len(t) for t in demos.trajectories], dtype=np.int64)
        arrays = {
            "obs": np.concatenate([np.asarray(t.obs, np.float32) for t in demos.trajectories]),
            "acts": np.concatenate([np.asarray(t.acts, np.float32) for t in demos.trajectories]),
            "lengths": lengths,
            "terminal": np.array([t.terminal for t in demos.trajectories], dtype=bool),
            "seeds": np.asarray(demos.seeds or [-1] * len(lengths), dtype=np.int64),
        }
        data_path = staging / DATA_FILE
        with data_path.open("wb") as stream:
            np.savez(stream, **arrays)
        manifest = dict(demos.manifest)
        manifest["format_version"] = FORMAT_VERSION
        if "images" in manifest:
            manifest["images"] = _stage_images(demos, staging)
        manifest["data_file"] = {
            "name": DATA_FILE,
            "bytes": data_path.stat().st_size,
            "sha256": _sha256(data_path),
        }
        atomic_write_json(staging / MANIFEST_FILE, manifest)
        if directory.exists():
            shutil.rmtree(directory)
        os.replace(staging, directory)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    demos.manifest = manifest
    demos.path = directory
    demos.pending_images = None
    return directory


def _stage_images(demos: DemoSet, staging: Path) -> dict[str, Any]:
    """Moves (fresh) or copies (loaded) the set's image archive into ``staging``."""
    entry = dict(demos.manifest["images"])
    target = staging / IMAGES_FILE
    if demos.pending_images is not None:
        shutil.move(str(demos.pending_images), target)
        shutil.rmtree(demos.pending_images.parent, ignore_errors=True)
    elif demos.path is not None:
        shutil.copyfile(check_file(demos.path, entry["file"]), target)
    else:
        raise ValueError("The manifest names images, but the set has no image archive to save.")
    entry["file"] = {"name": IMAGES_FILE, "bytes": target.stat().st_size, "sha256": _sha256(target)}
    return entry


def read_manifest(directory: Path | str) -> dict[str, Any]:
    """The checked ``manifest.json`` of a demonstration set saved by :func:`save_demoset`.

    Raises:
        DemoFileError: When the directory or its manifest is missing, is not valid JSON, is of
            another format version, or lacks a required key.
    """
    directory = Path(directory)
    manifest_path = directory / MANIFEST_FILE
    if not directory.is_dir():
        raise DemoFileError(directory, "the directory does not exist")
    if not manifest_path.is_file():
        raise DemoFileError(directory, f"{MANIFEST_FILE} is missing (a partial write?)")
    try:
        manifest = json.loads(manifest_path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as error:
        raise DemoFileError(directory, f"{MANIFEST_FILE} is not valid JSON ({error})") from error
    if not isinstance(manifest, dict):
        raise DemoFileError(directory, f"{MANIFEST_FILE} does not hold a JSON object")
    if manifest.get("format_version") != FORMAT_VERSION:
        raise DemoFileError(
            directory,
            f"format_version is {manifest.get('format_version')!r}, this library reads "
            f"{FORMAT_VERSION}",
        )
    missing = [
        key for key in ("scene", "state_layout", "data_file", "n_demos") if key not in manifest
    ]
    if missing:
        raise DemoFileError(directory, f"{MANIFEST_FILE} lacks {missing}")
    return manifest


def check_file(directory: Path, expected: dict[str, Any]) -> Path:
    """The file a manifest entry ``{"name", "bytes", "sha256"}`` names, checked.

    Raises:
        DemoFileError: When it is missing, of another size, or its sha256 differs.
    """
    data_path = directory / str(expected.get("name", DATA_FILE))
    if not data_path.is_file():
        raise DemoFileError(directory, f"{data_path.name} is missing")
    size = data_path.stat().st_size
    if size != expected.get("bytes"):
        raise DemoFileError(
            directory,
            f"{data_path.name} has {size} bytes, the manifest says {expected.get('bytes')} "
            "(truncated or overwritten)",
        )
    if _sha256(data_path) != expected.get("sha256"):
        raise DemoFileError(directory, f"{data_path.name} does not match its sha256 (corrupt)")
    return data_path


def _split(array: np.ndarray, lengths: Sequence[int], extra: int) -> list[np.ndarray]:
    bounds = np.cumsum([int(length) + extra for length in lengths])[:-1]
    return list(np.split(array, bounds))


def load_demoset(directory: Path | str) -> DemoSet:
    """Reads a demonstration directory, checking manifest, size, hash and array shapes.

    Args:
        directory: A directory written by :func:`save_demoset`.

    Returns:
        The demonstrations.

    Raises:
        DemoFileError: If anything is missing, truncated, corrupt or inconsistent.
    """
    directory = Path(directory)
    manifest = read_manifest(directory)
    data_path = check_file(directory, manifest["data_file"])
    try:
        with np.load(data_path, allow_pickle=False) as archive:
            arrays = {name: archive[name] for name in _ARRAYS}
    except (KeyError, ValueError, OSError) as error:
        raise DemoFileError(directory, f"{data_path.name} cannot be read ({error})") from error
    lengths = arrays["lengths"]
    n = len(lengths)
    layout_size = StateLayout.from_dict(manifest["state_layout"]).size
    consistent = (
        n == int(manifest["n_demos"])
        and arrays["obs"].ndim == 2
        and arrays["obs"].shape == (int(lengths.sum()) + n, layout_size)
        and arrays["acts"].ndim == 2
        and arrays["acts"].shape[0] == int(lengths.sum())
        and arrays["terminal"].shape == (n,)
        and arrays["seeds"].shape == (n,)
    )
    if not consistent:
        raise DemoFileError(
            directory,
            f"array shapes do not agree with each other or the manifest (n_demos="
            f"{manifest['n_demos']}, lengths {lengths.shape}, obs {arrays['obs'].shape}, "
            f"acts {arrays['acts'].shape}, state size {layout_size})",
        )
    trajectories = [
        Trajectory(obs=obs, acts=acts, infos=None, terminal=bool(terminal))
        for obs, acts, terminal in zip(
            _split(arrays["obs"], lengths, 1),
            _split(arrays["acts"], lengths, 0),
            arrays["terminal"],
            strict=True,
        )
    ]
    return DemoSet(
        trajectories=trajectories,
        manifest=manifest,
        seeds=[int(s) for s in arrays["seeds"]],
        path=directory,
    )
