"""Behaviour cloning with imitation's ``bc.BC``: training, checkpoints, the training curve.

- :class:`TrainConfig`: method, head, epochs and the paper's optimiser defaults.
- :class:`TrainedPolicy`, :func:`load_trained_policy`: a trained policy with its metadata; a run
  directory (re-exported from :mod:`.run_dir`).
- :func:`train_bc`: trains the MLP head on a :class:`~transmask_gym.data.DemoSet` (an
  :data:`EpochHook` can look at the policy after each epoch).
- :func:`training_metadata`: ``training.json`` of a run (shared with the other heads' trainers).

Defaults follow the paper's code: MSE on the deterministic (tanh-bounded) action, Adam with
learning rate 1e-4, batch 64. The observations are standardised with the demonstrations' mean and
standard deviation, which travel inside the extractor's keywords, so they are saved with the policy.

What a run directory holds is described in :mod:`transmask_gym.training.run_dir`.
"""

from __future__ import annotations

import dataclasses
import tempfile
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from imitation.algorithms import bc
from imitation.data import rollout, types
from imitation.util import logger as imitation_logger
from stable_baselines3.common.policies import ActorCriticPolicy, BasePolicy

from transmask_gym._optional import import_optional, require_extra
from transmask_gym.atomic import atomic_write_text
from transmask_gym.baselines.protocol import auxiliary_loss, training_extractor
from transmask_gym.data.provenance import package_versions
from transmask_gym.data.storage import DemoSet
from transmask_gym.masking import fit_standardization, make_loss_calculator
from transmask_gym.policies import get_head
from transmask_gym.progress import bars_enabled, phase_done
from transmask_gym.training.batches import TensorBatches
from transmask_gym.training.methods import METHODS, get_method
from transmask_gym.training.policy import (
    DEFAULT_NET_ARCH,
    HEADS,
    build_policy,
    prepare_representation,
)
from transmask_gym.training.run_dir import (
    CURVE_FILE,
    POLICY_FILE,
    TRAINING_FILE,
    TrainedPolicy,
    curve_csv,
    load_trained_policy,
    save_policy_checkpoint,
)

__all__ = [
    "CURVE_FILE",
    "POLICY_FILE",
    "TRAINING_FILE",
    "EpochHook",
    "TrainConfig",
    "TrainedPolicy",
    "load_trained_policy",
    "train_bc",
    "training_metadata",
]

LOSSES = ("mse", "nll")

EpochHook = Callable[[int, BasePolicy, float], None]
"""``hook(epoch, policy, loss)``: called by :func:`train_bc` after each epoch (1-based)."""


@dataclass
class TrainConfig:
    """How to train.

    Attributes:
        method: Method name (``bc``, ``transmask``, ``transmask-sparsemax``, ...).
        head: Policy head (``mlp`` or ``dp``; see :data:`~transmask_gym.policies.HEADS`).
        epochs: Passes over the demonstrations.
        batch_size: Transitions per gradient step.
        lr: Adam learning rate.
        loss: ``mse`` (the paper's, on the deterministic action) or ``nll`` (imitation's default).
        net_arch: Hidden widths of the policy MLP.
        activation: ``relu`` or ``tanh`` between hidden layers.
        train_seed: Seed of weight initialisation and batch order.
        checkpoint_every: Save a checkpoint every this many epochs (0: only the final policy).
        tensorboard: Also log the curve to TensorBoard (needs the ``tensorboard`` package).
        torch_threads: ``torch.set_num_threads`` for training (0 keeps torch's default). One
            thread is fastest for these small networks; with more threads than idle cores,
            every small op waits on the others (seen here: 10 us vs 560 us per op).
        device: Torch device of the mlp head's training (``"cuda"`` for the pixel methods on
            a GPU); the trained policy stays there.
        progress: Show progress bars.
        head_kwargs: Options of heads that have an options dataclass (``dp``:
            :class:`~transmask_gym.policies.diffusion.DiffusionConfig` fields).
        method_kwargs: Options of methods that have an options dataclass (e.g. ``stg``:
            ``strength``, ``sigma``; see ``transmask-gym train --help``).
    """

    method: str = field(
        default="transmask", metadata={"help": f"Method: one of {', '.join(sorted(METHODS))}."}
    )
    head: str = field(
        default="mlp", metadata={"help": f"Policy head: one of {', '.join(sorted(HEADS))}."}
    )
    epochs: int = field(default=300, metadata={"help": "Passes over the demonstrations."})
    batch_size: int = field(default=64, metadata={"help": "Transitions per gradient step."})
    lr: float = field(default=1e-4, metadata={"help": "Adam learning rate."})
    loss: str = field(
        default="mse",
        metadata={"help": "mse (paper: on the deterministic action) or nll (imitation default)."},
    )
    net_arch: tuple[int, ...] = field(
        default=DEFAULT_NET_ARCH, metadata={"help": "Hidden widths of the policy MLP."}
    )
    activation: str = field(default="relu", metadata={"help": "relu or tanh between layers."})
    train_seed: int = field(default=0, metadata={"help": "Seed of initialisation and batch order."})
    checkpoint_every: int = field(
        default=0, metadata={"help": "Checkpoint every this many epochs (0: final policy only)."}
    )
    tensorboard: bool = field(
        default=False, metadata={"help": "Also log to TensorBoard (needs `tensorboard`)."}
    )
    torch_threads: int = field(
        default=1, metadata={"help": "torch threads (0: torch's default; 1 is fastest here)."}
    )
    device: str = field(
        default="cpu", metadata={"help": "Torch device of training (cuda for the pixel methods)."}
    )
    progress: bool = field(default=True, metadata={"help": "Show progress bars."})
    head_kwargs: dict[str, Any] = field(
        default_factory=dict,
        metadata={"help": "Head options as JSON, e.g. '{\"inference_steps\": 10}' for dp."},
    )
    method_kwargs: dict[str, Any] = field(
        default_factory=dict,
        metadata={"help": "Method options as JSON, e.g. '{\"strength\": 0.01}' for stg."},
    )

    def __post_init__(self) -> None:
        method = get_method(self.method)
        get_head(self.head).parse_options(self.head_kwargs)
        method.check_head(self.head)
        method.parse_options(self.method_kwargs)
        self.head_kwargs = dict(self.head_kwargs)
        self.method_kwargs = dict(self.method_kwargs)
        if self.loss not in LOSSES:
            raise ValueError(f"Unknown loss {self.loss!r}; choose one of {list(LOSSES)}.")
        for name in ("epochs", "batch_size"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)!r}.")
        if not self.lr > 0:
            raise ValueError(f"lr must be positive, got {self.lr!r}.")
        if self.checkpoint_every < 0:
            raise ValueError(f"checkpoint_every must be >= 0, got {self.checkpoint_every}.")
        self.net_arch = tuple(int(width) for width in self.net_arch)


