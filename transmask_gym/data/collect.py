"""Collecting demonstrations from a scene's scripted expert.

- :class:`CollectConfig`: scene, number of demonstrations, seed, attempt budget.
- :func:`collect_demonstrations`: runs the expert, keeps only successful episodes.
- :class:`CollectionError`: the expert failed too often to reach the requested number.
- :func:`visual_identity`: the resolved visual options of scene keywords (``None`` if not visual).

A visual scene (``obs_mode="visual"`` / ``"boxes"``) records its features: the stored
observations are the visual state vectors, so training never renders. The manifest's
``"visual"`` entry holds the resolved visual options, the cameras and the encoder weights used.
With ``store_images=True`` the camera images of every kept step are stored beside them,
compressed (:mod:`transmask_gym.data.images`), for methods that train on pixels.

Every episode ``k`` is reset with ``derive_seeds(seed, "demos", ...)[k]``; an episode counts as
successful when ``info["success"]`` is true at any step (the episode then ends, see
:class:`~transmask_gym.data.scene_config.StopOnSuccess`). Failed episodes are thrown away and
counted in the manifest's ``discarded``. Actions are stored clipped to the action space (the
environment clips them the same way, and a tanh-bounded policy cannot reach beyond it).

With ``table_mix`` (:mod:`~transmask_gym.data.table_mix`) the demonstrations are collected in
one part per table, split evenly, the parts drawing their episode seeds one after the other
from the same stream; the manifest then records ``table_mix`` and each demo's table
(``tables``), and the cache key covers the mix.
"""

from __future__ import annotations

import dataclasses
import math
import shutil
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
from imitation.data.types import Trajectory
from tqdm.auto import tqdm

from transmask_gym.data.images import IMAGES_FILE, IMAGES_LAYOUT, ImageRecorder
from transmask_gym.data.provenance import package_versions
from transmask_gym.data.scene_config import SceneConfig, make_scene_env
from transmask_gym.data.seeding import derive_seeds
from transmask_gym.data.storage import DemoSet
from transmask_gym.data.table_mix import resolve_table_mix, table_counts
from transmask_gym.experts import Expert, make_expert
from transmask_gym.observations.wrapper import VisualConfig, find_visual_wrapper
from transmask_gym.progress import bars_enabled, phase_done
from transmask_gym.scenes.keywords import VISUAL_KEYWORDS
from transmask_gym.scenes.options import VISUAL_OBS_MODES

__all__ = ["CollectConfig", "CollectionError", "collect_demonstrations"]


class CollectionError(RuntimeError):
    """The expert did not produce enough successful episodes within the attempt budget."""


