"""The extractor protocol: what a method's features extractor may offer beyond ``forward``.

- :class:`MethodExtractor`: the optional methods, as a ``typing.Protocol`` (documentation and
  type checking; nothing needs to inherit from it).
- :func:`auxiliary_loss`: the extractor's term for the training loss, or ``None``.
- :func:`importance`: the extractor's per-element importance in ``[0, 1]``, or ``None``.
- :func:`training_extractor`: the extractor of a policy that training updates.

Every head's trainer honours it for every method: after each batch's imitation loss it adds
``auxiliary_loss()`` (a penalty on the weights, a KL term of the last forward pass, ...), so a
method's regulariser never needs a branch in a trainer. The read-out (AUROC against the layout,
the heat-map, the report's importance per group) asks :func:`importance`, so it works for any
method that ranks the state elements, not only TransMask.

Training mode is the extractor's ``self.training``: stochastic parts (gates, the VAE's sample)
draw noise only in training mode; evaluation (``policy.set_training_mode(False)``) is
deterministic.

Example:
    >>> import gymnasium as gym, numpy as np
    >>> from transmask_gym.masking import NormalizedFlattenExtractor, TransMask
    >>> space = gym.spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)
    >>> auxiliary_loss(NormalizedFlattenExtractor(space)) is None
    True
    >>> importance(TransMask(space)).shape
    (3,)
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np
import torch
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

__all__ = ["MethodExtractor", "auxiliary_loss", "importance", "training_extractor"]


@runtime_checkable
class MethodExtractor(Protocol):
    """The optional part of a method's extractor (an SB3 ``BaseFeaturesExtractor``).

    Both methods are optional; an extractor without them is trained by the imitation loss alone
    and has no importance read-out.
    """

    def auxiliary_loss(self) -> torch.Tensor | None:
        """A scalar added to each batch's imitation loss in training (``None``: nothing).

        Called right after the batch's forward pass, so a term of that pass (a KL divergence)
        may be returned; the extractor keeps it only in training mode.
        """

    def importance(self) -> np.ndarray:
        """One value per flattened state element in ``[0, 1]``: how much the method uses it."""


def auxiliary_loss(extractor: Any) -> torch.Tensor | None:
    """``extractor.auxiliary_loss()`` where it has one, else ``None``."""
    method = getattr(extractor, "auxiliary_loss", None)
    if not callable(method):
        return None
    loss: torch.Tensor | None = method()
    return loss


def importance(extractor: Any) -> np.ndarray | None:
    """``extractor.importance()`` as a float array where it has one, else ``None``."""
    method = getattr(extractor, "importance", None)
    if not callable(method):
        return None
    return np.asarray(method(), dtype=np.float64)


def training_extractor(policy: BasePolicy) -> BaseFeaturesExtractor:
    """The extractor that training updates (not the EMA copy that acts).

    ``policy.training_extractor`` where the head has one (the diffusion head: its trained
    network's), else ``policy.features_extractor``.

    Raises:
        TypeError: If the policy has neither.
    """
    extractor = getattr(policy, "training_extractor", None)
    if extractor is None:
        extractor = getattr(policy, "features_extractor", None)
    if not isinstance(extractor, BaseFeaturesExtractor):
        raise TypeError(
            f"{type(policy).__name__} has no features extractor (training_extractor or "
            "features_extractor); a head's policy must expose the method's extractor."
        )
    return extractor