class _LossRecorder:
    """A loss calculator plus the extractor's auxiliary loss; records each batch's total."""

    def __init__(self, inner: Any) -> None:
        self.inner = inner
        self.losses: list[float] = []

    def __call__(self, policy: ActorCriticPolicy, obs: Any, acts: Any) -> bc.BCTrainingMetrics:
        metrics = self.inner(policy, obs, acts)
        extra = auxiliary_loss(training_extractor(policy))
        if extra is not None:
            metrics = dataclasses.replace(metrics, loss=metrics.loss + extra)
        self.losses.append(float(metrics.loss.detach()))
        return metrics

    def pop_mean(self) -> tuple[float, int]:
        mean, count = float(np.mean(self.losses)), len(self.losses)
        self.losses = []
        return mean, count


def _tensorboard_writer(directory: Path | None) -> Any:
    require_extra("tensorboard", "tensorboard", purpose="tensorboard=True")
    writer = import_optional("torch.utils.tensorboard", extra="tensorboard").SummaryWriter
    return writer(log_dir=str(directory / "tensorboard") if directory else None)


def training_metadata(
    config: TrainConfig, demos: DemoSet, curve: list[dict[str, float]], start: float
) -> dict[str, Any]:
    """``training.json`` of a run that started at ``time.perf_counter() == start``."""
    return {
        "config": dataclasses.asdict(config),
        "scene": demos.manifest["scene"],
        "keywords": demos.manifest["keywords"],
        "state_layout": demos.manifest["state_layout"],
        "visual": demos.manifest.get("visual"),
        "demos": {
            key: demos.manifest.get(key)
            for key in ("n_demos", "seed", "split", "attempts", "discarded", "n_transitions")
        }
        | {"path": str(demos.path) if demos.path else None},
        "final_loss": curve[-1]["loss"] if curve else None,
        "train_time_s": round(time.perf_counter() - start, 3),
        "versions": package_versions(),
    }


