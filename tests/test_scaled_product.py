"""The fused ``z = diag(r) M diag(c) s`` against autograd through the explicit matrix."""

from __future__ import annotations

import pytest
import torch

from transmask_gym.masking.scaled_product import column_factors, row_factors, scaled_product
from transmask_gym.masking.sparsemax import sparsemax


def _explicit(state, mask, row_scale, exponent):
    weights = mask * row_factors(mask).unsqueeze(1) if row_scale else mask
    return state @ (weights if exponent is None else weights * column_factors(mask, exponent)).T


@pytest.mark.parametrize("row_scale", [True, False])
@pytest.mark.parametrize("exponent", [None, 0.5, "tensor"])
def test_values_and_gradients_equal_autograd_through_the_matrix(row_scale, exponent):
    generator = torch.Generator().manual_seed(0)
    # Sparse rows over 7 columns, 21 rows: some columns above one row's weight, some below.
    logits = torch.randn(21, 7, generator=generator, dtype=torch.float64) * 2
    logits[:, 0] -= 3.0  # a faint column
    mask = sparsemax(logits).requires_grad_()
    state = torch.randn(5, 7, generator=generator, dtype=torch.float64).requires_grad_()
    upstream = torch.randn(5, 21, generator=generator, dtype=torch.float64)
    power = torch.tensor(0.3, dtype=torch.float64) if exponent == "tensor" else exponent
    assert (mask.sum(dim=0) > 1).any() and (mask.sum(dim=0) < 1).any()
    fused = scaled_product(state, mask, row_scale, power)
    expected = _explicit(state, mask, row_scale, power)
    torch.testing.assert_close(fused, expected)
    grads = torch.autograd.grad(fused, (state, mask), upstream)
    expected_grads = torch.autograd.grad(expected, (state, mask), upstream)
    for actual, wanted in zip(grads, expected_grads, strict=True):
        torch.testing.assert_close(actual, wanted)
    assert torch.autograd.gradcheck(
        lambda s, m: scaled_product(s, m, row_scale, power), (state, mask)
    )


def test_a_state_without_gradient_gets_none_and_the_mask_still_trains():
    mask = torch.full((4, 2), 0.5, requires_grad=True)
    z = scaled_product(torch.ones(3, 2), mask, True, 0.5)
    (grad,) = torch.autograd.grad(z.sum(), mask)
    assert torch.isfinite(grad).all()
