"""Reading a LeRobotDataset (v2.1 or v3.0) from disk as a demonstration set to train on.

- :class:`LeRobotSource`: which dataset, which features are the state and the action, and the
  layout file; its fields are ``transmask-gym train``'s ``--dataset``, ``--state-keys``,
  ``--action-key`` and ``--layout``.
- :func:`load_lerobot`: the dataset as a :class:`~transmask_gym.data.DemoSet`, checked.

What is read: the frame tables under ``data/`` (every parquet file, v3.0's
``chunk-XXX/file-YYY.parquet`` or v2.1's ``chunk-XXX/episode_NNNNNN.parquet``), only the
columns named, ``episode_index`` and ``frame_index``; ``meta/info.json`` for the features and
fps. The state is the named features concatenated (``observation.state`` by default), the
action the ``action`` feature. Episodes stay apart (one trajectory each, in episode order), so
the validation search holds whole episodes out. Nothing is downloaded; videos are not read.

The layout: a YAML file from the user (:mod:`transmask_gym.lerobot.layout_file`), else the one
an export by this library stored, else one group per state element named after the feature's
``names`` (relevance unknown: AUROC skipped). The action bounds are the export's action space,
else the actions' per-element minimum and maximum (the MLP head's tanh output spans them).

Checked, each with a message that names the key, the episode and what to do: a missing
``meta/info.json`` or feature, a feature that is not a flat vector, rows whose length differs
from the declared shape, non-finite values, a frame index with gaps, and episodes shorter than
``min_episode_length`` (the diffusion head's prediction horizon).
"""

from __future__ import annotations

import json
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from imitation.data.types import Trajectory

from transmask_gym.data.storage import DemoSet
from transmask_gym.layout import StateLayout
from transmask_gym.lerobot.export import FINAL_STATE_COLUMN, SEED_COLUMN, TERMINAL_COLUMN
from transmask_gym.lerobot.format import (
    ACTION_KEY,
    EXTRA_KEY,
    INFO_PATH,
    READABLE_VERSIONS,
    STATE_KEY,
    LeRobotDatasetError,
    require_pyarrow,
)
from transmask_gym.lerobot.layout_file import layout_from_yaml, named_elements_layout

__all__ = ["LeRobotSource", "load_lerobot"]


@dataclass
class LeRobotSource:
    """A LeRobot dataset on disk to train on (``transmask-gym train --dataset DIR``).

    Attributes:
        dataset: The dataset's root directory (holding ``meta/info.json``); ``None``: none.
        state_keys: Features concatenated, in this order, into the state.
        action_key: The feature that is the action.
        layout: A layout YAML file naming groups of state elements (optional).
    """

    dataset: str | None = field(
        default=None,
        metadata={"help": "Train on this LeRobotDataset directory (v2.1 or v3.0, on disk)."},
    )
    state_keys: tuple[str, ...] = field(
        default=(STATE_KEY,),
        metadata={"help": "Features of the dataset concatenated into the state."},
    )
    action_key: str = field(default=ACTION_KEY, metadata={"help": "Feature that is the action."})
    layout: str | None = field(
        default=None,
        metadata={"help": "YAML file naming groups of state elements (relevance optional)."},
    )

    def __post_init__(self) -> None:
        self.state_keys = tuple(str(key) for key in self.state_keys)
        if not self.state_keys:
            raise ValueError("state_keys needs at least one feature name.")

    def load(self, min_episode_length: int = 1) -> DemoSet:
        """:func:`load_lerobot` of this source.

        Raises:
            ValueError: If ``dataset`` is not set, or as :func:`load_lerobot`.
        """
        if self.dataset is None:
            raise ValueError("LeRobotSource.dataset is not set: name the dataset's directory.")
        return load_lerobot(
            self.dataset,
            state_keys=self.state_keys,
            action_key=self.action_key,
            layout=self.layout,
            min_episode_length=min_episode_length,
        )


