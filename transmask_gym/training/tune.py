"""A small validation search: the same budget for every method, on held-out ID demonstrations.

- :func:`split_demos`: the training demonstrations split by episode into fit and held-out sets.
- :func:`heldout_mse`: a policy's mean squared action error on held-out demonstrations (its
  deterministic, tanh-bounded action against the expert's, in the policy's action scale).
- :class:`TuneResult` / :func:`tune_hyperparameters`: scores each (lr, epochs) point of a grid
  on the held-out set after training on the fit set, and picks the lowest error. One run per
  learning rate serves all its epoch counts: it is scored as it passes each of them, which is
  the same policy a separate run of that many epochs ends with (constant learning rate, the
  same seed and batch order), at the cost of the longest run alone.
- :func:`check_validation_search`: refuses a method / head pair the search cannot score.

Only demonstrations from the training split (``id``) are ever used: the evaluation splits never
steer the choice. Every method gets the same grid, so the search costs each the same. Whether
the search applies is a capability (:func:`check_validation_search`): of the head (it must act
one step from one observation, as ``mlp`` does) and of the method.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from stable_baselines3.common.policies import BasePolicy

from transmask_gym.data.storage import DemoSet
from transmask_gym.training.bc_train import TrainConfig
from transmask_gym.training.methods import get_method
from transmask_gym.training.train import takes_epoch_hook, train_policy

__all__ = [
    "TuneResult",
    "check_validation_search",
    "heldout_mse",
    "search_axes",
    "split_demos",
    "tune_hyperparameters",
]


def check_validation_search(method: str, head: str) -> None:
    """Raises ``ValueError`` when the validation search cannot score ``method`` with ``head``.

    Example:
        >>> check_validation_search("transmask", "mlp")
        >>> check_validation_search("bc", "dp")  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        ValueError: The validation search (tune_lr / tune_epochs) scores single-step actions ...
    """
    spec = get_method(method)
    if not spec.validation_search:
        raise ValueError(
            f"The validation search (tune_lr / tune_epochs) does not apply to the {method} "
            "method; leave both empty for it."
        )
    if not takes_epoch_hook(spec, head):
        raise ValueError(
            "The validation search (tune_lr / tune_epochs) scores single-step actions from one "
            f"observation, which the {head} head does not act on; leave both empty for it."
        )


def search_axes(
    lrs: Sequence[float], epochs: Sequence[int], lr: float, n_epochs: int
) -> tuple[tuple[float, ...], tuple[int, ...]]:
    """The grid's learning rates and epoch counts; an empty axis holds the fixed value only.

    Example:
        >>> search_axes([1e-4, 1e-3], [], lr=3e-4, n_epochs=300)
        ((0.0001, 0.001), (300,))
    """
    return (
        tuple(float(v) for v in lrs) or (float(lr),),
        tuple(int(v) for v in epochs) or (int(n_epochs),),
    )


def split_demos(demos: DemoSet, holdout: float, seed: int) -> tuple[DemoSet, DemoSet]:
    """Splits ``demos`` by episode: ``(fit, held_out)``, at least one episode in each.

    Raises:
        ValueError: For a fraction outside (0, 1) or fewer than two episodes.
    """
    if not 0.0 < holdout < 1.0:
        raise ValueError(f"holdout must be a fraction in (0, 1), got {holdout}.")
    count = len(demos.trajectories)
    if count < 2:
        raise ValueError(f"A validation split needs at least 2 demonstrations, got {count}.")
    order = np.random.default_rng(seed).permutation(count)
    n_out = min(count - 1, max(1, round(holdout * count)))

    def subset(indices: np.ndarray) -> DemoSet:
        picked = sorted(int(i) for i in indices)
        return dataclasses.replace(
            demos,
            trajectories=[demos.trajectories[i] for i in picked],
            seeds=[demos.seeds[i] for i in picked] if demos.seeds else [],
            path=None,
        )

    return subset(order[n_out:]), subset(order[:n_out])


@torch.no_grad()
def heldout_mse(policy: BasePolicy, demos: DemoSet) -> float:
    """Mean squared error of the policy's deterministic action on ``demos`` (policy scale)."""
    observations = np.concatenate([t.obs[:-1] for t in demos.trajectories]).astype(np.float32)
    actions = np.concatenate([t.acts for t in demos.trajectories]).astype(np.float32)
    policy.set_training_mode(False)
    obs_tensor, _ = policy.obs_to_tensor(observations)
    predicted = policy._predict(obs_tensor, deterministic=True).cpu().numpy()
    target = policy.scale_action(actions)
    return float(np.mean((predicted - target) ** 2))


@dataclass(frozen=True)
class TuneResult:
    """The search and its choice.

    Attributes:
        lr: The chosen learning rate.
        epochs: The chosen number of epochs.
        points: One ``{"lr", "epochs", "heldout_mse", "final_loss"}`` per grid point.
        n_fit: Episodes trained on during the search.
        n_heldout: Episodes scored.
    """

    lr: float
    epochs: int
    points: tuple[dict[str, float], ...]
    n_fit: int
    n_heldout: int

    def to_dict(self) -> dict[str, Any]:
        """Plain data for results JSON."""
        return {**dataclasses.asdict(self), "points": [dict(p) for p in self.points]}


def tune_hyperparameters(
    config: TrainConfig,
    demos: DemoSet,
    lrs: Sequence[float],
    epochs: Sequence[int],
    holdout: float = 0.2,
) -> TuneResult:
    """Trains ``config`` once per lr on the fit part, scored at each epoch count; picks the best.

    Args:
        config: The training config; its ``lr`` and ``epochs`` are replaced per point.
        demos: The training demonstrations (split ``id``).
        lrs: Learning rates to try (``()``: keep ``config.lr``).
        epochs: Epoch counts to try (``()``: keep ``config.epochs``).
        holdout: Fraction of episodes held out.

    Returns:
        The choice and every point's score; ties go to the earlier point of the grid.
    """
    check_validation_search(config.method, config.head)
    fit, heldout = split_demos(demos, holdout, config.train_seed)
    lr_values, epoch_values = search_axes(lrs, epochs, config.lr, config.epochs)
    epoch_counts = sorted(set(epoch_values))
    scores: dict[tuple[float, int], dict[str, float]] = {}
    for lr in lr_values:
        run = dataclasses.replace(
            config, lr=lr, epochs=epoch_counts[-1], checkpoint_every=0, progress=False
        )

        def score(epoch: int, policy: BasePolicy, loss: float, lr: float = lr) -> None:
            if epoch in epoch_counts:
                scores[(lr, epoch)] = {
                    "lr": lr,
                    "epochs": epoch,
                    "heldout_mse": heldout_mse(policy, heldout),
                    "final_loss": float(loss),
                }

        train_policy(run, fit, epoch_hook=score)
    points = [scores[(lr, n)] for lr in lr_values for n in epoch_values]
    best = min(points, key=lambda p: p["heldout_mse"])
    return TuneResult(
        lr=float(best["lr"]),
        epochs=int(best["epochs"]),
        points=tuple(points),
        n_fit=len(fit.trajectories),
        n_heldout=len(heldout.trajectories),
    )
