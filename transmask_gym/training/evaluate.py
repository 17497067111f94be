"""Success rate of a policy over seeded rollouts in SB3 vectorised environments.

- :class:`EvalConfig`: rollouts per split, splits, seed, number and kind of environments.
- :func:`evaluate_policy_success`: success rate of one policy on one split of one scene.
- :func:`check_policy_fits_scene`: a clear error when the policy's ``n`` differs from the scene's.
- :func:`pin_visual_weights`: the scene with the image weights a policy was trained with.
- :data:`VEC_ENVS`: ``dummy`` (one process), ``subproc`` (one process per environment), ``auto``
  (``subproc`` where its start-up pays off and a core is idle:
  :func:`~transmask_gym.training.vec_env.choose_vec_env`).
- :class:`RolloutPolicy`: what the evaluator needs of a policy (an SB3 policy, or the expert).

Episode ``k`` of a split is reset with ``derive_seeds(seed, "eval/<split>", M)[k]``, whatever the
number of environments and whichever method is evaluated, so every method meets the same spawns.
Actions are deterministic (the MLP head's tanh-bounded mean; the diffusion head's DDIM samples
from seeded noise). ``predict`` is told which environments start an episode (SB3's
``episode_start``: all of them at the first step, then those whose episode just ended), so
stateful policies (an observation history, a queue of planned actions, an expert's phase) forget
the last episode of that environment. An episode
succeeds when ``info["success"]`` is true at any step; it then ends
(:class:`~transmask_gym.data.scene_config.StopOnSuccess`).

Each split gets freshly constructed environments (a split's spawn regions and tables are fixed
at construction), but what is slow in a construction, compiling the MuJoCo model, happens once
per distinct model in a process (:mod:`transmask_gym.scenes.model_cache`): the ``n_envs``
environments of a split and every split with the same model (all but ``ood-lookalike``, and on
robosuite those with the same declared tables) take a private copy of one compiled model.

On a visual scene the image features of all ``n_envs`` environments (both cameras) come from one
encoder forward per step (:func:`~transmask_gym.training.vec_env.make_vec_env`); the states are
those of the single env to float rounding.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import gymnasium
import numpy as np
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.vec_env import VecEnv
from tqdm.auto import tqdm

from transmask_gym.data.scene_config import SceneConfig, make_scene_env
from transmask_gym.data.seeding import derive_seeds
from transmask_gym.observations.features import pin_weights
from transmask_gym.progress import bars_enabled, phase_done
from transmask_gym.scenes.registry import scene_specs
from transmask_gym.training.vec_env import (
    DEFAULT_MIN_STEPS,
    SUBPROC_MIN_STEPS,
    VEC_ENVS,
    choose_vec_env,
    make_vec_env,
)

__all__ = [
    "VEC_ENVS",
    "EvalConfig",
    "RolloutPolicy",
    "check_policy_fits_scene",
    "evaluate_policy_success",
    "evaluate_splits",
    "pin_visual_weights",
]


def pin_visual_weights(scene: SceneConfig, visual: Mapping[str, Any] | None) -> SceneConfig:
    """``scene`` with ``image_weights`` set to the weights training used (``visual`` metadata).

    A policy trained on image features with ``image_weights="auto"`` was trained on whatever
    that resolved to then (``visual["image_weights"]``: ``"imagenet"``, ``"random"`` or
    ``"file:<path>"``); its evaluation asks for exactly those, never for ``"auto"`` again.

    Raises:
        ValueError: When those weights cannot be had here (see
            :func:`~transmask_gym.observations.features.pin_weights`).
    """
    used = (visual or {}).get("image_weights")
    if used is None:
        return scene

    kwargs = dict(scene.scene_kwargs) | {"image_weights": pin_weights(str(used))}
    return dataclasses.replace(scene, scene_kwargs=kwargs)


class RolloutPolicy(Protocol):
    """A batched policy: SB3's ``predict`` signature and an ``observation_space``."""

    observation_space: gymnasium.Space

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, Any]:
        """Actions for a batch of observations (one row per environment)."""
        ...