def _read_info(root: Path) -> dict[str, Any]:
    if not root.is_dir():
        raise LeRobotDatasetError(root, "the directory does not exist.")
    path = root / INFO_PATH
    if not path.is_file():
        raise LeRobotDatasetError(
            root, f"{INFO_PATH} is missing; pass the dataset's root directory (it holds meta/)."
        )
    try:
        info = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as error:
        raise LeRobotDatasetError(root, f"{INFO_PATH} is not valid JSON ({error}).") from error
    if not isinstance(info, dict) or not isinstance(info.get("features"), dict):
        raise LeRobotDatasetError(root, f"{INFO_PATH} has no 'features' object.")
    version = info.get("codebase_version")
    if version not in READABLE_VERSIONS:
        raise LeRobotDatasetError(
            root,
            f"codebase_version {version!r} is not one of {list(READABLE_VERSIONS)}; convert it "
            "with LeRobot's own converter (lerobot.datasets.v30.convert_dataset_v21_to_v30).",
        )
    return info


def _vector_size(root: Path, info: dict[str, Any], key: str) -> int:
    """The declared length of the flat float feature ``key``."""
    features = info["features"]
    if key not in features:
        raise LeRobotDatasetError(
            root,
            f"has no feature {key!r}; its features are {sorted(features)}. Name the state with "
            "state_keys (--state-keys) and the action with action_key (--action-key).",
        )
    spec = features[key]
    shape = spec.get("shape")
    if spec.get("dtype") in ("video", "image", "string") or not isinstance(shape, list):
        raise LeRobotDatasetError(
            root, f"feature {key!r} is a {spec.get('dtype')!r}, not a vector of numbers."
        )
    if len(shape) != 1:
        raise LeRobotDatasetError(
            root, f"feature {key!r} has shape {shape}; only flat vectors (one axis) are read."
        )
    return int(shape[0])


def _column(root: Path, table: Any, key: str, size: int) -> np.ndarray:
    """Column ``key`` of ``table`` as float32 ``(rows, size)``, its row lengths checked."""
    pa, _ = require_pyarrow()
    column = table.column(key).combine_chunks()
    kind = column.type
    if pa.types.is_list(kind) or pa.types.is_large_list(kind) or pa.types.is_fixed_size_list(kind):
        lengths = np.asarray(column.value_lengths().fill_null(0), np.int64)
        wrong = np.flatnonzero(lengths != size)
        if len(wrong):
            row = int(wrong[0])
            raise LeRobotDatasetError(
                root,
                f"feature {key!r} is declared of shape [{size}], but {len(wrong)} rows differ "
                f"(the first: episode {_episode_of(table, row)}, {lengths[row]} values); fix "
                "the feature's shape in meta/info.json or the data.",
            )
        values = np.asarray(column.flatten().to_numpy(zero_copy_only=False), np.float32)
        return values.reshape(len(column), size)
    if size != 1:
        raise LeRobotDatasetError(
            root, f"feature {key!r} holds one number per frame, but is declared of shape [{size}]."
        )
    return np.asarray(column.to_numpy(zero_copy_only=False), np.float32).reshape(-1, 1)


def _episode_of(table: Any, row: int) -> int:
    return int(table.column("episode_index")[row].as_py())


def _read_frames(root: Path, columns: list[str]) -> Any:
    """The frame tables under ``data/``, the ``columns`` only, concatenated in file order."""
    pa, pq = require_pyarrow()
    files = sorted((root / "data").glob("*/*.parquet"))
    if not files:
        raise LeRobotDatasetError(
            root, "has no data/*/*.parquet files (a dataset with its metadata only?)."
        )
    tables = []
    for path in files:
        schema = pq.read_schema(path)
        missing = [name for name in columns if name not in schema.names]
        if missing:
            raise LeRobotDatasetError(
                root, f"{path.relative_to(root)} has no columns {missing} (has {schema.names})."
            )
        tables.append(pq.read_table(path, columns=columns))
    return pa.concat_tables(tables)


