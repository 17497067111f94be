"""TensorBatches: imitation's own batch order, from tensors."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from imitation.algorithms.base import make_data_loader
from imitation.data import types

from transmask_gym.training.batches import TensorBatches


def _transitions(n: int) -> types.Transitions:
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(n, 3)).astype(np.float32)
    return types.Transitions(
        obs=obs,
        acts=rng.normal(size=(n, 2)).astype(np.float32),
        infos=np.array([{}] * n),
        next_obs=obs,
        dones=np.zeros(n, dtype=bool),
    )


def test_batches_follow_imitations_loader_order() -> None:
    transitions = _transitions(70)
    torch.manual_seed(3)
    loader = make_data_loader(transitions, 16)
    expected = [
        (torch.as_tensor(batch["obs"]), batch["acts"]) for _ in range(3) for batch in loader
    ]
    torch.manual_seed(3)
    batches = TensorBatches(transitions.obs, transitions.acts, 16)
    got = [(batch["obs"], batch["acts"]) for _ in range(3) for batch in batches]
    assert len(got) == len(expected) == 3 * (70 // 16)
    for (obs, acts), (want_obs, want_acts) in zip(got, expected, strict=True):
        assert torch.equal(obs, want_obs)
        assert torch.equal(acts, want_acts)


def test_every_epoch_is_a_new_permutation_without_repeats() -> None:
    obs = np.arange(12, dtype=np.float32).reshape(12, 1)
    torch.manual_seed(0)
    batches = TensorBatches(obs, obs, 4)
    first = torch.cat([batch["obs"] for batch in batches]).flatten()
    second = torch.cat([batch["obs"] for batch in batches]).flatten()
    assert sorted(first.tolist()) == sorted(second.tolist()) == list(range(12))
    assert not torch.equal(first, second)


def test_bad_sizes_are_refused() -> None:
    with pytest.raises(ValueError, match="rows"):
        TensorBatches(np.zeros((4, 1)), np.zeros((3, 1)), 2)
    with pytest.raises(ValueError, match="batch_size"):
        TensorBatches(np.zeros((4, 1)), np.zeros((4, 1)), 5)
