"""TransMaskConfig: one frozen, validated, versioned config for every mask option."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
import torch
from gymnasium import spaces
from stable_baselines3.common.policies import ActorCriticPolicy

from transmask_gym import TransMask, TransMaskConfig
from transmask_gym.masking.config import CONFIG_FORMAT_VERSION, MASK_FIELDS


def _box(n: int) -> spaces.Box:
    return spaces.Box(-1.0, 1.0, shape=(n,), dtype=np.float32)


def test_presets_are_the_papers_mask_and_the_default() -> None:
    paper = TransMaskConfig.paper()
    assert (paper.normalization, paper.rows_per_element) == ("softmax", 1)
    assert (paper.row_scale, paper.column_scale) == ("none", "none")
    assert TransMaskConfig.default() == TransMaskConfig()
    # The default is the paper's mask that pays for image-feature columns.
    assert dataclasses.replace(TransMaskConfig.default(), image_penalty=0.0) == paper
    extractor = TransMask(_box(5), config=paper)
    assert extractor.features_dim == 5 and extractor.normalization == "softmax"
    assert TransMask(_box(5)).features_dim == 5  # the default: square
    previous = TransMask(_box(5), config=TransMaskConfig.sparsemax_3rows())
    assert previous.features_dim == 15 and previous.column_scale == "phased-count"
    with pytest.raises(dataclasses.FrozenInstanceError):
        paper.temperature = 2.0  # type: ignore[misc]


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"normalization": "relu"}, r"Unknown normalization 'relu'; choose one of \["),
        ({"parameterization": "conv"}, "Unknown parameterization 'conv'"),
        ({"standardize": "z"}, r"Unknown standardize 'z'; choose one of \['running'"),
        ({"nonfinite": "skip"}, "Unknown nonfinite 'skip'"),
        ({"row_scale": "l1"}, "Unknown row_scale 'l1'"),
        ({"temperature": float("inf")}, "temperature must be a positive number, got inf"),
        ({"clip": 0.0}, "clip must be a positive number, got 0.0"),
        ({"init_std": -1.0}, "init_std must be a finite number >= 0, got -1.0"),
        ({"rows_per_element": 2.0}, "rows_per_element must be a positive integer"),
        ({"mlp_hidden": (64, 0)}, "mlp_hidden must be a positive integer"),
        ({"mlp_hidden": "64"}, "mlp_hidden must be a sequence of positive ints"),
        ({"max_mask_parameters": True}, "max_mask_parameters must be a positive integer"),
    ],
)
def test_every_bad_value_is_one_clear_error(options: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        TransMaskConfig(**options)
    with pytest.raises(ValueError, match=message):  # the plain keywords go through the config
        TransMask(_box(3), **options)


def test_an_unknown_keyword_lists_the_known_options() -> None:
    with pytest.raises(ValueError, match=r"Unknown TransMask options \['normalisation'\]; known"):
        TransMask(_box(3), normalisation="softmax")
    with pytest.raises(TypeError, match="config must be a TransMaskConfig"):
        TransMask(_box(3), config="paper")  # type: ignore[arg-type]


def test_config_and_plain_keywords_build_the_same_extractor() -> None:
    config = dataclasses.replace(TransMaskConfig.paper(), temperature=0.5, init_diagonal=1.0)
    torch.manual_seed(0)
    from_config = TransMask(_box(4), config=config)
    torch.manual_seed(0)
    from_keywords = TransMask(
        _box(4),
        normalization="softmax",
        rows_per_element=1,
        row_scale="none",
        column_scale="none",
        temperature=0.5,
        init_diagonal=1.0,
        image_penalty=0.0,
    )
    assert from_config.config == from_keywords.config == config
    torch.testing.assert_close(from_config.mask(), from_keywords.mask())
    # Keywords beside a config replace its fields; a config dict (to_dict) works too.
    warmer = TransMask(_box(4), config=config, temperature=2.0)
    assert warmer.config == dataclasses.replace(config, temperature=2.0)
    assert TransMask(_box(4), config=config.to_dict()).config == config


def test_to_dict_is_plain_json_with_a_format_version_and_round_trips() -> None:
    config = dataclasses.replace(TransMaskConfig.default(), mlp_hidden=(8, 8), clip=5)
    data = json.loads(json.dumps(config.to_dict()))
    assert data["format_version"] == CONFIG_FORMAT_VERSION
    assert data["mlp_hidden"] == [8, 8] and data["clip"] == 5.0
    assert TransMaskConfig.from_dict(data) == config
    assert set(config.mask_dict()) == set(MASK_FIELDS) - {"mlp_hidden", "mlp_input_size"}
    mlp = dataclasses.replace(config, parameterization="mlp")
    assert set(mlp.mask_dict()) == set(MASK_FIELDS) - {"logit_scale"}


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (
            lambda d: d.pop("format_version"),
            "format_version None is not one this transmask_gym reads",
        ),
        (lambda d: d.update(format_version=0), "format_version 0 is not one this transmask_gym"),
        (
            lambda d: d.update(format_version=99),
            r"format_version 99 is not one this transmask_gym reads \(1 to 2\)",
        ),
        (lambda d: d.update(colum_scale="none"), r"Unknown TransMaskConfig keys \['colum_scale'\]"),
        (lambda d: d.pop("row_scale"), r"lacks \['row_scale'\]; a saved config names every"),
        (lambda d: d.update(temperature=-1), "temperature must be a positive number"),
    ],
)
def test_a_bad_config_dict_is_refused_clearly(change, message: str) -> None:
    data = TransMaskConfig.default().to_dict()
    change(data)
    with pytest.raises(ValueError, match=message):
        TransMaskConfig.from_dict(data)


def test_sb3_saves_and_loads_a_policy_whose_extractor_kwargs_hold_a_config(tmp_path) -> None:
    # features_extractor_kwargs stay plain data: the config as its dict.
    policy = ActorCriticPolicy(
        _box(4),
        _box(2),
        lambda _: 1e-3,
        features_extractor_class=TransMask,
        features_extractor_kwargs={"config": TransMaskConfig.paper().to_dict()},
    )
    policy.save(tmp_path / "policy.zip")
    loaded = ActorCriticPolicy.load(tmp_path / "policy.zip", device="cpu")
    assert loaded.features_extractor.config == TransMaskConfig.paper()


def test_a_mask_file_stores_the_whole_config(tmp_path) -> None:
    config = dataclasses.replace(TransMaskConfig.paper(), logit_scale=5.0)
    TransMask(_box(4), config=config).save_mask(tmp_path / "mask.pt")
    saved = torch.load(tmp_path / "mask.pt", weights_only=True)
    assert saved["format_version"] == 1
    assert TransMaskConfig.from_dict(saved["config"]) == config
    with pytest.raises(ValueError, match=r"logit_scale=5.0, but this extractor has logit_scale"):
        TransMask(_box(4), config=TransMaskConfig.paper()).load_mask(tmp_path / "mask.pt")
    TransMask(_box(4), config=config).load_mask(tmp_path / "mask.pt")


def test_a_mask_file_ignores_the_options_its_parameterization_does_not_use(tmp_path) -> None:
    TransMask(_box(4)).save_mask(tmp_path / "direct.pt")
    TransMask(_box(4), mlp_hidden=(8,)).load_mask(tmp_path / "direct.pt")  # unused by "direct"
    with pytest.raises(ValueError, match=r"trained with parameterization='direct'"):
        TransMask(_box(4), parameterization="mlp", mlp_hidden=(8,)).load_mask(
            tmp_path / "direct.pt"
        )
