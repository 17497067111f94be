"""RL on a TransMask scene: SB3 PPO / SAC / TD3 with TransMask or a plain flatten in front.

- :class:`RLRun`: the trained model, its learning curve and metadata; ``save`` a run directory.
- :func:`train_rl`: trains, evaluating on the splits as it goes.
- :func:`build_rl_model`: the untrained (possibly warm-started) SB3 model on the training envs.
- :func:`make_train_env`: the seeded ``DummyVecEnv`` of training scenes.
- :func:`warmup_statistics`: state statistics of random-action steps (the fixed standardisation).

The reward is the scene's own dense reward (Meta-World's). Training episodes end only at the
time limit (``max_episode_steps``; a success does not end them, so the agent is not taught to
avoid success), evaluation episodes also at the first success
(:func:`~transmask_gym.training.evaluate.evaluate_splits`, the evaluator BC uses, with the same
seeded spawns for every method). The training environments take the scene's keywords plus
``randomize`` (domain randomisation); the evaluation ones only the scene's keywords.

A run directory holds ``model.zip`` (SB3 ``save``), ``rl.json`` (config, scene, layout, curve,
final evaluation, mask summary, versions), ``learning_curve.csv`` / ``.png`` (success rate vs
environment steps per split), ``mask.png`` (the acting extractor's mask, for TransMask),
``checkpoints/step_XXXXXXXX.zip`` and ``tensorboard/``.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
import torch
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv

from transmask_gym._optional import require_extra
from transmask_gym.atomic import atomic_path, atomic_write_json, atomic_write_text
from transmask_gym.data.provenance import package_versions
from transmask_gym.data.scene_config import SceneConfig
from transmask_gym.layout import StateLayout
from transmask_gym.masking import NormalizedFlattenExtractor, TransMask, fit_standardization
from transmask_gym.progress import bars_enabled, phase_done
from transmask_gym.rl.algorithms import acting_extractor, check_action_space, get_algorithm
from transmask_gym.rl.config import RLConfig
from transmask_gym.rl.curves import plot_learning_curve
from transmask_gym.rl.warmstart import apply_warm_start, load_bc_run, warm_extractor_kwargs
from transmask_gym.scenes import make_scene
from transmask_gym.training.evaluate import EvalConfig, evaluate_splits
from transmask_gym.training.methods import get_method
from transmask_gym.training.readout import mask_summary, write_mask_heatmap

__all__ = [
    "RL_FILE",
    "RLRun",
    "build_rl_model",
    "make_train_env",
    "train_rl",
    "warmup_statistics",
]

RL_FILE = "rl.json"
MODEL_FILE = "model.zip"
CURVE_FILE = "learning_curve.csv"


@dataclass
class RLRun:
    """A trained RL model and what it did.

    Attributes:
        model: The SB3 algorithm (``model.policy`` acts).
        curve: One row per evaluation and split: ``steps``, ``split``, ``success_rate``.
        metadata: ``rl.json``.
    """

    model: BaseAlgorithm
    curve: list[dict[str, Any]]
    metadata: dict[str, Any] = field(default_factory=dict)

    @property
    def layout(self) -> StateLayout:
        """The scene's state layout."""
        return StateLayout.from_dict(self.metadata["state_layout"])

    def final_success(self) -> dict[str, float]:
        """The last evaluation's success rate per split."""
        last = max(row["steps"] for row in self.curve)
        return {row["split"]: row["success_rate"] for row in self.curve if row["steps"] == last}


def _train_keywords(scene: SceneConfig, config: RLConfig) -> dict[str, Any]:
    return {
        **scene.keywords("id"),
        **config.randomize,
        "max_episode_steps": config.max_episode_steps,
    }


def make_train_env(scene: SceneConfig, config: RLConfig) -> VecEnv:
    """``config.train_envs`` training scenes (split ``id`` plus ``randomize``) in a DummyVecEnv."""
    keywords = _train_keywords(scene, config)

    def make() -> gymnasium.Env:
        return make_scene(scene.scene, **keywords)

    return DummyVecEnv([make] * config.train_envs)