@dataclass
class EvalConfig:
    """How to evaluate.

    Attributes:
        n_rollouts: Episodes per split.
        splits: Scene splits to evaluate on.
        eval_seed: Seed of the evaluation episodes (the same for every method).
        n_envs: Environments stepped together.
        vec_env: ``dummy`` (one process), ``subproc`` (a process per environment) or ``auto``.
        progress: Show progress bars.
    """

    n_rollouts: int = field(default=20, metadata={"help": "Episodes per split."})
    splits: tuple[str, ...] = field(default=("id", "ood"), metadata={"help": "Splits to evaluate."})
    eval_seed: int = field(default=0, metadata={"help": "Seed of the evaluation episodes."})
    n_envs: int = field(default=4, metadata={"help": "Environments stepped together."})
    vec_env: str = field(
        default="dummy",
        metadata={"help": "dummy (one process), subproc (one per env) or auto (see docs)."},
    )
    progress: bool = field(default=True, metadata={"help": "Show progress bars."})

    def __post_init__(self) -> None:
        if int(self.n_rollouts) < 1:
            raise ValueError(f"n_rollouts must be >= 1, got {self.n_rollouts!r}.")
        if int(self.n_envs) < 1:
            raise ValueError(f"n_envs must be >= 1, got {self.n_envs!r}.")
        if self.vec_env not in VEC_ENVS:
            raise ValueError(f"Unknown vec_env {self.vec_env!r}; choose one of {list(VEC_ENVS)}.")
        self.splits = tuple(self.splits)
        if not self.splits:
            raise ValueError("splits must name at least one split, e.g. id ood.")


class _SeedQueue(gymnasium.Wrapper):
    """Resets with the next seed of a fixed list; after the list, parks the environment.

    A vectorised env resets an environment the moment its episode ends, so one that has run
    every episode of its queue would go on simulating episodes nobody counts while the others
    finish theirs. Once parked it no longer simulates: ``reset`` and ``step`` return its last
    observation, never end, and the evaluator, which has all of its outcomes, ignores it.
    """

    def __init__(self, env: gymnasium.Env, seeds: list[int]) -> None:
        super().__init__(env)
        self._seeds = list(seeds)
        self._next = 0
        self._parked = False
        self._last_observation: Any = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> Any:
        """Resets with the queue's next seed (an explicit ``seed`` is ignored)."""
        if self._next == len(self._seeds):
            self._parked = True
            return self._last_observation, {}
        observation, info = self.env.reset(seed=self._seeds[self._next], options=options)
        self._next += 1
        self._last_observation = observation
        return observation, info

    def step(self, action: Any) -> Any:
        """Steps the scene, or, once parked, returns the last observation without simulating."""
        if self._parked:
            return self._last_observation, 0.0, False, False, {}
        observation, reward, terminated, truncated, info = self.env.step(action)
        self._last_observation = observation
        return observation, reward, terminated, truncated, info


def _env_factory(scene: SceneConfig, split: str, seeds: list[int]) -> Callable[[], gymnasium.Env]:
    def make() -> gymnasium.Env:
        return _SeedQueue(make_scene_env(scene, split), seeds)

    return make


def check_policy_fits_scene(
    policy: BasePolicy | RolloutPolicy, observation_space: gymnasium.Space, scene: str
) -> None:
    """Raises ``ValueError`` when the policy's observation size differs from the scene's.

    Args:
        policy: A trained SB3 policy.
        observation_space: The scene's observation space.
        scene: The scene id, for the message.
    """
    expected = policy.observation_space.shape or ()
    actual = observation_space.shape or ()
    if expected != actual:
        raise ValueError(
            f"The policy was trained on states of n={int(np.prod(expected))} elements but {scene} "
            f"with these keywords gives n={int(np.prod(actual))}. Evaluate on the scene and "
            "distractor count the policy was trained on."
        )


