"""Camera images stored beside a visual demonstration set, and the loader that reads them back.

- :class:`ImageRecorder`: writes each kept episode's frames into a compressed archive while a
  set is collected (frames never pile up in memory).
- :class:`DemoImages`: the stored images of one set, per episode and camera, aligned with its
  observations; read lazily, one episode at a time.
- :func:`load_demo_images`: opens the images of a saved set (checks size and sha256).
- :data:`IMAGES_FILE`, :class:`DemoImagesMissingError`.

Asking for images: ``CollectConfig(store_images=True)`` (CLI ``collect --store-images``), or
``ExperimentConfig(store_images=True)``, or in a sweep file ``settings.experiment.store_images:
true``; only the visual observation modes (``obs_mode="visual"`` or ``"boxes"``) have cameras.
The option is part of the cache key (with the cameras, image size and weights, which the
visual options already put there), so a set with images and one without are two entries.

On disk: ``images.npz`` in the set's directory, a zip archive with one deflate-compressed
member per episode, ``episode_00000`` ... (``numpy.load`` reads it), each uint8
``(T_i + 1, n_cameras, H, W, 3)``: RGB, right side up, frame ``t`` shows the scene of
observation ``t`` of trajectory ``i`` (row 0 after the reset, row ``T_i`` after the last
action). In the ``"visual"`` mode these are the frames the image features were computed from;
in ``"boxes"`` they are rendered for storage only. The manifest's ``"images"`` entry holds
``file`` (``{"name", "bytes", "sha256"}``), ``roles`` (camera order, e.g. ``["env", "ego"]``),
``cameras`` (role -> MuJoCo camera name), ``size``, ``raw_bytes`` (the uncompressed size) and
``layout``.

Reading them (what VINN's BYOL pre-training does)::

    demos, _ = load_or_collect(CollectConfig(..., obs_mode="visual", store_images=True))
    images = load_demo_images(demos)
    frames = images.episode(0)               # {"env": (T_0 + 1, H, W, 3), "ego": ...}
    env_steps = images.stacked("env")        # (n_transitions, H, W, 3), row k <->
                                             # demos.observations()[k] and its action
    for index, episode in enumerate(images): # the same dicts, one episode at a time
        ...

Example:
    >>> import tempfile, pathlib
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> recorder = ImageRecorder(folder / "images.npz", roles=("env", "ego"))
    >>> recorder.add_episode(np.zeros((3, 2, 32, 32, 3), np.uint8))
    >>> recorder.close()
    >>> images = DemoImages(folder / "images.npz", roles=("env", "ego"), lengths=[2])
    >>> images.episode(0)["ego"].shape, images.stacked("env").shape
    ((3, 32, 32, 3), (2, 32, 32, 3))
"""

from __future__ import annotations

import zipfile
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from transmask_gym.data.storage import (
    IMAGES_FILE,
    DemoFileError,
    DemoSet,
    check_file,
    load_demoset,
)

__all__ = [
    "IMAGES_FILE",
    "DemoImages",
    "DemoImagesMissingError",
    "ImageRecorder",
    "load_demo_images",
]

IMAGES_LAYOUT = "episode_<i>: uint8 (T_i + 1, n_cameras, H, W, 3), frame t = observation t"


class DemoImagesMissingError(RuntimeError):
    """A demonstration set that was collected without ``store_images=True``."""


def _member(index: int) -> str:
    return f"episode_{index:05d}"


class ImageRecorder:
    """Appends episodes' frames to a compressed ``.npz`` archive as they are collected.

    Args:
        path: The archive to write (replaced if it exists).
        roles: Camera roles, in the order of the frames' camera axis.
    """

    def __init__(self, path: Path | str, *, roles: Sequence[str]) -> None:
        self.path = Path(path)
        self.roles = tuple(roles)
        self.n_episodes = 0
        self.raw_bytes = 0
        self.shape: tuple[int, ...] | None = None
        self._zip: zipfile.ZipFile | None = zipfile.ZipFile(
            self.path, "w", compression=zipfile.ZIP_DEFLATED, compresslevel=6
        )

    def add_episode(self, frames: np.ndarray) -> None:
        """Writes one episode: uint8 ``(T + 1, n_cameras, H, W, 3)``."""
        array = np.ascontiguousarray(frames)
        if array.dtype != np.uint8 or array.ndim != 5 or array.shape[1:2] != (len(self.roles),):
            raise ValueError(
                f"Expected uint8 frames (T + 1, {len(self.roles)}, H, W, 3), actual "
                f"{array.dtype} {array.shape}."
            )
        if self.shape is not None and array.shape[1:] != self.shape:
            raise ValueError(f"Frames of shape {array.shape[1:]} after {self.shape} in one set.")
        if self._zip is None:
            raise RuntimeError("The recorder is closed.")
        self.shape = array.shape[1:]
        with self._zip.open(f"{_member(self.n_episodes)}.npy", "w", force_zip64=True) as stream:
            np.lib.format.write_array(stream, array, allow_pickle=False)
        self.n_episodes += 1
        self.raw_bytes += array.nbytes

    def close(self) -> None:
        """Finishes the archive (safe to call twice)."""
        if self._zip is not None:
            self._zip.close()
            self._zip = None