@dataclass
class CollectConfig(SceneConfig):
    """What to collect.

    Attributes:
        n_demos: Number of successful demonstrations to keep.
        seed: Experiment seed; episode seeds are derived from it.
        split: Scene split the demonstrations come from (the protocol trains on ``id``).
        max_attempts_factor: Give up after ``ceil(n_demos * factor) + 2`` episodes.
        cache_dir: Cache directory (default ``$TRANSMASK_GYM_CACHE`` or ``~/.cache/transmask_gym``).
        refresh: Collect again even when the cache holds the set.
        progress: Show a progress bar.
        store_images: Also store the camera images of every step, compressed (visual and
            boxes modes only; see :mod:`transmask_gym.data.images`).
    """

    n_demos: int = field(default=10, metadata={"help": "Number of successful demonstrations."})
    seed: int = field(default=0, metadata={"help": "Seed; every episode's seed derives from it."})
    split: str = field(default="id", metadata={"help": "Split the demonstrations come from."})
    max_attempts_factor: float = field(
        default=3.0,
        metadata={"help": "Give up after ceil(n_demos * factor) + 2 episodes."},
    )
    cache_dir: str | None = field(
        default=None,
        metadata={
            "help": "Cache directory (default $TRANSMASK_GYM_CACHE or ~/.cache/transmask_gym)."
        },
    )
    refresh: bool = field(
        default=False, metadata={"help": "Collect again even if the cache holds the set."}
    )
    progress: bool = field(default=True, metadata={"help": "Show progress bars."})
    table_mix: tuple[str, ...] | None = field(
        default=None,
        metadata={
            "help": "Collect the demos split evenly over these tables (textures, or id / ood "
            "for the split's table), e.g. wood marble; none: the split's table only (train: "
            "default the method's, vinn / class: id ood)."
        },
    )
    store_images: bool = field(
        default=False,
        metadata={"help": "Also store the camera images, compressed (visual / boxes modes)."},
    )

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.store_images and self.obs_mode not in VISUAL_OBS_MODES:
            raise ValueError(
                f"store_images=True needs cameras: use obs_mode in {list(VISUAL_OBS_MODES)}, not "
                f"obs_mode={self.obs_mode!r}."
            )
        if isinstance(self.n_demos, bool) or int(self.n_demos) < 1:
            raise ValueError(f"n_demos must be a positive int, got {self.n_demos!r}.")
        if self.table_mix is not None:
            names = tuple(str(name) for name in self.table_mix)
            self.table_mix = () if names == ("none",) else names
        if self.table_mix:
            self.table_mix = resolve_table_mix(self.scene, self.table_mix)
            if "table" in self.scene_kwargs:
                raise ValueError(
                    "Set either table_mix or scene_kwargs['table'], not both: table_mix gives "
                    "each part of the demonstrations its own table."
                )
            if int(self.n_demos) < len(self.table_mix):
                raise ValueError(
                    f"n_demos={self.n_demos} is fewer than the {len(self.table_mix)} tables of "
                    "table_mix; collect at least one demo per table."
                )
        if int(self.seed) < 0:
            raise ValueError(f"seed must be >= 0, got {self.seed!r}.")
        if not self.max_attempts_factor >= 1.0:
            raise ValueError(f"max_attempts_factor must be >= 1, got {self.max_attempts_factor}.")

    @property
    def max_attempts(self) -> int:
        """The most episodes tried before :class:`CollectionError`."""
        return math.ceil(self.n_demos * self.max_attempts_factor) + 2

    def parts(self) -> list[tuple[CollectConfig, int]]:
        """The collections of a table mix (one per table, with its count); else ``[(self, N)]``."""
        if not self.table_mix:
            return [(self, int(self.n_demos))]
        counts = table_counts(self.n_demos, len(self.table_mix))
        return [
            (
                dataclasses.replace(
                    self,
                    table_mix=(),
                    n_demos=count,
                    scene_kwargs={**self.scene_kwargs, "table": t},
                ),
                count,
            )
            for t, count in zip(self.table_mix, counts, strict=True)
        ]


def visual_identity(keywords: dict[str, Any]) -> dict[str, Any] | None:
    """The resolved visual options of scene ``keywords``; ``None`` for a non-visual mode."""
    mode = keywords.get("obs_mode")
    if mode not in VISUAL_OBS_MODES:
        return None
    options = {key: keywords[key] for key in VISUAL_KEYWORDS if key in keywords}
    return VisualConfig(mode=str(mode), **options).identity()