def evaluate_policy_success(
    policy: BasePolicy | RolloutPolicy,
    scene: SceneConfig,
    split: str,
    n_rollouts: int,
    seed: int = 0,
    n_envs: int = 4,
    vec_env: str = "dummy",
    progress: bool = True,
) -> dict[str, Any]:
    """Runs ``n_rollouts`` seeded episodes with deterministic actions and counts successes.

    Args:
        policy: A trained SB3 policy (``predict(obs, deterministic=True)`` is used).
        scene: The scene and its keywords.
        split: The split to evaluate on (``"id"`` or ``"ood"``).
        n_rollouts: Number of episodes.
        seed: Evaluation seed; episode seeds derive from it and ``split``.
        n_envs: Environments stepped together (capped at ``n_rollouts``).
        vec_env: ``"dummy"``, ``"subproc"`` or ``"auto"`` (``subproc`` when
            ``n_rollouts x`` the scene's horizon reaches the measured break-even and a core is
            idle).
        progress: Show a progress bar.

    Returns:
        ``{"success_rate", "successes", "episodes", "mean_steps", "outcomes"}`` where
        ``outcomes`` lists ``{"seed", "success", "steps"}`` in episode order.
    """
    if vec_env not in VEC_ENVS:
        raise ValueError(f"Unknown vec_env {vec_env!r}; choose one of {list(VEC_ENVS)}.")
    start = time.perf_counter()
    seeds = derive_seeds(seed, f"eval/{split}", n_rollouts)
    n_envs = max(1, min(int(n_envs), n_rollouts))
    if vec_env == "auto":
        horizon, simulator = _horizon(scene, split)
        threshold = SUBPROC_MIN_STEPS.get(simulator, DEFAULT_MIN_STEPS)
        vec_env = choose_vec_env(n_rollouts, horizon, n_envs, min_steps=threshold)
    queues = [seeds[j::n_envs] for j in range(n_envs)]
    factories = [_env_factory(scene, split, queue) for queue in queues]
    venv: VecEnv = make_vec_env(factories, vec_env)
    try:
        check_policy_fits_scene(policy, venv.observation_space, scene.scene)
        outcomes = _run_episodes(policy, venv, queues, progress, desc=f"eval {split}")
    finally:
        venv.close()
    ordered = [
        outcomes[j][i] for i in range(len(queues[0])) for j in range(n_envs) if i < len(queues[j])
    ]
    successes = int(sum(outcome["success"] for outcome in ordered))
    phase_done(
        progress,
        f"eval {split}: {successes}/{n_rollouts} successes in {time.perf_counter() - start:.1f} s",
    )
    return {
        "success_rate": successes / n_rollouts,
        "successes": successes,
        "episodes": n_rollouts,
        "mean_steps": float(np.mean([outcome["steps"] for outcome in ordered])),
        "outcomes": ordered,
    }


def _horizon(scene: SceneConfig, split: str) -> tuple[int, str]:
    """The time limit of ``scene`` on ``split`` (its keyword, else its spec's) and its simulator."""
    spec = scene_specs().get(scene.scene)
    given = scene.keywords(split).get("max_episode_steps")
    horizon = int(given) if given is not None else (0 if spec is None else spec.max_episode_steps)
    return horizon, "" if spec is None else spec.simulator


def _run_episodes(
    policy: BasePolicy | RolloutPolicy,
    venv: VecEnv,
    queues: list[list[int]],
    progress: bool,
    desc: str,
) -> list[list[dict[str, Any]]]:
    """Steps ``venv`` until every environment has finished the episodes of its queue."""
    n_envs = len(queues)
    outcomes: list[list[dict[str, Any]]] = [[] for _ in range(n_envs)]
    succeeded = np.zeros(n_envs, dtype=bool)
    steps = np.zeros(n_envs, dtype=np.int64)
    observations = venv.reset()
    starts = np.ones(n_envs, dtype=bool)
    total = sum(len(queue) for queue in queues)
    with tqdm(total=total, desc=desc, unit="episode", disable=not bars_enabled(progress)) as bar:
        while any(len(outcomes[j]) < len(queues[j]) for j in range(n_envs)):
            actions, _ = policy.predict(
                observations,  # type: ignore[arg-type]
                episode_start=starts,
                deterministic=True,
            )
            observations, _, dones, infos = venv.step(actions)
            starts = np.asarray(dones, dtype=bool)
            steps += 1
            for j in range(n_envs):
                succeeded[j] |= bool(infos[j].get("success", False))
                if dones[j]:
                    if len(outcomes[j]) < len(queues[j]):
                        index = len(outcomes[j])
                        outcomes[j].append(
                            {
                                "seed": queues[j][index],
                                "success": bool(succeeded[j]),
                                "steps": int(steps[j]),
                            }
                        )
                        bar.update(1)
                    succeeded[j] = False
                    steps[j] = 0
    return outcomes


def evaluate_splits(
    policy: BasePolicy,
    scene: SceneConfig,
    splits: Sequence[str],
    n_rollouts: int,
    seed: int = 0,
    n_envs: int = 4,
    vec_env: str = "dummy",
    progress: bool = True,
) -> dict[str, dict[str, Any]]:
    """:func:`evaluate_policy_success` on each split, by split name."""
    return {
        split: evaluate_policy_success(
            policy,
            scene,
            split,
            n_rollouts,
            seed=seed,
            n_envs=n_envs,
            vec_env=vec_env,
            progress=progress,
        )
        for split in splits
    }
