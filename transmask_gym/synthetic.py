"""A synthetic causal-confusion task: the expert uses ``k`` of ``n`` state elements.

- :class:`CausalConfusionTask`: training and shifted test data, with the ground-truth layout.
- :func:`make_causal_confusion_task`: builds one from a seed.

The irrelevant elements have a larger scale than the relevant ones, and some of them are
correlated with relevant elements in the training data, so a plain policy can latch onto them.
In the shifted test set the irrelevant elements move away from their training mean and the
correlation is broken: a policy that used them fails, one that ignored them does not.

Example:
    >>> task = make_causal_confusion_task(seed=0, n_train=100, n_test=50)
    >>> task.train_obs.shape, task.train_acts.shape, task.test_obs.shape
    ((100, 16), (100, 2), (50, 16))
    >>> int(task.layout.relevant_mask().sum())
    4
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from transmask_gym.layout import StateLayout

__all__ = ["CausalConfusionTask", "make_causal_confusion_task"]


@dataclass(frozen=True)
class CausalConfusionTask:
    """Data of one synthetic task.

    Attributes:
        train_obs: ``(n_train, n)`` float32 training states.
        train_acts: ``(n_train, action_dim)`` expert actions in ``[-1, 1]``.
        test_obs: ``(n_test, n)`` states with irrelevant elements shifted, correlation broken.
        test_acts: Expert actions for ``test_obs``.
        layout: Groups ``"relevant"`` (the first ``k`` elements) and ``"irrelevant"``.
        expert_weights: ``(action_dim, k)``: the expert is ``tanh(W s[:k])``.
    """

    train_obs: np.ndarray
    train_acts: np.ndarray
    test_obs: np.ndarray
    test_acts: np.ndarray
    layout: StateLayout
    expert_weights: np.ndarray

    def expert(self, observations: np.ndarray) -> np.ndarray:
        """The expert's actions for a batch of states."""
        return _expert_actions(self.expert_weights, observations)


def _expert_actions(weights: np.ndarray, observations: np.ndarray) -> np.ndarray:
    k = weights.shape[1]
    return np.tanh(observations[:, :k] @ weights.T).astype(np.float32)


def _states(
    rng: np.random.Generator,
    count: int,
    *,
    n_relevant: int,
    n_irrelevant: int,
    n_correlated: int,
    correlation: float,
    irrelevant_scale: float,
    shift: float,
) -> np.ndarray:
    relevant = rng.normal(size=(count, n_relevant))
    irrelevant = rng.normal(size=(count, n_irrelevant))
    if n_correlated:
        irrelevant[:, :n_correlated] = (
            correlation * relevant[:, :n_correlated]
            + np.sqrt(1.0 - correlation**2) * irrelevant[:, :n_correlated]
        )
    irrelevant = irrelevant_scale * irrelevant + shift
    return np.concatenate([relevant, irrelevant], axis=1).astype(np.float32)


def make_causal_confusion_task(
    seed: int,
    *,
    n_relevant: int = 4,
    n_irrelevant: int = 12,
    n_correlated: int = 4,
    correlation: float = 0.8,
    irrelevant_scale: float = 3.0,
    test_shift: float = 6.0,
    action_dim: int = 2,
    n_train: int = 4000,
    n_test: int = 2000,
) -> CausalConfusionTask:
    """Builds a causal-confusion task.

    Args:
        seed: Seeds the expert weights and all samples.
        n_relevant: ``k``, the elements the expert uses (placed first).
        n_irrelevant: Elements the expert ignores.
        n_correlated: Irrelevant elements correlated with a relevant one in training.
        correlation: Their correlation coefficient in training.
        irrelevant_scale: Standard deviation of the irrelevant elements (relevant ones have 1).
        test_shift: Mean of the irrelevant elements in the test set (0 in training).
        action_dim: Action dimensions.
        n_train: Training samples.
        n_test: Test samples.
    """
    if not 0 <= n_correlated <= min(n_relevant, n_irrelevant):
        raise ValueError(
            f"n_correlated must lie in 0..{min(n_relevant, n_irrelevant)}, got {n_correlated}."
        )
    if not -1.0 < correlation < 1.0:
        raise ValueError(f"correlation must lie strictly between -1 and 1, got {correlation}.")
    rng = np.random.default_rng(seed)
    weights = rng.normal(size=(action_dim, n_relevant)) / np.sqrt(n_relevant)
    train, test = (
        _states(
            rng,
            count,
            n_relevant=n_relevant,
            n_irrelevant=n_irrelevant,
            n_correlated=correlated,
            correlation=correlation,
            irrelevant_scale=irrelevant_scale,
            shift=shift,
        )
        for count, correlated, shift in ((n_train, n_correlated, 0.0), (n_test, 0, test_shift))
    )
    layout = StateLayout.from_sizes(
        [("relevant", n_relevant, True), ("irrelevant", n_irrelevant, False)]
    )
    return CausalConfusionTask(
        train_obs=train,
        train_acts=_expert_actions(weights, train),
        test_obs=test,
        test_acts=_expert_actions(weights, test),
        layout=layout,
        expert_weights=weights,
    )
