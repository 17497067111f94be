"""The diffusion head's training loop on a demonstration set.

- :func:`train_diffusion`: trains a :class:`~transmask_gym.policies.diffusion.DiffusionPolicy`
  (the ``dp`` head's trainer in the heads registry).
- :class:`DiffusionOptimizer`: AdamW, the learning-rate schedule and the EMA; one ``step``.
- :func:`minmax_standardization`: per-dimension min-max to ``[-1, 1]`` as extractor statistics.

The demonstrations (the same cached sets as the MLP head's) are cut into windows of ``T_o``
observations and ``T_p`` actions that never cross an episode boundary
(:func:`~transmask_gym.policies.diffusion.window_indices`). Each batch of windows costs one
AdamW step (Chi et al.: lr 1e-4, betas (0.95, 0.999), weight decay 1e-6) under a cosine schedule
with linear warm-up, then one EMA update (diffusers' ``EMAModel`` with warm-up power 0.75); the
EMA weights act and are saved. Seeded: the same config and demonstrations give the same weights.
The method's extractor's ``auxiliary_loss()`` (where it has one) is added to each step's
diffusion loss, and its ``pretrain`` (where it has one) runs before the first step.

The run directory is the MLP head's (``policy.json`` + ``model.safetensors``, ``training.json``,
``training_curve.csv`` with ``epoch, loss, batches, seconds``, ``checkpoints/epoch_XXXX/``,
optionally ``tensorboard/``), so :func:`~transmask_gym.training.load_trained_policy` reads
either head.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tqdm.auto import tqdm

from transmask_gym._optional import import_optional
from transmask_gym.atomic import atomic_write_text
from transmask_gym.baselines.protocol import auxiliary_loss
from transmask_gym.data.storage import DemoSet
from transmask_gym.masking import fit_standardization
from transmask_gym.policies import get_head
from transmask_gym.policies.diffusion import DiffusionConfig, DiffusionPolicy, window_indices
from transmask_gym.progress import bars_enabled, phase_done
from transmask_gym.training.bc_train import (
    CURVE_FILE,
    TrainConfig,
    TrainedPolicy,
    _tensorboard_writer,
    training_metadata,
)
from transmask_gym.training.methods import get_method
from transmask_gym.training.policy import build_policy, prepare_representation
from transmask_gym.training.run_dir import curve_csv, save_policy_checkpoint

__all__ = ["DiffusionOptimizer", "minmax_standardization", "train_diffusion"]


def minmax_standardization(
    observations: np.ndarray, min_half_range: float = 1e-2
) -> dict[str, tuple[float, ...]]:
    """Statistics that make a fixed-standardising extractor map each element's range to [-1, 1].

    ``input_mean`` is the midpoint and ``input_std`` the half range (floored, so constant
    elements are not blown up), in the keywords ``fit_standardization`` returns.

    Example:
        >>> minmax_standardization(np.array([[0.0, 1.0], [4.0, 1.0]]))
        {'input_mean': (2.0, 1.0), 'input_std': (2.0, 0.01)}
    """
    array = np.asarray(observations, dtype=np.float64).reshape(len(observations), -1)
    if array.shape[0] == 0 or not np.all(np.isfinite(array)):
        raise ValueError("minmax_standardization needs a non-empty array of finite values.")
    low, high = array.min(axis=0), array.max(axis=0)
    return {
        "input_mean": tuple(float(v) for v in (low + high) / 2),
        "input_std": tuple(float(v) for v in np.maximum((high - low) / 2, min_half_range)),
    }


def _observation_statistics(
    options: DiffusionConfig, observations: np.ndarray
) -> Mapping[str, Any]:
    if options.obs_normalization == "minmax":
        return minmax_standardization(observations)
    return fit_standardization(observations)


class DiffusionOptimizer:
    """AdamW, the cosine schedule with warm-up and the EMA of one diffusion policy.

    Args:
        policy: The policy whose ``model`` is trained.
        options: Its :class:`~transmask_gym.policies.diffusion.DiffusionConfig`.
        lr: Peak learning rate.
        total_steps: Length of the cosine schedule.
    """

    def __init__(
        self, policy: DiffusionPolicy, options: DiffusionConfig, lr: float, total_steps: int
    ) -> None:
        optimization = import_optional("diffusers.optimization", extra="dp")
        EMAModel = import_optional("diffusers.training_utils", extra="dp").EMAModel

        self.policy = policy
        self.grad_clip = options.grad_clip
        self.parameters = [p for p in policy.model.parameters() if p.requires_grad]
        self.optimizer = torch.optim.AdamW(
            self.parameters, lr=lr, betas=options.betas, weight_decay=options.weight_decay
        )
        self.schedule = optimization.get_cosine_schedule_with_warmup(
            self.optimizer, min(options.warmup_steps, total_steps), max(total_steps, 1)
        )
        self.ema = EMAModel(
            policy.model.parameters(),
            decay=options.ema_max_decay,
            min_decay=0.0,
            use_ema_warmup=True,
            inv_gamma=1.0,
            power=options.ema_power,
        )

    def step(
        self, obs_seq: torch.Tensor, action_seq: torch.Tensor, generator: torch.Generator
    ) -> float:
        """One gradient step on a batch of windows, then the EMA update; returns the loss.

        The loss is the diffusion loss plus the extractor's ``auxiliary_loss()`` where it has
        one.
        """
        loss = self.policy.compute_loss(obs_seq, action_seq, generator)
        extra = auxiliary_loss(self.policy.training_extractor)
        if extra is not None:
            loss = loss + extra
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        if self.grad_clip:
            torch.nn.utils.clip_grad_norm_(self.parameters, self.grad_clip)
        self.optimizer.step()
        self.schedule.step()
        self.ema.step(self.policy.model.parameters())
        return float(loss.detach())

    def copy_ema_to_policy(self) -> None:
        """Puts the EMA weights into the policy's acting copy."""
        self.policy.load_ema(self.ema.shadow_params)