def collect_demonstrations(config: CollectConfig) -> DemoSet:
    """Runs the scene's scripted expert until ``config.n_demos`` episodes succeeded.

    Args:
        config: What to collect.

    Returns:
        The successful demonstrations (not yet saved; see
        :func:`~transmask_gym.data.cache.load_or_collect` for the cached path).

    Raises:
        CollectionError: If the attempt budget runs out first.
        ValueError: For an unknown scene or bad scene keywords.
    """
    start = time.perf_counter()
    parts = config.parts()
    seeds = iter(derive_seeds(config.seed, "demos", sum(part.max_attempts for part, _ in parts)))
    trajectories: list[Trajectory] = []
    kept_seeds: list[int] = []
    tables: list[str] = []
    attempts = 0
    recorder: ImageRecorder | None = None
    try:
        for part, count in parts:
            env = make_scene_env(part, part.split)
            kept = part_attempts = 0
            try:
                expert = make_expert(env)
                layout = env.get_wrapper_attr("state_layout")
                visual = find_visual_wrapper(env)
                visual_entry = None
                if visual is not None:
                    visual_entry = visual.config.identity() | {
                        "cameras": dict(visual.cameras.items()),
                        "weights_used": visual.weights_used,
                    }
                camera_images: Callable[[], np.ndarray] | None = None
                if config.store_images and visual is not None:
                    camera_images = visual.camera_images
                    if recorder is None:
                        recorder = ImageRecorder(
                            Path(tempfile.mkdtemp(prefix="transmask_images_")) / IMAGES_FILE,
                            roles=[role for role, _ in visual.cameras.items()],
                        )
                low = np.asarray(env.action_space.low, np.float32)  # type: ignore[attr-defined]
                high = np.asarray(env.action_space.high, np.float32)  # type: ignore[attr-defined]
                table = part.scene_kwargs.get("table")
                with tqdm(
                    total=count,
                    desc=f"collect {config.scene.split('/')[-1]}"
                    + (f" ({table})" if table else ""),
                    unit="demo",
                    disable=not bars_enabled(config.progress),
                ) as bar:
                    while kept < count and part_attempts < part.max_attempts:
                        episode_seed = next(seeds)
                        part_attempts += 1
                        trajectory, success, frames = _run_expert_episode(
                            env, expert, episode_seed, low, high, camera_images
                        )
                        if success:
                            if recorder is not None and frames is not None:
                                recorder.add_episode(frames)
                            trajectories.append(trajectory)
                            kept_seeds.append(episode_seed)
                            tables.append(str(table))
                            kept += 1
                            bar.update(1)
                        bar.set_postfix(discarded=part_attempts - kept)
            finally:
                env.close()
            attempts += part_attempts
            if kept < count:
                where = f" on table {table!r}" if config.table_mix else ""
                raise CollectionError(
                    f"The expert of {config.scene} succeeded in only {kept} of {part_attempts} "
                    f"episodes{where}, short of n_demos={count}; raise max_attempts_factor or "
                    "check the scene keywords."
                )
    except BaseException:
        if recorder is not None:
            recorder.close()
            shutil.rmtree(recorder.path.parent, ignore_errors=True)
        raise
    if recorder is not None:
        recorder.close()
    phase_done(
        config.progress,
        f"collect {config.scene.split('/')[-1]}: {len(trajectories)} demos from {attempts} "
        f"episodes in {time.perf_counter() - start:.1f} s",
    )
    manifest = {
        "scene": config.scene,
        "keywords": config.keywords(config.split),
        "split": config.split,
        "seed": int(config.seed),
        "n_demos": int(config.n_demos),
        **({"table_mix": list(config.table_mix), "tables": tables} if config.table_mix else {}),
        "state_layout": layout.to_dict(),
        **({"visual": visual_entry} if visual_entry is not None else {}),
        **({"images": _images_entry(recorder, visual)} if recorder is not None else {}),
        "action_space": {"low": low.tolist(), "high": high.tolist()},
        "expert": f"{type(expert).__module__}.{type(expert).__qualname__}",
        "attempts": attempts,
        "discarded": attempts - len(trajectories),
        "n_transitions": int(sum(len(t) for t in trajectories)),
        "actions_clipped_to_space": True,
        "collect_time_s": round(time.perf_counter() - start, 3),
        "versions": package_versions(),
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }
    return DemoSet(
        trajectories=trajectories,
        manifest=manifest,
        seeds=kept_seeds,
        pending_images=None if recorder is None else recorder.path,
    )


def _images_entry(recorder: ImageRecorder, visual: Any) -> dict[str, Any]:
    """The manifest's ``"images"`` entry (its ``file`` is filled in when the set is saved)."""
    return {
        "file": {"name": IMAGES_FILE},
        "roles": list(recorder.roles),
        "cameras": dict(visual.cameras.items()),
        "size": int(visual.config.image_size),
        "raw_bytes": int(recorder.raw_bytes),
        "layout": IMAGES_LAYOUT,
    }


def _run_expert_episode(
    env: gymnasium.Env,
    expert: Expert,
    seed: int,
    low: np.ndarray,
    high: np.ndarray,
    camera_images: Callable[[], np.ndarray] | None = None,
) -> tuple[Trajectory, bool, np.ndarray | None]:
    """One expert episode from ``env.reset(seed=seed)``.

    Returns:
        The trajectory, whether it succeeded, and (with ``camera_images``) its frames, one per
        observation: ``(T + 1, n_cameras, H, W, 3)``.
    """
    obs, _ = env.reset(seed=seed)
    expert.reset()
    observations = [np.asarray(obs, np.float32)]
    frames = [] if camera_images is None else [camera_images()]
    actions = []
    success = terminated = truncated = False
    while not (terminated or truncated):
        action = np.clip(np.asarray(expert(obs), np.float32), low, high)
        obs, _, terminated, truncated, info = env.step(action)
        observations.append(np.asarray(obs, np.float32))
        if camera_images is not None:
            frames.append(camera_images())
        actions.append(action)
        success = success or bool(info.get("success", False))
    trajectory = Trajectory(
        obs=np.stack(observations),
        acts=np.stack(actions),
        infos=None,
        terminal=bool(terminated),
    )
    return trajectory, success, np.stack(frames) if frames else None
