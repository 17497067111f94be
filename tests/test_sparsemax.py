"""The sort-free sparsemax against the entmax package's (values and gradients), and its uses."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch
from entmax import sparsemax as entmax_sparsemax

from transmask_gym import TransMask, TransMaskConfig
from transmask_gym.masking import sparse_product
from transmask_gym.masking.sparsemax import sparsemax, sparsemax_with_threshold


def _logits(kind: str, rows: int, n: int, generator: torch.Generator) -> torch.Tensor:
    if kind == "ties":  # quarter steps on a small range: many equal values, exact sums
        return torch.randint(-8, 9, (rows, n), generator=generator).float() / 4
    scale = {"near-uniform": 0.01, "spread": 0.3, "peaked": 30.0}[kind]
    return torch.randn(rows, n, generator=generator) * scale


@pytest.mark.parametrize("kind", ["near-uniform", "spread", "peaked", "ties"])
@pytest.mark.parametrize("n", [1, 2, 42, 1024])
def test_values_and_gradients_equal_the_entmax_package(kind, n):
    generator = torch.Generator().manual_seed(n)
    rows = 3 * n if n < 1024 else 64
    logits = _logits(kind, rows, n, generator).requires_grad_()
    upstream = torch.randn(rows, n, generator=generator)
    expected = entmax_sparsemax(logits, dim=-1)
    (expected_grad,) = torch.autograd.grad(expected, logits, upstream)
    actual = sparsemax(logits)
    (actual_grad,) = torch.autograd.grad(actual, logits, upstream)
    torch.testing.assert_close(actual, expected, atol=1e-6, rtol=0)
    torch.testing.assert_close(actual_grad, expected_grad, atol=1e-5, rtol=1e-5)
    assert torch.equal(actual > 0, expected > 0), "the supports differ"
    torch.testing.assert_close(actual.sum(dim=-1), torch.ones(rows))


def test_ties_at_the_threshold_are_left_out_and_shared_within_the_support():
    logits = torch.tensor([[1.0, 1.0, 0.0], [2.0, 1.0, 1.0], [0.0, 0.0, 0.0]])
    torch.testing.assert_close(
        sparsemax(logits),
        torch.tensor([[0.5, 0.5, 0.0], [1.0, 0.0, 0.0], [1 / 3, 1 / 3, 1 / 3]]),
    )


def test_a_start_changes_neither_values_nor_gradients_bit_for_bit():
    generator = torch.Generator().manual_seed(0)
    logits = (torch.randn(300, 100, generator=generator) * 0.3).requires_grad_()
    upstream = torch.randn(300, 100, generator=generator)
    cold, tau = sparsemax_with_threshold(logits)
    (cold_grad,) = torch.autograd.grad(cold, logits, upstream)
    starts = (tau, tau + 0.5, tau - 0.5, torch.randn(300, 1, generator=generator), None)
    for start in starts:
        warm, warm_tau = sparsemax_with_threshold(logits, start)
        (warm_grad,) = torch.autograd.grad(warm, logits, upstream)
        assert torch.equal(warm, cold) and torch.equal(warm_tau, tau)
        assert torch.equal(warm_grad, cold_grad)
    # The threshold is sparsemax's: probabilities = max(logits - tau, 0).
    torch.testing.assert_close(cold, (logits - tau).clamp_min(0.0))


def test_batched_leading_dimensions_and_double_precision():
    logits = torch.randn(4, 5, 6, dtype=torch.float64, requires_grad=True)
    assert torch.autograd.gradcheck(sparsemax, (logits,))
    torch.testing.assert_close(sparsemax(logits), entmax_sparsemax(logits, dim=-1))


def test_bad_input_gets_a_clear_error():
    with pytest.raises(ValueError, match="floating-point"):
        sparsemax(torch.ones(2, 3, dtype=torch.long))
    with pytest.raises(ValueError, match="at least one element"):
        sparsemax(torch.ones(2, 0))


def _sparsemax_extractor(n: int) -> TransMask:
    """The previous default, 3 sparsemax rows per element: the mask the sparse path is for."""
    torch.manual_seed(0)
    return TransMask(
        gym.spaces.Box(-np.inf, np.inf, (n,), np.float32), config=TransMaskConfig.sparsemax_3rows()
    )


def test_training_forward_equals_the_weights_matrix_times_the_standardized_state():
    extractor = _sparsemax_extractor(20)
    optimizer = torch.optim.Adam(extractor.parameters(), lr=0.05)
    states = torch.randn(64, 20) * 3 + 1
    for _ in range(30):  # long enough for the rows to settle partly (phased column scale)
        optimizer.zero_grad()
        extractor(states).pow(2).mean().backward()
        optimizer.step()
    extractor.standardizer.eval()
    z = extractor(states)
    expected = extractor.standardizer(states) @ extractor.weights().T
    torch.testing.assert_close(z, expected, atol=1e-5, rtol=1e-5)
    with torch.no_grad():  # the cached constant matrix (rollouts, evaluation)
        torch.testing.assert_close(extractor(states), z.detach(), atol=1e-5, rtol=1e-5)


def test_eval_mask_is_a_constant_until_the_parameters_change_or_train_is_called():
    extractor = _sparsemax_extractor(10)
    extractor.eval()
    with torch.no_grad():
        first = extractor.mask()
        assert extractor.mask() is first  # computed once
    extractor.train()
    with torch.no_grad():
        assert extractor.mask() is not first  # train() dropped it
        torch.testing.assert_close(extractor.mask(), first)
        cached = extractor.mask()
        extractor.mask_logits.weight.add_(0.1)
        assert extractor.mask() is not cached  # a parameter change dropped it


def _regression_losses(monkeypatch: pytest.MonkeyPatch, min_size: int) -> tuple[list[float], int]:
    """Behaviour cloning of a fixed linear expert with a sparsemax mask (n = 200, 40 steps)."""
    monkeypatch.setattr(sparse_product, "MIN_SIZE", min_size)
    n = 200
    extractor = _sparsemax_extractor(n)
    head = torch.nn.Sequential(
        torch.nn.Linear(extractor.features_dim, 64), torch.nn.ReLU(), torch.nn.Linear(64, 4)
    )
    model = torch.nn.Sequential(extractor, head)
    optimizer = torch.optim.Adam(model.parameters(), lr=3e-3)
    generator = torch.Generator().manual_seed(1)
    states = torch.randn(8, 32, n, generator=generator) * 2 + 1
    actions = torch.tanh(states[..., :4] - states[..., 4:8])  # the expert reads 8 elements
    losses, sparse_steps = [], 0
    for step in range(40):
        optimizer.zero_grad()
        loss = (model(states[step % 8]) - actions[step % 8]).pow(2).mean()
        loss.backward()
        optimizer.step()
        losses.append(float(loss.detach()))
        sparse_steps += extractor._support_cache is not None
    return losses, sparse_steps


def test_training_on_the_support_gives_the_dense_paths_loss_curve(monkeypatch):
    dense, dense_sparse_steps = _regression_losses(monkeypatch, min_size=10**12)
    sparse, sparse_steps = _regression_losses(monkeypatch, min_size=0)
    assert dense_sparse_steps == 0 and sparse_steps > 20, "the sparse path was not taken"
    np.testing.assert_allclose(sparse, dense, rtol=1e-4, atol=1e-6)
    assert sparse[-1] < 0.5 * sparse[0]  # it trains
