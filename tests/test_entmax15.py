"""The sort-free 1.5-entmax against the entmax package's (values and gradients)."""

from __future__ import annotations

import pytest
import torch
from entmax import entmax15 as sorted_entmax15

from transmask_gym.masking.entmax15 import entmax15
from transmask_gym.masking.normalizers import SORT_FREE_ENTMAX15_FROM, row_normalize


def _logits(kind: str, rows: int, n: int, generator: torch.Generator) -> torch.Tensor:
    if kind == "ties":  # quarter steps on a small range: many equal values
        return torch.randint(-8, 9, (rows, n), generator=generator).float() / 4
    scale = {"near-uniform": 0.01, "spread": 1.0, "peaked": 30.0}[kind]
    return torch.randn(rows, n, generator=generator) * scale


@pytest.mark.parametrize("kind", ["near-uniform", "spread", "peaked", "ties"])
@pytest.mark.parametrize("n", [1, 2, 42, 300])
def test_values_and_gradients_equal_the_entmax_package(kind, n):
    generator = torch.Generator().manual_seed(n)
    rows = n if n > 1 else 4
    logits = _logits(kind, rows, n, generator).requires_grad_()
    upstream = torch.randn(rows, n, generator=generator)
    expected = sorted_entmax15(logits, dim=-1)
    (expected_grad,) = torch.autograd.grad(expected, logits, upstream)
    actual = entmax15(logits)
    (actual_grad,) = torch.autograd.grad(actual, logits, upstream)
    torch.testing.assert_close(actual, expected, atol=1e-6, rtol=1e-5)
    torch.testing.assert_close(actual_grad, expected_grad, atol=1e-5, rtol=1e-5)
    # An element tied with the threshold may round to a weight of 1e-16 in one and 0 in the
    # other; every other element is in both supports or in neither.
    differs = (actual > 0) != (expected > 0)
    assert (torch.maximum(actual, expected)[differs] < 1e-12).all(), "the supports differ"
    torch.testing.assert_close(actual.sum(dim=-1), torch.ones(rows))
    if kind == "peaked":
        assert ((actual > 0).sum(dim=-1) == 1).any(), "no row with one support element"


def test_the_row_normaliser_uses_it_on_long_rows():
    logits = torch.randn(5, SORT_FREE_ENTMAX15_FROM, dtype=torch.float64, requires_grad=True)
    torch.testing.assert_close(row_normalize(logits, "entmax15"), entmax15(logits))
    assert torch.autograd.gradcheck(entmax15, (logits,))


def test_bad_input_gets_a_clear_error():
    with pytest.raises(ValueError, match="floating-point"):
        entmax15(torch.ones(2, 3, dtype=torch.long))
    with pytest.raises(ValueError, match="at least one element"):
        entmax15(torch.ones(2, 0))
