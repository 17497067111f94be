"""The fused ``z = diag(r) M diag(c) s`` against autograd through the explicit matrix, and the
sparse path (support only) against the dense one."""

from __future__ import annotations

import pytest
import torch

from transmask_gym.masking.scaled_product import column_factors, row_factors, scaled_product
from transmask_gym.masking.sparse_product import find_support, sparse_scaled_product
from transmask_gym.masking.sparsemax import sparsemax, sparsemax_with_threshold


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


def _sparse_logits(
    kind: str, rows: int, n: int, generator: torch.Generator, dtype: torch.dtype
) -> torch.Tensor:
    if kind == "ties":  # quarter steps: many equal values, some exactly at a threshold
        return torch.randint(-8, 9, (rows, n), generator=generator).to(dtype) / 4
    scale = {"near-uniform": 0.01, "spread": 1.0, "peaked": 30.0}[kind]
    return torch.randn(rows, n, generator=generator, dtype=dtype) * scale


@pytest.mark.parametrize("kind", ["near-uniform", "spread", "peaked", "ties"])
@pytest.mark.parametrize("n", [1, 3, 42, 300])
@pytest.mark.parametrize(("row_scale", "exponent"), [(True, 0.37), (False, None), (True, None)])
@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
def test_the_sparse_path_equals_the_dense_path(kind, n, row_scale, exponent, dtype):
    generator = torch.Generator().manual_seed(n)
    rows = 3 * n
    logits = _sparse_logits(kind, rows, n, generator, dtype).requires_grad_()
    state = torch.randn(16, n, generator=generator, dtype=dtype).requires_grad_()
    upstream = torch.randn(16, rows, generator=generator, dtype=dtype)
    # float32: sums over ~100 support elements in another order; float64: the default.
    tolerance = {"atol": 1e-4, "rtol": 1e-4} if dtype == torch.float32 else {}
    mask, tau = sparsemax_with_threshold(logits)
    dense = scaled_product(state, mask, row_scale, exponent)
    dense_grads = torch.autograd.grad(dense, (state, logits), upstream)
    noise = torch.randn(rows, 1, generator=generator, dtype=dtype)
    starts = ((tau, 0.05), (tau + 0.02 * noise, 0.1), (tau - 2, 0.05), (tau + 0.5 * noise, 4.0))
    for start, slack in starts:
        support = find_support(logits, start, min_size=0, max_density=1.0, slack=slack)
        assert support is not None
        sparse = sparse_scaled_product(state, logits, support, row_scale, exponent)
        torch.testing.assert_close(sparse, dense, **tolerance)
        grads = torch.autograd.grad(sparse, (state, logits), upstream)
        # Both sum each row's support in another order: an element within rounding of the
        # threshold (a weight below 1e-6) may be in one support and not the other, and then
        # its row's logit gradients differ. Elsewhere the supports and gradients are equal.
        in_sparse = torch.zeros(rows * n, dtype=torch.bool)
        in_sparse[support.flat] = True
        differs = (in_sparse.view(rows, n) != (mask > 0)).detach()
        assert (mask.detach()[differs] < 1e-6).all()
        assert ((logits - tau).detach()[differs].abs() < 1e-6).all()
        same_rows = ~differs.any(dim=1)
        assert same_rows.float().mean() > 0.99 if kind == "near-uniform" else same_rows.all()
        if same_rows.all():
            torch.testing.assert_close(grads[0], dense_grads[0], **tolerance)
        torch.testing.assert_close(grads[1][same_rows], dense_grads[1][same_rows], **tolerance)
    if kind == "peaked":
        assert (support.sizes == 1).any(), "no row with one support element was tested"


def test_the_support_search_leaves_the_dense_path_what_it_should():
    generator = torch.Generator().manual_seed(0)
    logits = torch.randn(600, 200, generator=generator) * 3
    _, tau = sparsemax_with_threshold(logits)
    assert find_support(logits, None) is None  # no previous thresholds: the first step
    assert find_support(logits, tau, min_size=10**9) is None  # a small mask
    assert find_support(logits * 1e-3, tau * 1e-3, max_density=0.1) is None  # still dense rows
    # A threshold that fell by more than the slack: an element left out could be above it.
    assert find_support(logits, tau + 0.2, slack=0.05) is None
    assert find_support(logits, tau + 0.2, slack=0.3) is not None
    support = find_support(logits, tau)
    assert support is not None and support.nnz < 0.1 * logits.numel()