def _episode_extras(root: Path, info: dict[str, Any]) -> dict[int, dict[str, Any]]:
    """Per-episode seed, terminal flag and final state, where an export of ours stored them."""
    if EXTRA_KEY not in info:
        return {}
    _, pq = require_pyarrow()
    rows: dict[int, dict[str, Any]] = {}
    for path in sorted((root / "meta" / "episodes").glob("*/*.parquet")):
        table = pq.read_table(path)
        if FINAL_STATE_COLUMN not in table.column_names:
            return {}
        for row in table.select(
            ["episode_index", SEED_COLUMN, TERMINAL_COLUMN, FINAL_STATE_COLUMN]
        ).to_pylist():
            rows[int(row["episode_index"])] = row
    return rows


def _check_finite(root: Path, key: str, values: np.ndarray, episodes: np.ndarray) -> None:
    bad = np.flatnonzero(~np.isfinite(values).all(axis=1))
    if len(bad):
        raise LeRobotDatasetError(
            root,
            f"feature {key!r} holds non-finite values (NaN or inf) in {len(bad)} frames, the "
            f"first in episode {int(episodes[bad[0]])}; drop or repair those episodes first.",
        )


def _element_names(info: dict[str, Any], state_keys: Sequence[str]) -> list[str]:
    """The features' declared element names (``key[i]`` where a feature declares none)."""
    names: list[str] = []
    for key in state_keys:
        declared = info["features"][key].get("names")
        if isinstance(declared, dict):  # LeRobot's {"axes": [...]} / {"motors": [...]}
            declared = next(iter(declared.values()), None)
        size = int(info["features"][key]["shape"][0])
        if not isinstance(declared, list) or len(declared) != size:
            declared = [f"{key}[{i}]" for i in range(size)]
        names.extend(str(name) for name in declared)
    return names


def _layout(
    root: Path,
    info: dict[str, Any],
    layout: StateLayout | str | Path | None,
    state_keys: Sequence[str],
    n: int,
) -> StateLayout:
    """The user's layout, else the export's own, else one group per named element."""
    if isinstance(layout, (str, Path)):
        return layout_from_yaml(layout, n)
    if layout is None:
        manifest = info.get(EXTRA_KEY, {}).get("manifest", {})
        if "state_layout" not in manifest or tuple(state_keys) != (STATE_KEY,):
            return named_elements_layout(_element_names(info, state_keys))
        layout = StateLayout.from_dict(manifest["state_layout"])
    if layout.size != n:
        raise LeRobotDatasetError(
            root, f"the layout covers {layout.size} elements, but the state has {n}."
        )
    return layout