def warmup_statistics(venv: VecEnv, steps: int, seed: int) -> dict[str, tuple[float, ...]]:
    """``fit_standardization`` of the states seen in ``steps`` seeded random-action steps."""
    venv.seed(seed)
    venv.action_space.seed(seed)
    observations = [np.asarray(venv.reset())]
    for _ in range(max(1, steps // venv.num_envs)):
        actions = np.stack([venv.action_space.sample() for _ in range(venv.num_envs)])
        obs, _, _, _ = venv.step(actions)
        observations.append(np.asarray(obs))
    return fit_standardization(np.concatenate(observations))


class _SplitEvaluation(BaseCallback):
    """Evaluates the policy on the splits every ``every`` steps and at the end."""

    def __init__(
        self,
        run: _RunContext,
        every: int,
    ) -> None:
        super().__init__()
        self.run = run
        self.every = every
        self.next_at = every if every else None

    def _on_step(self) -> bool:
        if self.next_at is not None and self.num_timesteps >= self.next_at:
            self.run.evaluate(self.num_timesteps, self.logger)
            while self.next_at <= self.num_timesteps:
                self.next_at += self.every
        return True


class _Checkpoints(BaseCallback):
    def __init__(self, directory: Path, every: int) -> None:
        super().__init__()
        self.directory = directory
        self.every = every
        self.next_at = every

    def _on_step(self) -> bool:
        if self.num_timesteps >= self.next_at:
            self.directory.mkdir(parents=True, exist_ok=True)
            _save_model(self.model, self.directory / f"step_{self.num_timesteps:08d}.zip")
            while self.next_at <= self.num_timesteps:
                self.next_at += self.every
        return True


@dataclass
class _RunContext:
    model: BaseAlgorithm
    eval_scene: SceneConfig
    evaluation: EvalConfig
    out_dir: Path | None
    progress: bool = False
    curve: list[dict[str, Any]] = field(default_factory=list)
    results: dict[str, Any] = field(default_factory=dict)

    def evaluate(self, steps: int, logger: Any = None) -> None:
        results = evaluate_splits(
            self.model.policy,
            self.eval_scene,
            self.evaluation.splits,
            self.evaluation.n_rollouts,
            seed=self.evaluation.eval_seed,
            n_envs=self.evaluation.n_envs,
            vec_env=self.evaluation.vec_env,
            progress=False,
        )
        self.results = results
        for split, numbers in results.items():
            self.curve.append(
                {"steps": int(steps), "split": split, "success_rate": numbers["success_rate"]}
            )
            if logger is not None:
                logger.record(f"eval/success_{split}", numbers["success_rate"])
        if logger is not None:  # written now, at this step (SB3 dumps only every few episodes)
            logger.dump(int(steps))
        rates = ", ".join(f"{split} {n['success_rate']:.2f}" for split, n in results.items())
        phase_done(self.progress, f"rl eval at {steps} steps: success {rates}")
        if self.out_dir is not None:
            atomic_write_text(self.out_dir / CURVE_FILE, _curve_csv(self.curve))


def _curve_csv(curve: list[dict[str, Any]]) -> str:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=["steps", "split", "success_rate"])
    writer.writeheader()
    writer.writerows(curve)
    return buffer.getvalue()


def _save_model(model: BaseAlgorithm, path: Path) -> None:
    with atomic_path(path) as temporary, temporary.open("wb") as handle:
        model.save(handle)


def _extractor(
    config: RLConfig, standardization: dict[str, Any], layout: StateLayout
) -> tuple[type, dict[str, Any]]:
    if config.extractor == "flatten":
        return NormalizedFlattenExtractor, {"standardize": "fixed", **standardization}
    method = get_method(config.extractor)
    kwargs = {**method.extractor_kwargs, "standardize": "fixed", **standardization}
    kwargs["state_layout"] = layout.to_dict()
    return method.extractor_class(), kwargs


def _tensorboard_dir(config: RLConfig, out_dir: Path | None) -> str | None:
    if not config.tensorboard:
        return None
    require_extra("tensorboard", "tensorboard", purpose="tensorboard=True")
    return str((out_dir or Path(".")) / "tensorboard")


def build_rl_model(
    scene: SceneConfig, config: RLConfig, out_dir: Path | None = None
) -> tuple[BaseAlgorithm, StateLayout]:
    """The untrained SB3 model on ``config.train_envs`` training scenes, warm-started if asked.

    Returns:
        The model (its ``get_env()`` is the training ``DummyVecEnv``) and the scene's layout.

    Raises:
        ValueError: For an algorithm that does not fit the action space, or a warm-start run of
            another scene or state size.
    """
    spec = get_algorithm(config.algorithm)
    venv = make_train_env(scene, config)
    try:
        check_action_space(spec, venv.action_space)
        layout: StateLayout = venv.env_method("get_wrapper_attr", "state_layout")[0]
        trained = None
        if config.warm_start is not None:
            trained = load_bc_run(config.warm_start, scene.scene, venv.observation_space)
            extractor_class: type = TransMask
            extractor_kwargs = warm_extractor_kwargs(trained)
        else:
            statistics = warmup_statistics(venv, config.standardize_steps, config.rl_seed + 1)
            extractor_class, extractor_kwargs = _extractor(config, statistics, layout)
        torch.manual_seed(config.rl_seed)
        policy_kwargs: dict[str, Any] = {
            "features_extractor_class": extractor_class,
            "features_extractor_kwargs": extractor_kwargs,
            "net_arch": list(config.net_arch),
            "activation_fn": torch.nn.ReLU,
        }
        if not spec.off_policy:
            policy_kwargs["net_arch"] = {"pi": list(config.net_arch), "vf": list(config.net_arch)}
        algo_kwargs: dict[str, Any] = {"learning_rate": config.lr, "batch_size": config.batch_size}
        if spec.off_policy:
            algo_kwargs["learning_starts"] = config.learning_starts
        algo_kwargs.update(config.algo_kwargs)
        model = spec.algorithm_class()(
            "MlpPolicy",
            venv,
            policy_kwargs=policy_kwargs,
            seed=config.rl_seed,
            device="cpu",
            verbose=0,
            tensorboard_log=_tensorboard_dir(config, out_dir),
            **algo_kwargs,
        )
        if trained is not None:
            apply_warm_start(model, trained, config.mask, config.warm_policy)
    except BaseException:
        venv.close()
        raise
    return model, layout


def train_rl(
    scene: SceneConfig,
    config: RLConfig,
    evaluation: EvalConfig | None = None,
    out_dir: Path | str | None = None,
    progress: bool = True,
) -> RLRun:
    """Trains ``config.algorithm`` on ``scene`` with the scene's dense reward.

    Args:
        scene: The scene and its keywords (the evaluation splits use these).
        config: Algorithm, extractor, budget, warm start.
        evaluation: Rollouts and splits of the periodic evaluation (default: 20 per split).
        out_dir: Run directory (written as training goes); ``None`` writes nothing.
        progress: Show SB3's progress bar on a terminal (elsewhere one line per evaluation).

    Returns:
        The run: model, learning curve (evaluated at step 0, every ``eval_every`` steps and at
        the end) and metadata.

    Raises:
        ValueError: For an algorithm that does not fit the action space, or a warm-start run of
            another scene or state size (and the config's own checks).
    """
    start = time.perf_counter()
    evaluation = evaluation or EvalConfig()
    if config.torch_threads:
        torch.set_num_threads(config.torch_threads)
    run_dir = Path(out_dir) if out_dir is not None else None
    if run_dir is not None:
        run_dir.mkdir(parents=True, exist_ok=True)
    model, layout = build_rl_model(scene, config, out_dir=run_dir)
    venv = model.get_env()
    try:
        eval_scene = dataclasses.replace(
            scene,
            scene_kwargs={**scene.scene_kwargs, "max_episode_steps": config.max_episode_steps},
        )
        context = _RunContext(model, eval_scene, evaluation, run_dir, progress)
        context.evaluate(0)
        callbacks: list[BaseCallback] = [_SplitEvaluation(context, config.eval_every)]
        if config.checkpoint_every and run_dir is not None:
            callbacks.append(_Checkpoints(run_dir / "checkpoints", config.checkpoint_every))
        model.learn(
            total_timesteps=config.total_steps,
            callback=CallbackList(callbacks),
            progress_bar=bars_enabled(progress),
            tb_log_name="rl",
        )
        if not context.curve or context.curve[-1]["steps"] != model.num_timesteps:
            context.evaluate(model.num_timesteps, model.logger)
    finally:
        if venv is not None:
            venv.close()
    metadata = {
        "config": dataclasses.asdict(config),
        "scene": dataclasses.asdict(scene),
        "state_layout": layout.to_dict(),
        "evaluation": dataclasses.asdict(evaluation),
        "curve": context.curve,
        "final": {split: numbers["success_rate"] for split, numbers in context.results.items()},
        "final_splits": {
            split: {key: numbers[key] for key in ("success_rate", "successes", "episodes")}
            for split, numbers in context.results.items()
        },
        "mask": _mask_summary(model, layout),
        "train_time_s": round(time.perf_counter() - start, 3),
        "versions": package_versions(),
    }
    run = RLRun(model=model, curve=context.curve, metadata=metadata)
    if run_dir is not None:
        _write_run(run, run_dir)
    return run


def _mask_summary(model: BaseAlgorithm, layout: StateLayout) -> dict[str, Any] | None:

    holder = _ActingPolicy(model)
    return mask_summary(holder, layout)  # type: ignore[arg-type]


class _ActingPolicy:
    """Presents the acting extractor as ``features_extractor`` (what the BC read-out reads)."""

    def __init__(self, model: BaseAlgorithm) -> None:
        self.features_extractor = acting_extractor(model.policy)


def _write_run(run: RLRun, directory: Path) -> None:

    _save_model(run.model, directory / MODEL_FILE)
    atomic_write_text(directory / CURVE_FILE, _curve_csv(run.curve))
    plot_learning_curve(
        run.curve, directory / "learning_curve.png", title=_title(run.metadata["config"])
    )
    write_mask_heatmap(
        _ActingPolicy(run.model),  # type: ignore[arg-type]
        run.layout,
        directory / "mask.png",
        title=f"{_title(run.metadata['config'])}: actor mask",
    )
    atomic_write_json(directory / RL_FILE, run.metadata)


def _title(config: dict[str, Any]) -> str:
    warm = f", BC mask {config['mask']}" if config.get("warm_start") else ""
    return f"{config['algorithm'].upper()} + {config['extractor']}{warm}"
