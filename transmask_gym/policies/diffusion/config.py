"""Options of the diffusion head: horizons, network, noise schedules, EMA and optimiser.

- :class:`DiffusionConfig`: one typed dataclass that checks itself (``head_kwargs`` of ``dp``).
- :data:`PAPER_UNET`: Chi et al.'s low-dim U-Net size, to pass as ``head_kwargs``.
- :data:`OBS_NORMALIZATIONS`.

Defaults follow Chi et al.'s Diffusion Policy (low-dim U-Net config) except the network size,
which is small enough to train on a CPU: down dims ``(64, 128)`` and a 64-d step embedding
instead of ``(256, 512, 1024)`` and 256 (:data:`PAPER_UNET`), and 50 warm-up steps instead of
500 (CPU runs are a few thousand steps long). Inference uses DDIM with 10 steps.

Example:
    >>> config = DiffusionConfig()
    >>> config.obs_horizon, config.pred_horizon, config.action_horizon
    (2, 16, 8)
    >>> DiffusionConfig(pred_horizon=8, action_horizon=8)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: action_horizon=8 does not fit: at most pred_horizon - obs_horizon + 1 = 7 ...
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

__all__ = ["OBS_NORMALIZATIONS", "PAPER_UNET", "DiffusionConfig"]

OBS_NORMALIZATIONS = ("minmax", "zscore")
PAPER_UNET: dict[str, Any] = {"down_dims": (256, 512, 1024), "step_embed_dim": 256}


@dataclass
class DiffusionConfig:
    """How the diffusion head is shaped, trained and sampled.

    Attributes:
        obs_horizon: Observation steps the policy conditions on (``T_o``; DP: 2).
        pred_horizon: Actions denoised per plan (``T_p``; DP: 16).
        action_horizon: Planned actions executed before re-planning (``T_a``; DP: 8).
        down_dims: Channels of the U-Net levels; ``len - 1`` halvings of the horizon.
        kernel_size: Temporal convolution kernel (DP: 5).
        n_groups: GroupNorm groups (DP: 8); must divide every entry of ``down_dims``.
        step_embed_dim: Width of the diffusion-step embedding (DP: 256).
        train_steps: DDPM noise levels in training (DP: 100).
        inference_steps: DDIM steps per plan (default 10).
        beta_schedule: diffusers' beta schedule (DP: ``squaredcos_cap_v2``).
        clip_sample: Clip denoised samples to ``[-1, 1]`` (DP: true).
        obs_normalization: ``minmax`` (DP: per-dimension to ``[-1, 1]`` from the
            demonstrations) or ``zscore``; applied by the method's extractor, before any mask.
        ema_power: EMA warm-up power (DP: 0.75).
        ema_max_decay: EMA decay ceiling (DP: 0.9999).
        use_ema: Act (and read the mask out) with the EMA weights (DP: true).
        weight_decay: AdamW weight decay (DP: 1e-6).
        betas: AdamW betas (DP: (0.95, 0.999)).
        warmup_steps: Linear learning-rate warm-up before the cosine decay (DP: 500).
        grad_clip: Clip the gradient norm at this value (0: off; LeRobot: 10).
        trace_inference: Run the acting U-Net as a traced, frozen TorchScript graph when no
            gradient is needed (same numbers, ~40% less time per DDIM step on a CPU; re-traced
            when the weights change).
        noise_seed: Seed of the sampling noise (per episode it is mixed with the first
            observation, so a rollout depends only on its own episode).
    """

    obs_horizon: int = 2
    pred_horizon: int = 16
    action_horizon: int = 8
    down_dims: tuple[int, ...] = (64, 128)
    kernel_size: int = 5
    n_groups: int = 8
    step_embed_dim: int = 64
    train_steps: int = 100
    inference_steps: int = 10
    beta_schedule: str = "squaredcos_cap_v2"
    clip_sample: bool = True
    obs_normalization: str = "minmax"
    ema_power: float = 0.75
    ema_max_decay: float = 0.9999
    use_ema: bool = True
    weight_decay: float = 1e-6
    betas: tuple[float, float] = (0.95, 0.999)
    warmup_steps: int = 50
    grad_clip: float = 0.0
    trace_inference: bool = True
    noise_seed: int = 0

    def __post_init__(self) -> None:
        self.down_dims = tuple(int(d) for d in self.down_dims)
        self.betas = (float(self.betas[0]), float(self.betas[1]))
        for name in ("obs_horizon", "pred_horizon", "action_horizon", "train_steps"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)!r}.")
        if not 1 <= self.inference_steps <= self.train_steps:
            raise ValueError(
                f"inference_steps must lie in 1..train_steps={self.train_steps}, got "
                f"{self.inference_steps}."
            )
        most = self.pred_horizon - self.obs_horizon + 1
        if self.action_horizon > most:
            raise ValueError(
                f"action_horizon={self.action_horizon} does not fit: at most pred_horizon - "
                f"obs_horizon + 1 = {most} planned actions start at the current step; lower "
                "action_horizon or raise pred_horizon."
            )
        if not self.down_dims or min(self.down_dims) < 1:
            raise ValueError(f"down_dims must be positive channel counts, got {self.down_dims}.")
        factor = 2 ** (len(self.down_dims) - 1)
        if self.pred_horizon % factor:
            raise ValueError(
                f"pred_horizon={self.pred_horizon} must be a multiple of {factor}: the U-Net with "
                f"{len(self.down_dims)} levels halves the horizon {len(self.down_dims) - 1} "
                "times. Change pred_horizon or the number of down_dims."
            )
        bad = [d for d in self.down_dims if d % self.n_groups]
        if self.n_groups < 1 or bad:
            raise ValueError(
                f"n_groups={self.n_groups} must divide every entry of down_dims; {bad} do not."
            )
        if self.kernel_size < 1 or self.kernel_size % 2 == 0:
            raise ValueError(f"kernel_size must be odd and >= 1, got {self.kernel_size}.")
        if self.step_embed_dim < 2 or self.step_embed_dim % 2:
            raise ValueError(f"step_embed_dim must be even and >= 2, got {self.step_embed_dim}.")
        if self.obs_normalization not in OBS_NORMALIZATIONS:
            raise ValueError(
                f"Unknown obs_normalization {self.obs_normalization!r}; choose one of "
                f"{list(OBS_NORMALIZATIONS)}."
            )
        if not 0.0 <= self.ema_max_decay < 1.0 or self.ema_power <= 0:
            raise ValueError(
                f"ema_max_decay must lie in [0, 1) and ema_power be positive, got "
                f"{self.ema_max_decay} and {self.ema_power}."
            )
        if self.warmup_steps < 0 or self.grad_clip < 0 or self.weight_decay < 0:
            raise ValueError("warmup_steps, grad_clip and weight_decay must be >= 0.")
