"""The expert's own success per split: the ceiling a learned policy is read against.

- :class:`ExpertPolicy`: a scene's scripted experts behind the evaluator's batched ``predict``.
- :func:`evaluate_expert_success`: the expert through the same evaluator (same episode seeds,
  same environments, same success rule) as every learned policy.
- :func:`expert_ceiling`: :func:`evaluate_expert_success` per split, cached on disk per
  scene, keywords, split, seed and episode count.
- :data:`CEILING_DIR`: the cache's sub-directory.

The expert is a pure function of the observation plus per-episode state (the robosuite waypoint
expert remembers its phase), so one expert per environment, reset at each episode start, sees
exactly the episodes a learned policy sees on the same seed. Collection draws its episodes from
another seed stream, so a split's ceiling is not the collection's acceptance rate.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np

from transmask_gym.atomic import atomic_write_json
from transmask_gym.data.cache import default_cache_dir
from transmask_gym.data.scene_config import SceneConfig, make_scene_env
from transmask_gym.experts import Expert, make_expert
from transmask_gym.scenes.keywords import VISUAL_KEYWORDS
from transmask_gym.training.evaluate import evaluate_policy_success

__all__ = ["CEILING_DIR", "ExpertPolicy", "evaluate_expert_success", "expert_ceiling"]

CEILING_DIR = "expert_ceiling"
_CEILING_VERSION = 1


class ExpertPolicy:
    """Scripted experts, one per environment, with the evaluator's batched ``predict``.

    Args:
        experts: One expert per environment of the vector env, in its order.
        observation_space: The scene's observation space.
    """

    def __init__(self, experts: Sequence[Expert], observation_space: gymnasium.Space) -> None:
        if not experts:
            raise ValueError("ExpertPolicy needs at least one expert (one per environment).")
        self.experts = list(experts)
        self.observation_space = observation_space

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, Any]:
        """Each environment's expert action; experts whose environment starts an episode reset.

        Raises:
            ValueError: When the batch has more rows than there are experts.
        """
        batch = np.asarray(observation)
        if batch.shape[0] > len(self.experts):
            raise ValueError(
                f"A batch of {batch.shape[0]} observations for {len(self.experts)} experts; make "
                "one expert per environment."
            )
        actions = []
        for j, row in enumerate(batch):
            if episode_start is None or bool(episode_start[j]):
                self.experts[j].reset()
            actions.append(np.asarray(self.experts[j](row), dtype=np.float32))
        return np.stack(actions), state


def evaluate_expert_success(
    scene: SceneConfig,
    split: str,
    n_rollouts: int,
    seed: int = 0,
    n_envs: int = 4,
    progress: bool = False,
) -> dict[str, Any]:
    """The scripted expert's success on ``split``, through the learned policies' evaluator.

    Returns:
        The same mapping as :func:`~transmask_gym.training.evaluate.evaluate_policy_success`.
    """
    scene = _privileged_scene(scene)
    probe = make_scene_env(scene, split)
    try:
        count = max(1, min(int(n_envs), int(n_rollouts)))
        experts = [make_expert(probe) for _ in range(count)]
        policy = ExpertPolicy(experts, probe.observation_space)
    finally:
        probe.close()
    return evaluate_policy_success(
        policy, scene, split, n_rollouts, seed=seed, n_envs=count, progress=progress
    )


def _privileged_scene(scene: SceneConfig) -> SceneConfig:
    """The same scene with the privileged state: the expert acts on it in every mode.

    A visual or boxes mode changes only what the learner observes, not the episodes (the expert
    reads the privileged state behind the visual wrapper), so the ceiling of a visual scene is
    its privileged scene's: evaluated there, one stateless expert per environment is exact.
    """
    if scene.obs_mode == "privileged":
        return scene
    kwargs = {k: v for k, v in scene.scene_kwargs.items() if k not in VISUAL_KEYWORDS}
    return dataclasses.replace(scene, obs_mode="privileged", scene_kwargs=kwargs)


def _ceiling_path(cache_dir: Path, scene: SceneConfig, split: str, n: int, seed: int) -> Path:
    identity = {
        "scene": scene.scene,
        "keywords": scene.keywords(split),
        "n_rollouts": int(n),
        "seed": int(seed),
        "version": _CEILING_VERSION,
    }
    digest = hashlib.sha256(json.dumps(identity, sort_keys=True).encode()).hexdigest()[:12]
    slug = scene.scene.split("/")[-1]
    return cache_dir / CEILING_DIR / f"{slug}__{split}__n{n}__seed{seed}__{digest}.json"


def expert_ceiling(
    scene: SceneConfig,
    splits: Sequence[str],
    n_rollouts: int,
    seed: int = 0,
    n_envs: int = 4,
    cache_dir: str | Path | None = None,
) -> dict[str, dict[str, Any]]:
    """The expert's success per split, read from the cache or measured and cached.

    Args:
        scene: The scene and its keywords.
        splits: The splits.
        n_rollouts: Episodes per split.
        seed: Evaluation seed (the learned policies' seed: the same episodes).
        n_envs: Environments stepped together (the result does not depend on it).
        cache_dir: Cache root (default :func:`~transmask_gym.data.cache.default_cache_dir`).

    Returns:
        Split name to ``{"success_rate", "successes", "episodes", "outcomes", "cache_hit"}``
        (``outcomes``: per episode ``{"seed", "success", "steps"}``; absent from entries cached
        before it was kept).
    """
    root = Path(cache_dir) if cache_dir else default_cache_dir()
    scene = _privileged_scene(scene)  # one ceiling for every observation mode of a scene
    ceiling: dict[str, dict[str, Any]] = {}
    for split in splits:
        path = _ceiling_path(root, scene, split, n_rollouts, seed)
        if path.exists():
            try:
                ceiling[split] = {**json.loads(path.read_text()), "cache_hit": True}
                continue
            except (json.JSONDecodeError, OSError):
                pass  # a damaged entry is measured again and replaced
        scores = evaluate_expert_success(scene, split, n_rollouts, seed=seed, n_envs=n_envs)
        entry = {key: scores[key] for key in ("success_rate", "successes", "episodes", "outcomes")}
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_json(path, entry)
        ceiling[split] = {**entry, "cache_hit": False}
    return ceiling
