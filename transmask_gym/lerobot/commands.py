"""The command-line side of LeRobot datasets: ``transmask-gym export`` and ``train --dataset``.

- :class:`ExportTarget`: ``export``'s own options (``--format``, ``--out``, ``--fps``,
  ``--task``, ``--demos``); the demonstrations are ``collect``'s (same flags, same cache).
- :func:`run_export`: collects (or loads from the cache) and writes the dataset.
- :func:`episode_length_needed`: the shortest episode a head can train on (``dp``: its
  ``pred_horizon``; others: 1), which ``train --dataset`` asks of the import.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from transmask_gym.data import CollectConfig, load_demoset, load_or_collect
from transmask_gym.lerobot.export import export_lerobot
from transmask_gym.policies import get_head

__all__ = ["FORMATS", "ExportTarget", "episode_length_needed", "run_export"]

FORMATS = ("lerobot",)


@dataclass
class ExportTarget:
    """Where and how ``transmask-gym export`` writes the demonstrations.

    Attributes:
        format: The dataset format (``lerobot``: LeRobotDataset v3.0).
        out: The dataset directory (replaced if it exists).
        fps: Frames per second (default: the scene's control rate).
        task: The task string of every episode (default: the scene id).
        demos: Export this demonstration directory instead of collecting / the cache's.
    """

    format: str = field(default="lerobot", metadata={"help": f"One of {', '.join(FORMATS)}."})
    out: str = field(default="results/lerobot", metadata={"help": "Dataset directory to write."})
    fps: int | None = field(
        default=None, metadata={"help": "Frames per second (default: the scene's control rate)."}
    )
    task: str | None = field(
        default=None, metadata={"help": "Task string of every episode (default: the scene id)."}
    )
    demos: str | None = field(
        default=None,
        metadata={"help": "Export this demonstration directory instead of collecting/caching."},
    )

    def __post_init__(self) -> None:
        if self.format not in FORMATS:
            raise ValueError(f"Unknown export format {self.format!r}; known: {list(FORMATS)}.")


def run_export(collect: CollectConfig, target: ExportTarget) -> int:
    """``transmask-gym export``: the demonstration set of ``collect`` (or ``target.demos``)."""
    demos = load_demoset(target.demos) if target.demos else load_or_collect(collect)[0]
    summary = export_lerobot(demos, target.out, fps=target.fps, task=target.task)
    print(
        f"exported {summary.episodes} episodes ({summary.frames} frames) of "
        f"{demos.manifest['scene']} as a LeRobotDataset v3.0: {len(summary.files)} files, "
        f"{summary.total_bytes} bytes -> {summary.path}"
    )
    return 0


def episode_length_needed(head: str, head_kwargs: Mapping[str, Any]) -> int:
    """Frames an episode needs for ``head`` (its options' ``pred_horizon``, else 1).

    Example:
        >>> episode_length_needed("mlp", {}), episode_length_needed("dp", {})
        (1, 16)
    """
    options = get_head(head).parse_options(head_kwargs)
    return int(getattr(options, "pred_horizon", 1))
