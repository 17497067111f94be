"""SB3 vectorised scenes whose image features are computed once per step for all environments.

- :data:`VEC_ENVS`: ``dummy`` (one process), ``subproc`` (one process per environment) and
  ``auto`` (:func:`choose_vec_env` picks one of the two).
- :func:`choose_vec_env`: ``subproc`` where its start-up pays off and a core is idle.
- :func:`idle_cores`: usable cores minus the one-minute load average.
- :func:`make_vec_env`: a ``DummyVecEnv`` / ``SubprocVecEnv`` of scene factories; visual scenes
  come wrapped in :class:`VecBatchedFeatures`.
- :class:`VecBatchedFeatures`: one ResNet-18 forward per vector step, over every environment and
  camera (and the terminal observations of the environments whose episode just ended).
- :class:`DeferFeatures`: the per-environment wrapper that switches a visual scene to transport
  observations (:meth:`~transmask_gym.observations.wrapper.VisualObservation.defer_features`).

With ``subproc`` the environments render in their own processes and send their raw images; the
encoder runs once in the parent. The states are the inline wrapper's to float rounding
(:mod:`transmask_gym.observations.batched`).

Example:
    >>> import transmask_gym
    >>> from transmask_gym.data import SceneConfig, make_scene_env
    >>> scene = SceneConfig("TransMask/metaworld-reach-v0", obs_mode="visual", scene_kwargs={
    ...     "image_size": 32, "image_weights": "random"})
    >>> venv = make_vec_env([lambda: make_scene_env(scene, "id")] * 2, "dummy")
    >>> venv.reset().shape == (2, venv.get_attr("state_layout")[0].size)
    True
    >>> venv.close()
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from typing import Any

import gymnasium
import numpy as np
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv, VecEnvWrapper
from stable_baselines3.common.vec_env.base_vec_env import VecEnvStepReturn

from transmask_gym.observations.batched import BatchedFeatures, FeatureSpec
from transmask_gym.observations.wrapper import find_visual_wrapper

__all__ = [
    "DEFAULT_MIN_STEPS",
    "SUBPROC_MIN_STEPS",
    "VEC_ENVS",
    "DeferFeatures",
    "VecBatchedFeatures",
    "choose_vec_env",
    "idle_cores",
    "make_vec_env",
]

VEC_ENVS = ("dummy", "subproc", "auto")
_KINDS = ("dummy", "subproc")
SUBPROC_MIN_STEPS: dict[str, int] = {"metaworld": 26_000, "robosuite": 3_600}
"""Environment steps (``n_rollouts x horizon``) from which ``auto`` chooses ``subproc``, per
simulator: the break-even of 4 subprocesses against 4 environments in one process (their extra
start-up over the step time they save), from ``benchmarks/eval_vec_env.py``
(``docs/guide/states.md``). A robosuite step costs several times a Meta-World step, so its
subprocesses pay off sooner."""
DEFAULT_MIN_STEPS = max(SUBPROC_MIN_STEPS.values())


def idle_cores() -> float:
    """Cores this process may use minus the one-minute load average (this process included)."""
    usable = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return max(0.0, float(usable or 1) - os.getloadavg()[0])


def choose_vec_env(
    n_rollouts: int,
    horizon: int,
    n_envs: int,
    *,
    idle: float | None = None,
    min_steps: int = DEFAULT_MIN_STEPS,
) -> str:
    """``"subproc"`` when its start-up pays off and a core is idle, else ``"dummy"``.

    Subprocesses pay a start-up (spawning, importing, compiling each model again) that only a
    long enough evaluation earns back, and only when another core is idle to step them on: the
    rule is ``n_envs > 1``, ``n_rollouts * horizon >= min_steps`` (the most steps the
    evaluation can take) and ``idle >= 1``.

    Args:
        n_rollouts: Episodes to run.
        horizon: The scene's time limit.
        n_envs: Environments stepped together.
        idle: Idle cores (``None``: :func:`idle_cores` now).
        min_steps: The break-even number of environment steps (the scene's simulator's
            :data:`SUBPROC_MIN_STEPS`).

    >>> choose_vec_env(20, 500, 4, idle=1.2, min_steps=4000)
    'subproc'
    >>> choose_vec_env(20, 500, 4, idle=0.3, min_steps=4000)
    'dummy'
    """
    if n_envs <= 1 or int(n_rollouts) * int(horizon) < min_steps:
        return "dummy"
    return "subproc" if (idle_cores() if idle is None else idle) >= 1.0 else "dummy"


class DeferFeatures(gymnasium.Wrapper):
    """Switches ``env``'s visual wrapper (if it computes image features) to deferred features.

    Attribute ``feature_spec`` is the :class:`FeatureSpec` to fill them in with, or ``None``
    when ``env`` has no image features (privileged, ``boxes`` or ``pixels`` states), in which
    case observations pass unchanged.
    """

    def __init__(self, env: gymnasium.Env[Any, Any]) -> None:
        visual = find_visual_wrapper(env)
        spec = visual.defer_features() if visual is not None and visual.encoder else None
        super().__init__(env)
        self.feature_spec: FeatureSpec | None = spec


class VecBatchedFeatures(VecEnvWrapper):
    """Fills in the image features of every environment's observation with one encoder forward.

    Args:
        venv: Environments wrapped in :class:`DeferFeatures` (their observations are transport
            observations of ``spec.transport``).
        spec: How to fill them in.
        max_images: Most images per forward pass.

    Attribute ``state_layout`` is the visual state's layout.
    """

    def __init__(self, venv: VecEnv, spec: FeatureSpec, *, max_images: int = 64) -> None:
        self.features = BatchedFeatures(spec, max_images=max_images)
        space = venv.observation_space
        if not isinstance(space, gymnasium.spaces.Box) or space.shape != (spec.transport.size,):
            raise ValueError(
                f"VecBatchedFeatures needs environments that emit transport observations of "
                f"{spec.transport.size} numbers (wrap each in DeferFeatures); got {space}."
            )
        super().__init__(venv, observation_space=self.features.observation_space(space))
        self.state_layout = spec.layout

    def reset(self) -> np.ndarray:
        """Resets every environment; their visual states."""
        return self.features(np.asarray(self.venv.reset()))

    def step_wait(self) -> VecEnvStepReturn:
        """Steps every environment; the visual states (terminal ones too, in ``infos``)."""
        observations, rewards, dones, infos = self.venv.step_wait()
        batch = np.asarray(observations, dtype=np.float32)
        ends = [j for j, info in enumerate(infos) if "terminal_observation" in info]
        if ends:
            terminal = np.stack([infos[j]["terminal_observation"] for j in ends])
            batch = np.concatenate([batch, terminal.astype(np.float32, copy=False)])
        filled = self.features(batch)
        n_envs = len(observations)
        for k, j in enumerate(ends):
            infos[j]["terminal_observation"] = filled[n_envs + k]
        return filled[:n_envs], rewards, dones, infos


def _deferring(factory: Callable[[], gymnasium.Env]) -> Callable[[], gymnasium.Env]:
    def make() -> gymnasium.Env:
        return DeferFeatures(factory())

    return make


def make_vec_env(
    factories: Sequence[Callable[[], gymnasium.Env]], kind: str = "dummy", *, batched: bool = True
) -> VecEnv:
    """The vectorised env of ``factories``, image features batched across it.

    Args:
        factories: One callable per environment that builds it.
        kind: ``"dummy"`` (one process) or ``"subproc"`` (one process per environment); resolve
            ``"auto"`` with :func:`choose_vec_env` first.
        batched: Compute image features in one forward per step (``False``: each environment
            encodes its own images, as a single env does).

    Raises:
        ValueError: For an unknown ``kind`` or no factories.
    """
    if kind not in _KINDS:
        raise ValueError(
            f"Unknown vec_env {kind!r} here; choose one of {list(_KINDS)} (resolve 'auto' with "
            "choose_vec_env)."
        )
    if not factories:
        raise ValueError("make_vec_env needs at least one environment factory.")
    wrapped = [_deferring(f) for f in factories] if batched else list(factories)
    venv: VecEnv = DummyVecEnv(wrapped) if kind == "dummy" else SubprocVecEnv(wrapped)
    if not batched:
        return venv
    spec = venv.get_attr("feature_spec", indices=[0])[0]
    return venv if spec is None else VecBatchedFeatures(venv, spec)
