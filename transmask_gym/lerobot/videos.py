"""Camera frames of a demonstration set as LeRobot v3.0 videos (one mp4 per camera).

- :func:`write_videos`: every episode's frames of each camera, concatenated into
  ``videos/observation.images.<role>/chunk-000/file-000.mp4``; returns the ``info.json``
  features and the per-episode columns (``videos/<key>/from_timestamp`` ...) LeRobot reads.
- :func:`video_key`: the feature name of a camera role (``observation.images.env``).

Frame ``t`` of episode ``i`` in the video is the image of observation ``t`` (the frame row
``t`` of the data table); the image after the last action has no row and is not written.
Episode ``i`` starts at ``from_timestamp = (T_0 + ... + T_{i-1}) / fps`` in the file, as
LeRobot's decoder expects. Encoding is OpenCV's MPEG-4 part 2 (``mp4v``: the codec OpenCV's
wheels ship; LeRobot decodes it with torchcodec or PyAV), ``yuv420p``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from transmask_gym._optional import import_optional
from transmask_gym.data.images import load_demo_images
from transmask_gym.data.storage import DemoSet
from transmask_gym.lerobot.format import VIDEO_PATH

__all__ = ["video_key", "write_videos"]


def video_key(role: str) -> str:
    """The LeRobot feature name of the camera ``role``.

    Example:
        >>> video_key("ego")
        'observation.images.ego'
    """
    return f"observation.images.{role}"


def _writer(path: Path, fps: int, height: int, width: int) -> Any:
    purpose = "Writing camera frames as videos (or export without them, images=False)"
    cv2 = import_optional("cv2", extra="lerobot", purpose=purpose)
    path.parent.mkdir(parents=True, exist_ok=True)
    fourcc = cv2.VideoWriter_fourcc(*"mp4v")
    writer = cv2.VideoWriter(str(path), fourcc, fps, (width, height))
    if not writer.isOpened():  # pragma: no cover - depends on OpenCV's build
        raise RuntimeError(f"OpenCV cannot write an mp4v video to {path}.")
    return writer, cv2


def write_videos(
    demos: DemoSet, root: Path, fps: int
) -> tuple[dict[str, dict[str, Any]], dict[str, list[Any]]]:
    """Writes the set's stored camera frames under ``root`` (see the module docs).

    Returns:
        ``(features, columns)``: the video features of ``info.json`` and the episode-table
        columns, each a list with one value per episode.

    Raises:
        DemoImagesMissingError: If the set holds no images.
    """
    images = load_demo_images(demos)
    size = int(demos.manifest["images"]["size"])
    features: dict[str, dict[str, Any]] = {}
    columns: dict[str, list[Any]] = {}
    lengths = [len(t) for t in demos.trajectories]
    starts = np.concatenate([[0], np.cumsum(lengths)[:-1]]) / float(fps)
    for role in images.roles:
        key = video_key(role)
        relative = VIDEO_PATH.format(video_key=key, chunk_index=0, file_index=0)
        writer, cv2 = _writer(root / relative, fps, size, size)
        try:
            for index, length in enumerate(lengths):
                frames = images.episode(index)[role]
                for frame in frames[:length]:
                    writer.write(cv2.cvtColor(np.ascontiguousarray(frame), cv2.COLOR_RGB2BGR))
        finally:
            writer.release()
        features[key] = {
            "dtype": "video",
            "shape": [size, size, 3],
            "names": ["height", "width", "channels"],
            "info": {
                "video.height": size,
                "video.width": size,
                "video.codec": "mpeg4",
                "video.pix_fmt": "yuv420p",
                "video.is_depth_map": False,
                "video.fps": int(fps),
                "video.channels": 3,
                "has_audio": False,
            },
        }
        count = len(lengths)
        columns[f"videos/{key}/chunk_index"] = [0] * count
        columns[f"videos/{key}/file_index"] = [0] * count
        columns[f"videos/{key}/from_timestamp"] = [float(start) for start in starts]
        columns[f"videos/{key}/to_timestamp"] = [
            float(start + length / fps) for start, length in zip(starts, lengths, strict=True)
        ]
    return features, columns
