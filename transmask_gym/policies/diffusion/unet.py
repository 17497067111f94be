"""The denoising network: a 1-D temporal U-Net over action sequences with FiLM conditioning.

- :class:`ConditionalUnet1D`: predicts the noise in a ``(batch, horizon, action_dim)`` sequence
  from the diffusion step and a global condition (the flattened observation features).
- :class:`SinusoidalStepEmbedding`: the sinusoidal embedding of the diffusion step.
- :class:`ConditionalResidualBlock1D`: two conv blocks, FiLM (per-channel scale and bias from the
  condition) after the first.

The shape follows Chi et al.'s Diffusion Policy: the step embedding (sinusoidal -> Linear ->
Mish -> Linear) is concatenated with the global condition and fed to every residual block;
each level has two residual blocks and a stride-2 down-sampling (none at the last level), a
middle of two blocks, and a mirrored up path with skip connections. Only the action sequence is
denoised; observations enter as the condition.

Example:
    >>> import torch
    >>> net = ConditionalUnet1D(action_dim=3, cond_dim=10, down_dims=(16, 32), n_groups=8)
    >>> net(torch.zeros(4, 16, 3), torch.tensor([0, 1, 2, 3]), torch.zeros(4, 10)).shape
    torch.Size([4, 16, 3])
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from typing import cast

import torch
from torch import nn

__all__ = ["ConditionalResidualBlock1D", "ConditionalUnet1D", "SinusoidalStepEmbedding"]


class SinusoidalStepEmbedding(nn.Module):
    """``[sin(t w_i), cos(t w_i)]`` with geometric frequencies ``w_i`` (``dim`` even)."""

    def __init__(self, dim: int) -> None:
        super().__init__()
        half = dim // 2
        frequencies = torch.exp(-math.log(10000.0) * torch.arange(half) / max(half - 1, 1))
        self.frequencies: torch.Tensor
        self.register_buffer("frequencies", frequencies, persistent=False)

    def forward(self, steps: torch.Tensor) -> torch.Tensor:
        """``(batch,)`` steps to ``(batch, dim)`` embeddings."""
        angles = steps.float()[:, None] * self.frequencies[None, :]
        return torch.cat([angles.sin(), angles.cos()], dim=-1)


def _conv_block(channels_in: int, channels_out: int, kernel_size: int, n_groups: int) -> nn.Module:
    return nn.Sequential(
        nn.Conv1d(channels_in, channels_out, kernel_size, padding=kernel_size // 2),
        nn.GroupNorm(n_groups, channels_out),
        nn.Mish(),
    )


class ConditionalResidualBlock1D(nn.Module):
    """Conv block, FiLM ``scale * x + bias`` from the condition, conv block, residual."""

    def __init__(
        self, channels_in: int, channels_out: int, cond_dim: int, kernel_size: int, n_groups: int
    ) -> None:
        super().__init__()
        self.first = _conv_block(channels_in, channels_out, kernel_size, n_groups)
        self.second = _conv_block(channels_out, channels_out, kernel_size, n_groups)
        self.film = nn.Sequential(nn.Mish(), nn.Linear(cond_dim, 2 * channels_out))
        self.residual = (
            nn.Conv1d(channels_in, channels_out, 1)
            if channels_in != channels_out
            else nn.Identity()
        )
        self.channels_out = channels_out

    def forward(self, x: torch.Tensor, cond: torch.Tensor) -> torch.Tensor:
        """``x``: ``(batch, channels_in, horizon)``; ``cond``: ``(batch, cond_dim)``."""
        scale, bias = self.film(cond).unsqueeze(-1).chunk(2, dim=1)
        out = self.second(scale * self.first(x) + bias)
        return out + self.residual(x)


class _Level(nn.Module):
    """Two residual blocks, then a re-sampling (stride-2 conv, transposed conv or identity)."""

    def __init__(
        self,
        first: ConditionalResidualBlock1D,
        second: ConditionalResidualBlock1D,
        resample: nn.Module,
    ) -> None:
        super().__init__()
        self.first, self.second, self.resample = first, second, resample

    def blocks(self, x: torch.Tensor, cond: torch.Tensor) -> torch.Tensor:
        return self.second(self.first(x, cond), cond)


class ConditionalUnet1D(nn.Module):
    """Noise predictor ``eps(a_k, k, c)`` for action sequences.

    Args:
        action_dim: Action dimensions (the input and output channels).
        cond_dim: Size of the global condition (``obs_horizon * features_dim``).
        down_dims: Channels per level (DP: 256, 512, 1024); the horizon must be divisible by
            ``2 ** (len(down_dims) - 1)``.
        kernel_size: Temporal kernel (odd).
        n_groups: GroupNorm groups; divides every entry of ``down_dims``.
        step_embed_dim: Width of the diffusion-step embedding (even).
    """

    def __init__(
        self,
        action_dim: int,
        cond_dim: int,
        down_dims: Sequence[int] = (64, 128),
        kernel_size: int = 5,
        n_groups: int = 8,
        step_embed_dim: int = 64,
    ) -> None:
        super().__init__()
        dims = [int(action_dim), *(int(d) for d in down_dims)]
        self.step_embedding = nn.Sequential(
            SinusoidalStepEmbedding(step_embed_dim),
            nn.Linear(step_embed_dim, 4 * step_embed_dim),
            nn.Mish(),
            nn.Linear(4 * step_embed_dim, step_embed_dim),
        )
        full_cond = step_embed_dim + int(cond_dim)

        def block(channels_in: int, channels_out: int) -> ConditionalResidualBlock1D:
            return ConditionalResidualBlock1D(
                channels_in, channels_out, full_cond, kernel_size, n_groups
            )

        levels = list(itertools.pairwise(dims))
        self.down = nn.ModuleList()
        for index, (channels_in, channels_out) in enumerate(levels):
            downsample: nn.Module = nn.Identity()
            if index < len(levels) - 1:
                downsample = nn.Conv1d(channels_out, channels_out, 3, 2, 1)
            self.down.append(
                _Level(
                    block(channels_in, channels_out), block(channels_out, channels_out), downsample
                )
            )
        self.middle = nn.ModuleList([block(dims[-1], dims[-1]), block(dims[-1], dims[-1])])
        self.up = nn.ModuleList()
        for channels_in, channels_out in reversed(levels[1:]):
            # Each up level undoes one down-sampling (the down path's last level has none).
            self.up.append(
                _Level(
                    block(2 * channels_out, channels_in),
                    block(channels_in, channels_in),
                    nn.ConvTranspose1d(channels_in, channels_in, 4, 2, 1),
                )
            )
        self.final = nn.Sequential(
            _conv_block(dims[1], dims[1], kernel_size, n_groups), nn.Conv1d(dims[1], dims[0], 1)
        )
        self.downsampling = 2 ** (len(levels) - 1)

    def forward(
        self, sample: torch.Tensor, steps: torch.Tensor, global_cond: torch.Tensor
    ) -> torch.Tensor:
        """Predicted noise, shape of ``sample``.

        Args:
            sample: ``(batch, horizon, action_dim)`` noisy actions.
            steps: ``(batch,)`` or scalar diffusion steps.
            global_cond: ``(batch, cond_dim)``.

        Raises:
            ValueError: If the horizon is not divisible by the U-Net's down-sampling.
        """
        if sample.shape[1] % self.downsampling:
            raise ValueError(
                f"The horizon {sample.shape[1]} is not a multiple of {self.downsampling}, which "
                "this U-Net's down-sampling needs."
            )
        steps = torch.as_tensor(steps, device=sample.device).reshape(-1).expand(sample.shape[0])
        cond = torch.cat([self.step_embedding(steps), global_cond], dim=-1)
        x = sample.transpose(1, 2)
        skips = []
        for level in cast(list[_Level], list(self.down)):
            x = level.blocks(x, cond)
            skips.append(x)
            x = level.resample(x)
        for middle in self.middle:
            x = middle(x, cond)
        for level in cast(list[_Level], list(self.up)):
            x = level.resample(level.blocks(torch.cat([x, skips.pop()], dim=1), cond))
        return self.final(x).transpose(1, 2)