def load_lerobot(
    path: Path | str,
    *,
    state_keys: Sequence[str] = (STATE_KEY,),
    action_key: str = ACTION_KEY,
    layout: StateLayout | str | Path | None = None,
    min_episode_length: int = 1,
) -> DemoSet:
    """Reads the LeRobotDataset at ``path`` as a demonstration set (see the module docs).

    Args:
        path: The dataset's root directory.
        state_keys: Features concatenated into the state, in this order.
        action_key: The feature that is the action.
        layout: A :class:`~transmask_gym.layout.StateLayout`, or a YAML file of one, or
            ``None`` (the export's own layout, else one group per element).
        min_episode_length: Refuse episodes with fewer frames (the dp head: its
            ``pred_horizon``).

    Returns:
        The episodes as a :class:`~transmask_gym.data.DemoSet`, whose manifest has
        ``"source": {"format": "lerobot", ...}``.

    Raises:
        LeRobotDatasetError: For anything missing, inconsistent, non-finite or too short.
        ImportError: Without pyarrow (``pip install 'transmask-gym[lerobot]'``).
    """
    start = time.perf_counter()
    root = Path(path)
    info = _read_info(root)
    sizes = {key: _vector_size(root, info, key) for key in (*state_keys, action_key)}
    table = _read_frames(root, [*dict.fromkeys([*sizes, "episode_index", "frame_index"])])
    if table.num_rows == 0:
        raise LeRobotDatasetError(root, "its data files hold no frames.")
    episodes = np.asarray(table.column("episode_index").to_numpy(), np.int64)
    frame_index = np.asarray(table.column("frame_index").to_numpy(), np.int64)
    arrays = {key: _column(root, table, key, size) for key, size in sizes.items()}
    for key, values in arrays.items():
        _check_finite(root, key, values, episodes)
    order = np.lexsort((frame_index, episodes))
    episodes, frame_index = episodes[order], frame_index[order]
    states = np.concatenate([arrays[key] for key in state_keys], axis=1)[order]
    actions = arrays[action_key][order]
    ids, starts, lengths = np.unique(episodes, return_index=True, return_counts=True)
    extras = _episode_extras(root, info)
    trajectories, seeds = [], []
    for episode, first, length in zip(ids, starts, lengths, strict=True):
        rows = slice(int(first), int(first + length))
        if not np.array_equal(frame_index[rows], np.arange(length)):
            raise LeRobotDatasetError(
                root, f"episode {episode}'s frame_index is not 0, 1, ..., {length - 1} (gaps?)."
            )
        if length < max(int(min_episode_length), 1):
            raise LeRobotDatasetError(
                root,
                f"episode {episode} has {length} frames, fewer than {min_episode_length} (the "
                "diffusion head's pred_horizon); drop it, or lower pred_horizon in head_kwargs.",
            )
        extra = extras.get(int(episode))
        final = states[rows][-1] if extra is None else np.asarray(extra[FINAL_STATE_COLUMN])
        trajectories.append(
            Trajectory(
                obs=np.concatenate([states[rows], final[None].astype(np.float32)]),
                acts=actions[rows],
                infos=None,
                terminal=True if extra is None else bool(extra[TERMINAL_COLUMN]),
            )
        )
        seeds.append(-1 if extra is None else int(extra[SEED_COLUMN]))
    chosen = _layout(root, info, layout, state_keys, states.shape[1])
    manifest = _manifest(root, info, chosen, actions, len(trajectories))
    manifest["source"] = {
        "format": "lerobot",
        "codebase_version": info["codebase_version"],
        "path": str(root),
        "fps": info.get("fps"),
        "state_keys": list(state_keys),
        "action_key": action_key,
        "relevance_known": bool(chosen.relevant_mask().any()),
        "import_time_s": round(time.perf_counter() - start, 3),
    }
    return DemoSet(trajectories=trajectories, manifest=manifest, seeds=seeds, path=None)


def _manifest(
    root: Path, info: dict[str, Any], layout: StateLayout, actions: np.ndarray, count: int
) -> dict[str, Any]:
    """The set's manifest: the export's own, else one that names the dataset as the scene."""
    ours = dict(info.get(EXTRA_KEY, {}).get("manifest", {}))
    ours.pop("images", None)  # the camera frames stay in the dataset's videos, unread
    low, high = actions.min(axis=0), actions.max(axis=0)
    flat = high <= low  # a constant action element: give it room so that scaling is defined
    low, high = np.where(flat, low - 1.0, low), np.where(flat, high + 1.0, high)
    base: dict[str, Any] = {
        "scene": f"lerobot:{info.get('robot_type') or root.name}",
        "keywords": {"obs_mode": "privileged"},
        "split": "id",
        "seed": 0,
        "action_space": {"low": low.tolist(), "high": high.tolist()},
        "expert": "recorded (LeRobot dataset)",
        "attempts": count,
        "discarded": 0,
    }
    manifest = {**base, **ours}
    manifest["state_layout"] = layout.to_dict()
    manifest["n_demos"] = count
    manifest["n_transitions"] = len(actions)
    return manifest
