"""Input standardisation in front of the mask, and the check for non-finite observations.

- :data:`STANDARDIZE_MODES`: ``"running"``, ``"fixed"``, ``"none"``.
- :class:`Standardizer`: ``(s - mean) / std`` (optionally clipped), fixed or running statistics.
- :func:`fit_standardization`: the plain-data statistics of a batch of observations.
- :class:`NonFiniteObservationError`: raised for NaN / inf observations.

Why: on unnormalised states a softmax mask collapses (every row of ``M`` picks the element of
largest scale, so ``z`` carries one feature). With z-scored states the column gradients compare
elements on equal terms. See ``DESIGN.md`` section 1.

Example:
    >>> import numpy as np
    >>> stats = fit_standardization(np.array([[0.0, 10.0], [2.0, 30.0]]))
    >>> stats["input_mean"], stats["input_std"]
    ((1.0, 20.0), (1.0, 10.0))
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch
from torch import nn

__all__ = [
    "NONFINITE_POLICIES",
    "STANDARDIZE_MODES",
    "NonFiniteObservationError",
    "Standardizer",
    "fit_standardization",
]

STANDARDIZE_MODES = ("running", "fixed", "none")
NONFINITE_POLICIES = ("raise", "zero")


class NonFiniteObservationError(ValueError):
    """An observation contained NaN or inf."""


def fit_standardization(
    observations: np.ndarray | Sequence[Sequence[float]], min_std: float = 1e-2
) -> dict[str, tuple[float, ...]]:
    """Mean and standard deviation per element, as plain data for an extractor's kwargs.

    Args:
        observations: Array of shape ``(samples, n)`` (more dimensions are flattened).
        min_std: Floor for the standard deviation, so constant elements are not blown up.

    Returns:
        ``{"input_mean": (...), "input_std": (...)}``, ready to merge into
        ``features_extractor_kwargs``.
    """
    array = np.asarray(observations, dtype=np.float64)
    if array.ndim < 2 or array.shape[0] == 0:
        raise ValueError(
            f"fit_standardization needs a (samples, n) array with samples >= 1, got {array.shape}."
        )
    array = array.reshape(array.shape[0], -1)
    if not np.all(np.isfinite(array)):
        raise NonFiniteObservationError(
            "fit_standardization got NaN or inf in the observations; drop those samples first."
        )
    std = np.maximum(array.std(axis=0), min_std)
    return {
        "input_mean": tuple(float(v) for v in array.mean(axis=0)),
        "input_std": tuple(float(v) for v in std),
    }


class Standardizer(nn.Module):
    """Z-scores flat observations with fixed or running statistics.

    In ``"running"`` mode the statistics are updated from every batch seen in training mode
    (Chan's parallel update, like SB3's ``VecNormalize``) and frozen in eval mode. In ``"fixed"``
    mode they come from the constructor (e.g. :func:`fit_standardization` over the
    demonstrations). The statistics are buffers, so they are saved with the policy.

    Args:
        size: Number of elements.
        mode: One of :data:`STANDARDIZE_MODES`.
        mean: Fixed means (``"fixed"`` mode, or the running start).
        std: Fixed standard deviations.
        clip: If given, standardised values are clipped to ``[-clip, clip]`` (default: no clip).
        min_std: Floor of the running standard deviation.
        nonfinite: ``"raise"`` (a :class:`NonFiniteObservationError` naming the elements) or
            ``"zero"`` (non-finite entries are replaced by the mean, i.e. 0 after
            standardisation, and never folded into the running statistics).
    """

    mean: torch.Tensor
    var: torch.Tensor
    count: torch.Tensor

    def __init__(
        self,
        size: int,
        mode: str = "running",
        mean: Sequence[float] | None = None,
        std: Sequence[float] | None = None,
        clip: float | None = None,
        min_std: float = 1e-2,
        nonfinite: str = "raise",
    ) -> None:
        super().__init__()
        if mode not in STANDARDIZE_MODES:
            raise ValueError(
                f"Unknown standardize mode {mode!r}; choose one of {STANDARDIZE_MODES}."
            )
        if nonfinite not in NONFINITE_POLICIES:
            raise ValueError(
                f"Unknown nonfinite policy {nonfinite!r}; choose one of {NONFINITE_POLICIES}."
            )
        if mode == "fixed" and (mean is None or std is None):
            raise ValueError(
                "standardize='fixed' needs input_mean and input_std; compute them with "
                "transmask_gym.masking.fit_standardization(observations)."
            )
        for label, values in (("input_mean", mean), ("input_std", std)):
            if values is not None and len(values) != size:
                raise ValueError(
                    f"{label} has {len(values)} values but the observation has {size} elements."
                )
        if std is not None and min(std) <= 0:
            raise ValueError("input_std must be positive in every element.")
        self.mode = mode
        self.clip = None if clip is None else float(clip)
        self.min_std = float(min_std)
        self.nonfinite = nonfinite
        mean_tensor = torch.zeros(size) if mean is None else torch.tensor(mean, dtype=torch.float32)
        var_tensor = (
            torch.ones(size) if std is None else torch.tensor(std, dtype=torch.float32) ** 2
        )
        self.register_buffer("mean", mean_tensor)
        self.register_buffer("var", var_tensor)
        self.register_buffer("count", torch.tensor(0.0 if mean is None else 1.0))
        self._cache_key: tuple[int, ...] | None = None
        self._cache: tuple[torch.Tensor, torch.Tensor] = (self.var, self.mean)

    @property
    def updates_statistics(self) -> bool:
        """Whether the next forward pass changes the statistics (running mode, training)."""
        return self.mode == "running" and self.training

    def check_finite(self, observations: torch.Tensor) -> torch.Tensor | None:
        """``None`` when every entry is finite, else the finite-entry mask (or raises)."""
        # Fast path: one reduction. A finite sum means every entry is finite (a sum that
        # overflows to inf only sends a finite batch down the exact check below).
        if bool(torch.isfinite(observations.sum())):
            return None
        finite = torch.isfinite(observations)
        if bool(finite.all()):
            return None
        if self.nonfinite == "raise":
            bad = torch.nonzero(~finite.all(dim=0)).flatten().tolist()
            raise NonFiniteObservationError(
                f"Observation elements {bad[:10]} contain NaN or inf. Fix the environment, or "
                "pass nonfinite='zero' to replace them by the running mean."
            )
        return finite

    @torch.no_grad()
    def _update(self, observations: torch.Tensor) -> None:
        """Chan's parallel update of mean and variance, in place (a handful of kernels)."""
        batch_count = float(observations.shape[0])
        if batch_count == 0:
            return
        count = float(self.count)
        total = count + batch_count
        # Two plain reductions: torch.var_mean over dim 0 is several times slower on the CPU.
        batch_mean = observations.mean(dim=0)
        batch_var = (observations - batch_mean).square_().mean(dim=0)
        delta = batch_mean - self.mean
        self.mean.add_(delta, alpha=batch_count / total)
        self.var.mul_(count / total).add_(batch_var, alpha=batch_count / total)
        self.var.addcmul_(delta, delta, value=count * batch_count / total**2)
        self.count.fill_(total)

    def statistics_key(self) -> tuple[int, ...]:
        """Changes whenever the statistics change (an update, a load, a device move)."""
        return (self.mean.data_ptr(), self.mean._version, self.var.data_ptr(), self.var._version)

    def scale_and_shift(self) -> tuple[torch.Tensor, torch.Tensor]:
        """``1 / std`` and ``-mean / std`` (``1`` and ``0`` in ``"none"`` mode), cached."""
        key = self.statistics_key()
        if self._cache_key != key:
            if self.mode == "none":
                self._cache = (torch.ones_like(self.var), torch.zeros_like(self.mean))
            else:
                inverse_std = self.var.clamp_min(self.min_std**2).rsqrt()
                self._cache = (inverse_std, -self.mean * inverse_std)
            self._cache_key = key
        return self._cache

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        """Standardises a ``(batch, n)`` tensor."""
        finite = self.check_finite(observations)
        if finite is not None:
            rows = finite.all(dim=1)
            observations = torch.where(finite, observations, self.mean.expand_as(observations))
        if self.mode == "none":
            return observations
        if self.updates_statistics:
            self._update(observations if finite is None else observations[rows])
        inverse_std, shift = self.scale_and_shift()
        standardized = torch.addcmul(shift, observations, inverse_std)
        return standardized if self.clip is None else standardized.clamp_(-self.clip, self.clip)
