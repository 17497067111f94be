"""Imitation losses that plug into imitation's ``bc.BC`` as its ``loss_calculator``.

- :class:`MSELossCalculator`: the paper's loss, ``mean over the batch of 1/2 ||pi(s) - a||^2``
  on the policy's deterministic action.
- :func:`nll_loss_calculator`: imitation's own Gaussian negative log-likelihood loss.
- :data:`LOSSES` / :func:`make_loss_calculator`: the two by name.

Use: ``bc.BC(..., policy=policy)`` then ``trainer.loss_calculator = MSELossCalculator()``.

Under MSE the policy's log-std receives no gradient and stays at its initial value: evaluate
with deterministic actions (the paper's MLP head is deterministic).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import torch
from imitation.algorithms import bc
from imitation.data import types
from imitation.util import util
from stable_baselines3.common import policies

__all__ = ["LOSSES", "MSELossCalculator", "make_loss_calculator", "nll_loss_calculator"]


@dataclass(frozen=True)
class MSELossCalculator:
    """Half squared error between the policy's deterministic action and the expert's.

    Attributes:
        l2_weight: Weight of an L2 penalty on all policy parameters (the paper uses none).
        diagnostics: Also compute the metrics imitation logs (``neglogp``, ``prob_true_act``,
            ``l2_norm``); when off they are NaN, which saves a log-density and a parameter norm
            per batch where nothing reads them (``train_bc``'s logger writes nowhere).
    """

    l2_weight: float = 0.0
    diagnostics: bool = True

    def __post_init__(self) -> None:
        if self.l2_weight < 0:
            raise ValueError(f"l2_weight must be >= 0, got {self.l2_weight}.")

    def __call__(
        self,
        policy: policies.ActorCriticPolicy,
        obs: Any,
        acts: torch.Tensor | Any,
    ) -> bc.BCTrainingMetrics:
        """Computes the loss and imitation's metrics for one batch."""
        tensor_obs = types.map_maybe_dict(util.safe_to_tensor, types.maybe_unwrap_dictobs(obs))
        actions = util.safe_to_tensor(acts).to(policy.device)
        distribution = policy.get_distribution(tensor_obs)
        predicted = distribution.mode()
        squared_error = 0.5 * torch.sum((predicted - actions.reshape(predicted.shape)) ** 2, dim=-1)
        mse = squared_error.mean()
        zero = torch.zeros((), device=mse.device)
        l2_loss = zero
        if self.l2_weight > 0:
            squares = torch.stack([torch.sum(torch.square(w)) for w in policy.parameters()])
            l2_loss = self.l2_weight * squares.sum() / 2
        nan = torch.full((), float("nan"), device=mse.device)
        neglogp, prob_true_act, l2_norm = nan, nan, nan
        if self.diagnostics:
            with torch.no_grad():
                # One fused norm over every parameter (logged only; training never reads it).
                l2_norm = torch.nn.utils.get_total_norm(list(policy.parameters())) ** 2 / 2
                log_prob = distribution.log_prob(actions.reshape(predicted.shape))
                neglogp, prob_true_act = -log_prob.mean(), torch.exp(log_prob).mean()
        return bc.BCTrainingMetrics(
            neglogp=neglogp,
            entropy=None,
            ent_loss=zero,
            prob_true_act=prob_true_act,
            l2_norm=l2_norm,
            l2_loss=torch.as_tensor(l2_loss),
            loss=mse + l2_loss,
        )


def nll_loss_calculator(
    ent_weight: float = 1e-3, l2_weight: float = 0.0
) -> bc.BehaviorCloningLossCalculator:
    """The default loss of imitation's BC: negative log-likelihood with an entropy bonus."""
    return bc.BehaviorCloningLossCalculator(ent_weight=ent_weight, l2_weight=l2_weight)


LOSSES: dict[str, Callable[[], Any]] = {"mse": MSELossCalculator, "nll": nll_loss_calculator}


def make_loss_calculator(name: str, diagnostics: bool = True) -> Any:
    """The loss calculator called ``name`` (``"mse"`` or ``"nll"``).

    Args:
        name: ``"mse"`` or ``"nll"``.
        diagnostics: ``mse`` only: whether to compute imitation's logged metrics too (see
            :class:`MSELossCalculator`); ``nll``'s metrics are its loss terms, always computed.
    """
    if name not in LOSSES:
        raise ValueError(f"Unknown loss {name!r}; choose one of {sorted(LOSSES)}.")
    if name == "mse":
        return MSELossCalculator(diagnostics=diagnostics)
    return LOSSES[name]()
