"""Writing a demonstration set as a LeRobotDataset v3.0 directory, with pyarrow only.

- :func:`export_lerobot`: a :class:`~transmask_gym.data.DemoSet` to ``meta/`` and ``data/``.
- :func:`scene_fps`: the control rate a scene declares (``metadata["render_fps"]``).
- :class:`ExportSummary`: what was written (files and their sizes, episodes, frames).

What goes where (see :mod:`transmask_gym.lerobot.format` for the layout): every stored
transition is one frame, ``observation.state`` (the state before the action) and ``action``;
``next.done`` and ``next.success`` are true on an episode's last frame (the collection keeps
successful episodes only, each ending at its first success). ``meta/info.json`` names the state
elements (``features["observation.state"]["names"]``, the layout's ``group[i]`` names) and holds,
under ``"transmask_gym"``, the set's manifest: the scene, its keywords and the state layout with
its groups and relevance. What LeRobot has no place for goes into extra columns of the episodes
table: each episode's reset seed, whether it ended in a terminal state, and its final state (the
observation after the last action, which has no action and so no frame). With these the import
(:func:`~transmask_gym.lerobot.load_lerobot`) gives back the very set that was exported.

Camera images, where the set stores them (``store_images=True``), become one mp4 video per
camera, ``observation.images.<role>`` (:mod:`transmask_gym.lerobot.videos`).

The directory is written as a temporary sibling and renamed into place, so a crash never leaves
a half-written dataset under the final name.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np

from transmask_gym.atomic import atomic_write_json
from transmask_gym.data.storage import DemoSet
from transmask_gym.lerobot.format import (
    ACTION_KEY,
    CODEBASE_VERSION,
    DATA_PATH,
    EPISODES_PATH,
    EXTRA_KEY,
    INFO_PATH,
    STATE_KEY,
    STATS_PATH,
    TASKS_PATH,
    VIDEO_PATH,
    require_pyarrow,
)
from transmask_gym.lerobot.videos import write_videos

__all__ = ["ExportSummary", "export_lerobot", "scene_fps"]

EXTRA_FORMAT = 1
"""Version of the ``"transmask_gym"`` entry of ``info.json`` and its episode columns."""
SEED_COLUMN = f"{EXTRA_KEY}/seed"
TERMINAL_COLUMN = f"{EXTRA_KEY}/terminal"
FINAL_STATE_COLUMN = f"{EXTRA_KEY}/final_state"


@dataclass(frozen=True)
class ExportSummary:
    """What :func:`export_lerobot` wrote.

    Attributes:
        path: The dataset directory.
        episodes: Number of episodes.
        frames: Number of frames (transitions).
        files: Path relative to ``path`` -> size in bytes, for every file written.
    """

    path: Path
    episodes: int
    frames: int
    files: dict[str, int] = field(default_factory=dict)

    @property
    def total_bytes(self) -> int:
        """Bytes of all files together."""
        return int(sum(self.files.values()))


def scene_fps(scene: str, keywords: Mapping[str, Any] | None = None) -> int:
    """The control rate (steps per second) the gymnasium scene ``scene`` declares.

    Builds the scene once (with ``keywords``, e.g. a manifest's) and reads its
    ``metadata["render_fps"]``: Meta-World 80, robosuite 20.

    Raises:
        ValueError: If the scene cannot be made or declares no rate (pass ``fps`` then).
    """
    try:
        env = gymnasium.make(scene, **dict(keywords or {}))
    except gymnasium.error.Error as error:
        raise ValueError(
            f"Cannot make the scene {scene!r} to read its fps ({error}); pass fps=... explicitly."
        ) from error
    try:
        fps = env.metadata.get("render_fps")
    finally:
        env.close()
    if not fps:
        raise ValueError(f"The scene {scene!r} declares no render_fps; pass fps=... explicitly.")
    return int(fps)


def _vectors(pa: Any, array: np.ndarray) -> Any:
    """A fixed-size-list column (LeRobot's ``Sequence(length=n)``) of float32 rows."""
    array = np.ascontiguousarray(array, np.float32)
    return pa.FixedSizeListArray.from_arrays(pa.array(array.reshape(-1)), int(array.shape[1]))


def _stats(array: np.ndarray) -> dict[str, Any]:
    values = np.asarray(array, np.float64).reshape(len(array), -1)
    return {
        "min": values.min(axis=0).tolist(),
        "max": values.max(axis=0).tolist(),
        "mean": values.mean(axis=0).tolist(),
        "std": values.std(axis=0).tolist(),
        "count": [len(values)],
    }


def _feature(dtype: str, size: int, names: list[str] | None) -> dict[str, Any]:
    return {"dtype": dtype, "shape": [int(size)], "names": names}


def _frames(demos: DemoSet, fps: int) -> dict[str, np.ndarray]:
    """Every column of the frame table, as numpy arrays."""
    lengths = np.array([len(t) for t in demos.trajectories], np.int64)
    last = np.zeros(int(lengths.sum()), bool)
    last[np.cumsum(lengths) - 1] = True
    frame_index = np.concatenate([np.arange(n, dtype=np.int64) for n in lengths])
    return {
        STATE_KEY: demos.observations().astype(np.float32),
        ACTION_KEY: np.concatenate([np.asarray(t.acts, np.float32) for t in demos.trajectories]),
        "timestamp": (frame_index / float(fps)).astype(np.float32),
        "frame_index": frame_index,
        "episode_index": np.repeat(np.arange(len(lengths), dtype=np.int64), lengths),
        "index": np.arange(int(lengths.sum()), dtype=np.int64),
        "task_index": np.zeros(int(lengths.sum()), np.int64),
        "next.done": last,
        "next.success": last.copy(),
    }


def _info(
    demos: DemoSet,
    fps: int,
    frames: Mapping[str, np.ndarray],
    n_episodes: int,
    videos: Mapping[str, dict[str, Any]],
) -> dict[str, Any]:
    n, m = frames[STATE_KEY].shape[1], frames[ACTION_KEY].shape[1]
    manifest = {key: value for key, value in demos.manifest.items() if key != "data_file"}
    scalar = {"shape": [1], "names": None}
    return {
        "codebase_version": CODEBASE_VERSION,
        "robot_type": str(demos.manifest.get("scene", "unknown")),
        "total_episodes": n_episodes,
        "total_frames": len(frames["index"]),
        "total_tasks": 1,
        "chunks_size": 1000,
        "data_files_size_in_mb": 100,
        "video_files_size_in_mb": 200,
        "fps": int(fps),
        "splits": {"train": f"0:{n_episodes}"},
        "data_path": DATA_PATH,
        "video_path": VIDEO_PATH if videos else None,
        "features": {
            STATE_KEY: _feature("float32", n, demos.layout.element_names()),
            ACTION_KEY: _feature("float32", m, [f"action[{i}]" for i in range(m)]),
            "timestamp": {"dtype": "float32", **scalar},
            "frame_index": {"dtype": "int64", **scalar},
            "episode_index": {"dtype": "int64", **scalar},
            "index": {"dtype": "int64", **scalar},
            "task_index": {"dtype": "int64", **scalar},
            "next.done": {"dtype": "bool", **scalar},
            "next.success": {"dtype": "bool", **scalar},
            **videos,
        },
        EXTRA_KEY: {"format": EXTRA_FORMAT, "manifest": manifest},
    }


def _episodes_table(
    pa: Any, demos: DemoSet, task: str, video_columns: Mapping[str, list[Any]]
) -> Any:
    lengths = np.array([len(t) for t in demos.trajectories], np.int64)
    ends = np.cumsum(lengths)
    count = len(lengths)
    zeros = pa.array(np.zeros(count, np.int64))
    finals = np.stack([np.asarray(t.obs[-1], np.float32) for t in demos.trajectories])
    seeds = demos.seeds or [-1] * count
    return pa.table(
        {
            "episode_index": pa.array(np.arange(count, dtype=np.int64)),
            "tasks": pa.array([[task]] * count, pa.list_(pa.string())),
            "length": pa.array(lengths),
            "data/chunk_index": zeros,
            "data/file_index": zeros,
            "dataset_from_index": pa.array(ends - lengths),
            "dataset_to_index": pa.array(ends),
            "meta/episodes/chunk_index": zeros,
            "meta/episodes/file_index": zeros,
            SEED_COLUMN: pa.array(np.asarray(seeds, np.int64)),
            TERMINAL_COLUMN: pa.array([bool(t.terminal) for t in demos.trajectories]),
            FINAL_STATE_COLUMN: _vectors(pa, finals),
            **{name: pa.array(values) for name, values in video_columns.items()},
        }
    )


def export_lerobot(
    demos: DemoSet,
    out: Path | str,
    *,
    fps: int | None = None,
    task: str | None = None,
    images: bool | None = None,
) -> ExportSummary:
    """Writes ``demos`` as a LeRobotDataset v3.0 in the directory ``out`` (replacing it).

    Args:
        demos: A demonstration set (e.g. from :func:`~transmask_gym.data.load_or_collect`).
        out: The dataset directory; an existing one is replaced as a whole.
        fps: Frames per second (default: the scene's control rate, :func:`scene_fps`).
        task: The task string of every episode (default: the scene id).
        images: Write the stored camera frames as videos (default: where the set has them).

    Returns:
        What was written.

    Raises:
        ValueError: For an empty set, a bad ``fps``, or ``images=True`` on a set without.
        ImportError: Without pyarrow (``pip install 'transmask-gym[lerobot]'``).

    Example:
        >>> import tempfile, numpy as np
        >>> from imitation.data.types import Trajectory
        >>> from transmask_gym.data import DemoSet
        >>> from transmask_gym.layout import StateLayout
        >>> layout = StateLayout.from_sizes([("robot", 2, True), ("box", 1, False)])
        >>> episode = Trajectory(np.zeros((4, 3), np.float32), np.ones((3, 1), np.float32),
        ...                      None, True)
        >>> demos = DemoSet([episode], {"scene": "toy", "state_layout": layout.to_dict(),
        ...                  "action_space": {"low": [-1.0], "high": [1.0]}}, seeds=[7])
        >>> summary = export_lerobot(demos, tempfile.mkdtemp() + "/toy", fps=10)
        >>> summary.episodes, summary.frames, sorted(summary.files)[0]
        (1, 3, 'data/chunk-000/file-000.parquet')
    """
    if not demos.trajectories:
        raise ValueError("Refusing to export an empty demonstration set.")
    has_images = "images" in demos.manifest
    if images and not has_images:
        raise ValueError(
            "images=True, but the set stores no camera frames; collect it with "
            "store_images=True (--store-images, visual or boxes modes) or export without."
        )
    images = has_images if images is None else images
    if fps is None:
        fps = scene_fps(str(demos.manifest["scene"]), demos.manifest.get("keywords"))
    if isinstance(fps, bool) or not isinstance(fps, int) or fps < 1:
        raise ValueError(f"fps must be a positive int, got {fps!r}.")
    pa, pq = require_pyarrow()
    task = str(demos.manifest.get("scene", "task")) if task is None else task
    directory = Path(out)
    directory.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{directory.name}.", dir=directory.parent))
    try:
        frames = _frames(demos, fps)
        count = len(demos.trajectories)
        columns = {
            key: _vectors(pa, value) if value.ndim == 2 else pa.array(value)
            for key, value in frames.items()
        }
        videos, video_columns = write_videos(demos, staging, fps) if images else ({}, {})
        location = {"chunk_index": 0, "file_index": 0}
        data_file = staging / DATA_PATH.format(**location)
        data_file.parent.mkdir(parents=True)
        pq.write_table(pa.table(columns), data_file)
        episodes_file = staging / EPISODES_PATH.format(**location)
        episodes_file.parent.mkdir(parents=True)
        pq.write_table(_episodes_table(pa, demos, task, video_columns), episodes_file)
        # LeRobot reads the tasks with pandas, the task string as the index.
        import pandas as pd  # here: pandas imports pyarrow where it is installed

        pd.DataFrame({"task_index": [0]}, index=[task]).to_parquet(staging / TASKS_PATH)
        stats = {key: _stats(value) for key, value in frames.items()}
        atomic_write_json(staging / STATS_PATH, stats)
        atomic_write_json(staging / INFO_PATH, _info(demos, fps, frames, count, videos))
        files = {
            path.relative_to(staging).as_posix(): path.stat().st_size
            for path in sorted(staging.rglob("*"))
            if path.is_file()
        }
        if directory.exists():
            shutil.rmtree(directory)
        os.replace(staging, directory)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    return ExportSummary(path=directory, episodes=count, frames=len(frames["index"]), files=files)
