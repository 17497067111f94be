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
