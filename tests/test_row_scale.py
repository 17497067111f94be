"""TransMask's row scaling: z keeps the scale of the standardised state under a dense mask."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch

from transmask_gym.masking import TransMask


def _extractor(row_scale: str, n: int = 6) -> TransMask:
    space = gym.spaces.Box(-10.0, 10.0, shape=(n,), dtype=np.float32)
    torch.manual_seed(0)
    return TransMask(
        space,
        row_scale=row_scale,
        column_scale="none",  # the row scale alone; column_scale has its own test below
        standardize="fixed",
        input_mean=[0.5] * n,
        input_std=[2.0] * n,
    )


def test_l2_rows_keep_unit_variance_where_the_plain_mask_shrinks_it() -> None:
    torch.manual_seed(1)
    states = 0.5 + 2.0 * torch.randn(4096, 6)  # standardised: independent, unit variance
    plain, scaled = _extractor("none"), _extractor("l2")
    with torch.no_grad():
        z_plain, z_scaled = plain(states), scaled(states)
    # Near-uniform softmax rows average 6 elements: variance about 1/6.
    assert z_plain.var(dim=0).max() < 0.3
    np.testing.assert_allclose(z_scaled.var(dim=0).numpy(), 1.0, atol=0.1)
    np.testing.assert_allclose(scaled.mask().sum(dim=1).detach().numpy(), 1.0, atol=1e-6)


def test_fused_rollout_path_matches_the_training_path() -> None:
    extractor = _extractor("l2")
    states = torch.randn(5, 6)
    with torch.no_grad():
        fused = extractor(states)
    train = extractor(states)  # autograd on: the unfused path
    torch.testing.assert_close(fused, train.detach(), rtol=1e-5, atol=1e-5)
    train.sum().backward()
    assert all(p.grad is not None for p in extractor.mask_logits.parameters())


def test_one_hot_rows_are_unchanged_and_bad_names_are_refused() -> None:
    extractor = _extractor("l2", n=3)
    with torch.no_grad():
        one_hot = torch.eye(3)[[2, 0, 0]]
        assert torch.equal(extractor._scaled(one_hot), one_hot)
    with pytest.raises(ValueError, match="Unknown row_scale 'max'"):
        _extractor("max")


def test_column_scale_gives_a_column_read_by_many_rows_the_weight_of_one() -> None:
    space = gym.spaces.Box(-10.0, 10.0, shape=(3,), dtype=np.float32)
    extractor = TransMask(space, column_scale="count", rows_per_element=2, standardize="none")
    plain = TransMask(space, column_scale="none", rows_per_element=2, standardize="none")
    # Five rows on element 0 (one shares 0.01 with element 2), one on element 1.
    mask = torch.tensor([[1, 0, 0]] * 4 + [[0, 1, 0], [0.99, 0, 0.01]], dtype=torch.float32)
    with torch.no_grad():
        weights, unscaled = extractor._scaled(mask), plain._scaled(mask)
    energy = (weights**2).sum(dim=0)  # what each element contributes to |z|^2 per unit input
    # About 5 rows of 1/sqrt(5), not 5 rows of 1.
    torch.testing.assert_close(energy[0], torch.tensor(1.0), atol=0.01, rtol=0.0)
    assert float((unscaled**2).sum(dim=0)[0]) > 4.9
    # At most one row's weight: left as without the option (a faint column is not amplified).
    torch.testing.assert_close(weights[:, 1:], unscaled[:, 1:])
    states = torch.randn(5, 3)
    with torch.no_grad():
        fused = extractor(states)
    torch.testing.assert_close(fused, extractor(states).detach())
    with pytest.raises(ValueError, match="Unknown column_scale 'rows'"):
        TransMask(space, column_scale="rows")


def test_phased_column_scale_starts_unscaled_and_reaches_the_count_scale_as_rows_settle() -> None:
    space = gym.spaces.Box(-10.0, 10.0, shape=(3,), dtype=np.float32)
    builds = {
        scale: TransMask(
            space,
            column_scale=scale,
            rows_per_element=2,
            row_scale="l2",
            normalization="sparsemax",
            standardize="none",
        )
        for scale in ("none", "count", "phased-count")
    }
    phased = builds["phased-count"]
    uniform = torch.full((6, 3), 1.0 / 3.0)
    settled = torch.tensor([[1, 0, 0]] * 5 + [[0, 1, 0]], dtype=torch.float32)
    halfway = 0.5 * uniform + 0.5 * settled  # mean row max 2/3: half-way from 1/3 to 1
    with torch.no_grad():
        torch.testing.assert_close(phased._scaled(uniform), builds["none"]._scaled(uniform))
        torch.testing.assert_close(phased._scaled(settled), builds["count"]._scaled(settled))
        # Half-way: element 0's column (weight 3.5 in M) is divided by 3.5 ** (0.5 * 0.5).
        column_weight = float(halfway[:, 0].sum())
        torch.testing.assert_close(
            phased._scaled(halfway)[:, 0],
            builds["none"]._scaled(halfway)[:, 0] / column_weight**0.25,
        )
    # The phase is read off M without gradient: the gradient is that of a fixed exponent.
    through_phase = halfway.clone().requires_grad_(True)
    phased._scaled(through_phase).sum().backward()
    fixed = halfway.clone().requires_grad_(True)
    rows = fixed / fixed.norm(dim=1, keepdim=True)
    (rows / fixed.sum(dim=0, keepdim=True).clamp_min(1.0) ** 0.25).sum().backward()
    torch.testing.assert_close(through_phase.grad, fixed.grad)


def test_phased_column_scale_of_a_single_element_is_the_count_scale() -> None:
    # One element: every row is one-hot from the start (the phase's 1/n -> 1 range is empty).
    space = gym.spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
    phased = TransMask(space, column_scale="phased-count", standardize="none")
    counted = TransMask(space, column_scale="count", standardize="none")
    with torch.no_grad():
        torch.testing.assert_close(phased.weights(), counted.weights())
        assert bool(torch.isfinite(phased(torch.full((2, 1), 0.5))).all())