def train_bc(
    config: TrainConfig,
    demos: DemoSet,
    out_dir: Path | str | None = None,
    epoch_hook: EpochHook | None = None,
) -> TrainedPolicy:
    """Trains ``config.method`` on ``demos`` with imitation's ``bc.BC``.

    The method's extractor's ``auxiliary_loss()`` (where it has one) is added to every
    batch's imitation loss; its ``pretrain`` (where it has one) runs first.

    Args:
        config: How to train.
        demos: The demonstrations (their manifest gives the spaces and the state layout).
        out_dir: If given, the run directory: checkpoints, the curve and the final policy are
            written there as training goes.
        epoch_hook: If given, called as ``epoch_hook(epoch, policy, loss)`` after each epoch
            (1-based), e.g. to score the policy part-way (the validation search does). It must
            not draw from torch's random stream or change the policy; training mode is set
            back after it returns, so a hook may call ``set_training_mode(False)``.

    Returns:
        The trained policy with its metadata and curve.

    Raises:
        ValueError: If there are fewer transitions than one batch, or the head is not ``mlp``
            (:func:`~transmask_gym.training.train_policy` picks each head's trainer).
    """
    if config.head != "mlp":
        raise ValueError(
            f"train_bc trains the mlp head, not {config.head!r}; use train_policy(config, ...), "
            "which asks the heads registry for the head's trainer."
        )
    if demos.n_transitions < config.batch_size:
        raise ValueError(
            f"The demonstrations hold {demos.n_transitions} transitions, fewer than one batch "
            f"(batch_size={config.batch_size}); collect more demos or lower batch_size."
        )
    start = time.perf_counter()
    if config.torch_threads:
        torch.set_num_threads(config.torch_threads)
    torch.manual_seed(config.train_seed)
    method = get_method(config.method)
    observation_space, action_space = demos.spaces()
    standardization = fit_standardization(demos.observations())
    policy = build_policy(
        method,
        "mlp",
        observation_space,
        action_space,
        standardization,
        state_layout=demos.manifest["state_layout"],
        net_arch=config.net_arch,
        activation=config.activation,
        method_kwargs=config.method_kwargs,
    )
    if not isinstance(policy, ActorCriticPolicy):  # pragma: no cover - the registry's contract
        raise TypeError(f"The mlp head built a {type(policy).__name__}, not an ActorCriticPolicy.")
    prepare_representation(method, policy, demos, config)
    policy.set_training_mode(True)
    transitions = rollout.flatten_trajectories(demos.trajectories)
    batches = TensorBatches(
        types.assert_not_dictobs(transitions.obs),
        policy.scale_action(transitions.acts).astype(np.float32),
        config.batch_size,
        device=config.device,
    )
    with tempfile.TemporaryDirectory() as log_dir:
        # bc.BC peeks at the first batch of an iterable: fork_rng keeps that peek out of the
        # shuffle stream, so the batches are those imitation's own loader would draw.
        with torch.random.fork_rng(devices=[]):
            trainer = bc.BC(
                observation_space=observation_space,
                action_space=action_space,
                rng=np.random.default_rng(config.train_seed),
                policy=policy,
                demonstrations=batches,
                batch_size=config.batch_size,
                optimizer_kwargs={"lr": config.lr},
                device=config.device,
                custom_logger=imitation_logger.configure(log_dir, format_strs=[]),
            )
        # The logger above writes nowhere, so imitation's per-batch metrics are not computed.
        recorder = _LossRecorder(make_loss_calculator(config.loss, diagnostics=False))
        trainer.loss_calculator = recorder  # type: ignore[assignment]
        run_dir = Path(out_dir) if out_dir is not None else None
        writer = _tensorboard_writer(run_dir) if config.tensorboard else None
        curve: list[dict[str, float]] = []
        epoch_start = time.perf_counter()

        def on_epoch_end() -> None:
            nonlocal epoch_start
            loss, batches = recorder.pop_mean()
            epoch = len(curve) + 1
            seconds = time.perf_counter() - epoch_start
            curve.append({"epoch": epoch, "loss": loss, "batches": batches, "seconds": seconds})
            epoch_start = time.perf_counter()
            if writer is not None:
                writer.add_scalar("bc/loss", loss, epoch)
            if epoch_hook is not None:
                epoch_hook(epoch, policy, loss)
                policy.set_training_mode(True)
            if run_dir is not None:
                atomic_write_text(run_dir / CURVE_FILE, curve_csv(curve))
                if config.checkpoint_every and epoch % config.checkpoint_every == 0:
                    (run_dir / "checkpoints").mkdir(parents=True, exist_ok=True)
                    save_policy_checkpoint(policy, run_dir / "checkpoints" / f"epoch_{epoch:04d}")

        with warnings.catch_warnings():
            # imitation logs batch 0's metrics with float() on a tensor that requires grad.
            warnings.filterwarnings("ignore", message="Converting a tensor with requires_grad")
            trainer.train(
                n_epochs=config.epochs,
                on_epoch_end=on_epoch_end,
                progress_bar=bars_enabled(config.progress),
                log_interval=10**9,
            )
        if writer is not None:
            writer.close()
    policy.set_training_mode(False)
    final_loss = curve[-1]["loss"] if curve else None
    loss_text = "n/a" if final_loss is None else f"{final_loss:.4g}"
    phase_done(
        config.progress,
        f"train {config.method}/{config.head}: {len(curve)} epochs, final loss {loss_text}, "
        f"{time.perf_counter() - start:.1f} s",
    )
    metadata = training_metadata(config, demos, curve, start)
    trained = TrainedPolicy(policy=policy, metadata=metadata, curve=curve)
    if out_dir is not None:
        trained.save(out_dir)
    return trained