def train_diffusion(
    config: TrainConfig, demos: DemoSet, out_dir: Path | str | None = None
) -> TrainedPolicy:
    """Trains ``config.method`` with the diffusion head on ``demos``.

    Args:
        config: How to train; ``head`` must be ``dp`` and ``head_kwargs`` holds
            :class:`~transmask_gym.policies.diffusion.DiffusionConfig` fields. ``epochs``,
            ``batch_size`` (windows per step), ``lr``, ``train_seed``, ``checkpoint_every``,
            ``tensorboard``, ``torch_threads`` and ``progress`` are used; ``loss``, ``net_arch``
            and ``activation`` belong to the MLP head.
        demos: The demonstrations.
        out_dir: If given, the run directory, written as training goes.

    Returns:
        The trained policy (acting with its EMA weights), its metadata and curve.

    Raises:
        ValueError: If the head is not ``dp`` or there are fewer windows than one batch.
    """
    if config.head != "dp":
        raise ValueError(f"train_diffusion trains the dp head, not {config.head!r}.")
    options: DiffusionConfig = get_head("dp").parse_options(config.head_kwargs)
    start = time.perf_counter()
    if config.torch_threads:
        torch.set_num_threads(config.torch_threads)
    torch.manual_seed(config.train_seed)
    generator = torch.Generator().manual_seed(config.train_seed)
    observation_space, action_space = demos.spaces()
    observations = demos.observations().astype(np.float32)
    actions = np.concatenate([np.asarray(t.acts, np.float32) for t in demos.trajectories])
    method = get_method(config.method)
    policy = build_policy(
        method,
        "dp",
        observation_space,
        action_space,
        _observation_statistics(options, observations),
        state_layout=demos.manifest["state_layout"],
        head_kwargs=config.head_kwargs,
        method_kwargs=config.method_kwargs,
    )
    if not isinstance(policy, DiffusionPolicy):  # pragma: no cover - the registry's contract
        raise TypeError(f"The dp head built a {type(policy).__name__}.")
    prepare_representation(method, policy, demos, config)
    policy.set_action_range(actions.min(axis=0), actions.max(axis=0))
    obs_index, act_index = window_indices(
        [len(t) for t in demos.trajectories],
        options.obs_horizon,
        options.pred_horizon,
        options.action_horizon,
    )
    if len(obs_index) < config.batch_size:
        raise ValueError(
            f"The demonstrations give {len(obs_index)} windows, fewer than one batch "
            f"(batch_size={config.batch_size}); collect more demos or lower batch_size."
        )
    obs_t, acts_t = torch.as_tensor(observations), torch.as_tensor(actions)
    obs_index_t, act_index_t = torch.as_tensor(obs_index), torch.as_tensor(act_index)
    batches = len(obs_index) // config.batch_size
    total_steps = config.epochs * batches

    optimizer = DiffusionOptimizer(policy, options, lr=config.lr, total_steps=total_steps)
    run_dir = Path(out_dir) if out_dir is not None else None
    writer = _tensorboard_writer(run_dir) if config.tensorboard else None
    curve: list[dict[str, float]] = []
    policy.set_training_mode(True)
    bars = bars_enabled(config.progress)
    with tqdm(total=config.epochs, desc="train dp", unit="epoch", disable=not bars) as bar:
        for epoch in range(1, config.epochs + 1):
            epoch_start = time.perf_counter()
            order = torch.randperm(len(obs_index), generator=generator)
            losses = []
            for batch in range(batches):
                rows = order[batch * config.batch_size : (batch + 1) * config.batch_size]
                losses.append(
                    optimizer.step(obs_t[obs_index_t[rows]], acts_t[act_index_t[rows]], generator)
                )
            mean = float(np.mean(losses))
            seconds = time.perf_counter() - epoch_start
            curve.append({"epoch": epoch, "loss": mean, "batches": batches, "seconds": seconds})
            bar.set_postfix(loss=f"{mean:.4f}")
            bar.update(1)
            if writer is not None:
                writer.add_scalar("dp/loss", mean, epoch)
                writer.add_scalar("dp/lr", optimizer.schedule.get_last_lr()[0], epoch)
            if run_dir is not None:
                atomic_write_text(run_dir / CURVE_FILE, curve_csv(curve))
                if config.checkpoint_every and epoch % config.checkpoint_every == 0:
                    optimizer.copy_ema_to_policy()
                    (run_dir / "checkpoints").mkdir(parents=True, exist_ok=True)
                    save_policy_checkpoint(policy, run_dir / "checkpoints" / f"epoch_{epoch:04d}")
    if writer is not None:
        writer.close()
    optimizer.copy_ema_to_policy()
    policy.set_training_mode(False)
    phase_done(
        config.progress,
        f"train {config.method}/dp: {len(curve)} epochs, final loss {curve[-1]['loss']:.4g}, "
        f"{time.perf_counter() - start:.1f} s",
    )
    trained = TrainedPolicy(
        policy=policy, metadata=training_metadata(config, demos, curve, start), curve=curve
    )
    if out_dir is not None:
        trained.save(out_dir)
    return trained