class DemoImages:
    """The stored camera images of a demonstration set, episode by episode.

    Args:
        path: The ``images.npz`` archive.
        roles: Camera roles in the archive's camera order.
        lengths: Actions per episode (``T_i``), as in the set.
        cameras: Role -> MuJoCo camera name (informative).
    """

    def __init__(
        self,
        path: Path | str,
        *,
        roles: Sequence[str],
        lengths: Sequence[int],
        cameras: dict[str, str] | None = None,
    ) -> None:
        self.path = Path(path)
        self.roles = tuple(roles)
        self.lengths = [int(length) for length in lengths]
        self.cameras = dict(cameras or {})

    def __len__(self) -> int:
        return len(self.lengths)

    def _role(self, role: str) -> int:
        if role not in self.roles:
            raise KeyError(f"No camera role {role!r} in these images; they hold {self.roles}.")
        return self.roles.index(role)

    def frames(self, index: int) -> np.ndarray:
        """Episode ``index`` as stored: uint8 ``(T_i + 1, n_cameras, H, W, 3)``."""
        if not 0 <= index < len(self):
            raise IndexError(f"Episode {index} out of range: the set has {len(self)}.")
        with np.load(self.path, allow_pickle=False) as archive:
            array: np.ndarray = archive[_member(index)]
        if array.shape[0] != self.lengths[index] + 1 or array.shape[1] != len(self.roles):
            raise ValueError(
                f"{self.path}: episode {index} has frames {array.shape}, expected "
                f"{self.lengths[index] + 1} frames of {len(self.roles)} cameras."
            )
        return array

    def episode(self, index: int) -> dict[str, np.ndarray]:
        """Episode ``index`` per camera role: ``(T_i + 1, H, W, 3)``, frame ``t`` = obs ``t``."""
        array = self.frames(index)
        return {role: array[:, k] for k, role in enumerate(self.roles)}

    def __iter__(self) -> Iterator[dict[str, np.ndarray]]:
        for index in range(len(self)):
            yield self.episode(index)

    def stacked(self, role: str, *, final: bool = False) -> np.ndarray:
        """Every episode's frames of camera ``role`` concatenated.

        Args:
            role: Camera role (``"env"`` or ``"ego"`` for the TransMask scenes).
            final: Keep each episode's last frame (the one after its last action): rows then
                match the stored ``obs`` rows; without it (default) row ``k`` matches
                ``DemoSet.observations()[k]`` and its action.
        """
        k = self._role(role)
        parts = [self.frames(i)[:, k] for i in range(len(self))]
        return np.concatenate(parts if final else [part[:-1] for part in parts])


def load_demo_images(demos: DemoSet | Path | str) -> DemoImages:
    """The stored images of a saved demonstration set (a :class:`DemoSet` or its directory).

    Raises:
        DemoImagesMissingError: When the set was collected without ``store_images=True``.
        DemoFileError: When the archive is missing, truncated or corrupt.
    """
    demoset = demos if not isinstance(demos, (str, Path)) else load_demoset(demos)
    if demoset.path is None:
        raise ValueError("Save the demonstration set first (its images live beside it).")
    entry: dict[str, Any] | None = demoset.manifest.get("images")
    if entry is None:
        raise DemoImagesMissingError(
            f"The demonstration set {str(demoset.path)!r} holds no images: collect it with "
            "store_images=True (CLI --store-images; sweep settings.experiment.store_images)."
        )
    path = check_file(demoset.path, entry["file"])
    lengths = [len(t) for t in demoset.trajectories]
    with zipfile.ZipFile(path) as archive:
        names = sorted(name.removesuffix(".npy") for name in archive.namelist())
    if names != [_member(i) for i in range(len(lengths))]:
        raise DemoFileError(demoset.path, f"{path.name} does not hold one member per episode")
    return DemoImages(path, roles=entry["roles"], lengths=lengths, cameras=entry.get("cameras"))
