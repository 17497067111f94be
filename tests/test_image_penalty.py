"""The mask's penalty on image-feature columns: off by default, pays for image mass when on."""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np
import pytest
import torch

from transmask_gym.layout import StateLayout
from transmask_gym.masking import TransMask
from transmask_gym.masking.config import TransMaskConfig
from transmask_gym.masking.options import TransMaskOptions

_LAYOUT = StateLayout.from_sizes(
    [("robot", 3, True), ("target_box", 4, True), ("image_env", 6, False), ("image_ego", 6, False)]
)
_SPACE = gym.spaces.Box(-1.0, 1.0, shape=(_LAYOUT.size,), dtype=np.float32)


def _image_share(extractor: TransMask) -> float:
    with torch.no_grad():
        mask = extractor.mask()
    return float(mask[:, 7:].sum() / mask.sum())


def test_the_default_pays_for_image_columns_and_the_papers_mask_does_not() -> None:
    extractor = TransMask(_SPACE, state_layout=_LAYOUT.to_dict(), standardize="none")
    assert extractor.auxiliary_loss() is not None
    paper = TransMask(
        _SPACE, TransMaskConfig.paper(), state_layout=_LAYOUT.to_dict(), standardize="none"
    )
    assert paper.auxiliary_loss() is None


def test_without_image_groups_the_penalty_does_nothing() -> None:
    # A privileged state (no image_* group), or no layout at all: the loss alone trains M.
    robot_only = StateLayout.from_sizes([("robot", 3, True), ("target", 4, True)])
    space = gym.spaces.Box(-1.0, 1.0, shape=(7,), dtype=np.float32)
    assert TransMask(space, state_layout=robot_only.to_dict()).auxiliary_loss() is None
    assert TransMask(space, image_penalty=5.0).auxiliary_loss() is None


def test_the_penalty_is_the_image_share_and_training_on_it_moves_rows_off_the_images() -> None:
    torch.manual_seed(0)
    extractor = TransMask(
        _SPACE, state_layout=_LAYOUT.to_dict(), standardize="none", image_penalty=2.0
    )
    loss = extractor.auxiliary_loss()
    assert loss is not None
    assert float(loss.detach()) == pytest.approx(2.0 * _image_share(extractor), rel=1e-5)
    before = _image_share(extractor)
    optimiser = torch.optim.Adam(extractor.parameters(), lr=1e-3)
    for _ in range(50):
        optimiser.zero_grad()
        penalty = extractor.auxiliary_loss()
        assert penalty is not None
        penalty.backward()
        optimiser.step()
    assert before > 0.5 and _image_share(extractor) < 0.5 * before


def test_a_negative_penalty_is_refused_with_its_name() -> None:
    with pytest.raises(ValueError, match="image_penalty"):
        TransMaskOptions(image_penalty=-1.0)


def test_a_config_saved_before_the_penalty_existed_loads_without_it() -> None:
    data = TransMaskConfig.default().to_dict()
    data.pop("image_penalty")
    data["format_version"] = 1  # written when the default mask paid for nothing
    unpaid = dataclasses.replace(TransMaskConfig.default(), image_penalty=0.0)
    assert TransMaskConfig.from_dict(data) == unpaid
    data["format_version"] = 2
    with pytest.raises(ValueError, match="lacks"):
        TransMaskConfig.from_dict(data)


def _penalty_and_gradient(extractor: TransMask, forward_first: bool) -> tuple[float, torch.Tensor]:
    extractor.zero_grad()
    if forward_first:
        extractor(torch.ones(2, _LAYOUT.size))
    penalty = extractor.auxiliary_loss()
    assert penalty is not None
    penalty.backward()
    gradients = [p.grad for p in extractor.mask_logits.parameters()]
    assert all(g is not None for g in gradients)
    return float(penalty.detach()), torch.cat([g.reshape(-1) for g in gradients if g is not None])


def test_after_a_training_forward_the_penalty_reuses_its_mask_with_the_same_value() -> None:
    torch.manual_seed(0)
    extractor = TransMask(_SPACE, state_layout=_LAYOUT.to_dict(), standardize="none")
    reused = _penalty_and_gradient(extractor, forward_first=True)
    assert extractor._image_mass is None  # used once, then dropped
    computed = _penalty_and_gradient(extractor, forward_first=False)
    assert reused[0] == pytest.approx(computed[0], rel=1e-6)
    assert torch.allclose(reused[1], computed[1], atol=1e-7)


def test_a_stale_forward_is_not_reused_after_the_parameters_change() -> None:
    torch.manual_seed(0)
    extractor = TransMask(_SPACE, state_layout=_LAYOUT.to_dict(), standardize="none")
    extractor(torch.ones(2, _LAYOUT.size))
    before = _image_share(extractor)
    with torch.no_grad():
        for parameter in extractor.mask_logits.parameters():
            parameter.add_(torch.randn_like(parameter))
    after = _image_share(extractor)
    assert abs(after - before) > 1e-3
    penalty = extractor.auxiliary_loss()
    assert penalty is not None
    assert float(penalty.detach()) == pytest.approx(extractor.image_penalty * after, rel=1e-5)


def test_the_supports_column_mass_equals_the_dense_masks_in_value_and_gradient() -> None:
    from transmask_gym.masking.sparse_product import find_support
    from transmask_gym.masking.sparsemax import sparsemax_with_threshold

    torch.manual_seed(0)
    logits = (3.0 * torch.randn(30, 12)).requires_grad_()
    columns = torch.tensor([1, 4, 5, 11])
    mask, threshold = sparsemax_with_threshold(logits.detach())
    support = find_support(logits, threshold, min_size=0, max_density=1.0)
    assert support is not None
    sparse = support.column_mass(logits, columns)
    (sparse_gradient,) = torch.autograd.grad(sparse, logits)
    dense_logits = logits.detach().clone().requires_grad_()
    dense = sparsemax_with_threshold(dense_logits)[0][:, columns].sum()
    (dense_gradient,) = torch.autograd.grad(dense, dense_logits)
    assert float(sparse.detach()) == pytest.approx(float(dense.detach()), rel=1e-5)
    assert float(dense.detach()) == pytest.approx(float(mask[:, columns].sum()), rel=1e-6)
    assert torch.allclose(sparse_gradient, dense_gradient, atol=1e-6)
