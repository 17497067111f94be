"""The LeRobotDataset layout on disk: paths, feature names, and the pyarrow import.

- :data:`CODEBASE_VERSION`: ``"v3.0"``, what :func:`~transmask_gym.lerobot.export_lerobot`
  writes; :data:`READABLE_VERSIONS`: what :func:`~transmask_gym.lerobot.load_lerobot` reads.
- :data:`INFO_PATH`, :data:`STATS_PATH`, :data:`TASKS_PATH`, :data:`DATA_PATH`,
  :data:`EPISODES_PATH`, :data:`VIDEO_PATH`, :data:`LEGACY_EPISODES_PATH`: LeRobot's templates.
- :data:`STATE_KEY`, :data:`ACTION_KEY`, :data:`EXTRA_KEY`: the feature names used here.
- :class:`LeRobotDatasetError`: a dataset that cannot be read or used, with what to fix.
- :func:`require_pyarrow`: ``pyarrow`` (and ``pyarrow.parquet``), or an error naming the extra.

The v3.0 layout (LeRobot 0.4, ``lerobot/datasets/utils.py``)::

    meta/info.json                           codebase_version, fps, features, path templates
    meta/stats.json                          per feature: min, max, mean, std, count
    meta/tasks.parquet                       index: the task string; column task_index
    meta/episodes/chunk-000/file-000.parquet one row per episode: length, dataset_from_index,
                                             dataset_to_index, data/chunk_index, data/file_index
    data/chunk-000/file-000.parquet          one row per frame, many episodes per file
    videos/<key>/chunk-000/file-000.mp4      camera frames, many episodes per file

v2.1 keeps one parquet file per episode (``data/chunk-000/episode_000000.parquet``) and the
episodes in ``meta/episodes.jsonl``. Either way a frame row holds ``observation.state``,
``action``, ``episode_index``, ``frame_index``, ``index``, ``timestamp`` and ``task_index``.
"""

from __future__ import annotations

from typing import Any

from transmask_gym._optional import import_optional

__all__ = [
    "ACTION_KEY",
    "CHUNK_FILE",
    "CODEBASE_VERSION",
    "DATA_PATH",
    "EPISODES_PATH",
    "EXTRA_KEY",
    "INFO_PATH",
    "LEGACY_EPISODES_PATH",
    "READABLE_VERSIONS",
    "STATE_KEY",
    "STATS_PATH",
    "TASKS_PATH",
    "VIDEO_PATH",
    "LeRobotDatasetError",
    "require_pyarrow",
]

CODEBASE_VERSION = "v3.0"
READABLE_VERSIONS = ("v2.0", "v2.1", "v3.0")
CHUNK_FILE = "chunk-{chunk_index:03d}/file-{file_index:03d}"
INFO_PATH = "meta/info.json"
STATS_PATH = "meta/stats.json"
TASKS_PATH = "meta/tasks.parquet"
EPISODES_PATH = "meta/episodes/" + CHUNK_FILE + ".parquet"
DATA_PATH = "data/" + CHUNK_FILE + ".parquet"
VIDEO_PATH = "videos/{video_key}/" + CHUNK_FILE + ".mp4"
LEGACY_EPISODES_PATH = "meta/episodes.jsonl"
STATE_KEY = "observation.state"
ACTION_KEY = "action"
EXTRA_KEY = "transmask_gym"
"""The ``meta/info.json`` entry (and episode-column prefix) with what LeRobot has no field for."""


class LeRobotDatasetError(ValueError):
    """A LeRobot dataset that cannot be read or trained on; the message says what to fix."""

    def __init__(self, path: Any, problem: str) -> None:
        super().__init__(f"LeRobot dataset {str(path)!r}: {problem}")
        self.path = path


def require_pyarrow() -> tuple[Any, Any]:
    """``(pyarrow, pyarrow.parquet)``, imported here so that the package stays light.

    Raises:
        MissingExtraError: Naming the ``lerobot`` extra, when pyarrow is not installed.
    """
    purpose = "Reading and writing LeRobot datasets"
    parquet = import_optional("pyarrow.parquet", extra="lerobot", purpose=purpose)
    return import_optional("pyarrow", extra="lerobot", purpose=purpose), parquet
