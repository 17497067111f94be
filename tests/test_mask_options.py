"""How a TransMask method's mask starts and moves: ``method_kwargs`` reach the extractor."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch
from gymnasium import spaces

from transmask_gym.masking import TransMask
from transmask_gym.masking.config import CONFIG_FORMAT_VERSION
from transmask_gym.masking.normalizers import row_normalize
from transmask_gym.masking.parameterization import DirectMaskLogits
from transmask_gym.training import ExperimentConfig, TrainConfig
from transmask_gym.training.methods import extractor_kwargs, get_method
from transmask_gym.training.policy import build_policy

STATS = {"input_mean": (0.0,) * 6, "input_std": (1.0,) * 6}


def _box(n: int) -> spaces.Box:
    return spaces.Box(-1.0, 1.0, shape=(n,), dtype=np.float32)


def test_a_diagonal_start_leans_each_row_on_its_own_element_and_still_trains() -> None:
    torch.manual_seed(0)
    logits = DirectMaskLogits(6, init_diagonal=0.9)
    mask = row_normalize(logits(), "sparsemax", 1.0)
    own = mask.diagonal()
    others = mask.masked_fill(torch.eye(6, dtype=torch.bool), 0.0)
    assert bool((own > 0.8).all()) and bool((others.sum(dim=1) < 0.2).all())
    # Every row keeps more than its own element in support, so sparsemax passes gradient.
    assert bool(((mask > 0).sum(dim=1) > 1).all())
    (mask * torch.randn(6, 6)).sum().backward()
    assert logits.weight.grad is not None and float(logits.weight.grad.abs().sum()) > 0
    with pytest.raises(ValueError, match="init_diagonal must be a finite number, got nan"):
        DirectMaskLogits(6, init_diagonal=float("nan"))


def test_method_kwargs_reach_the_extractor_and_keep_the_methods_own_keywords() -> None:
    method = get_method("transmask-sparsemax-3rows")
    kwargs = extractor_kwargs(method, STATS, method_kwargs={"init_diagonal": 0.5, "logit_scale": 3})
    assert kwargs["init_diagonal"] == 0.5 and kwargs["logit_scale"] == 3
    assert kwargs["normalization"] == "sparsemax" and kwargs["row_scale"] == "l2"
    assert "temperature" not in kwargs  # left at None: the extractor's own default
    policy = build_policy(
        method, "mlp", _box(6), _box(2), STATS, method_kwargs={"temperature": 0.5}
    )
    extractor = policy.features_extractor
    assert isinstance(extractor, TransMask) and extractor.temperature == 0.5
    assert ExperimentConfig(
        method="transmask-softmax", method_kwargs={"init_diagonal": 0.5}
    ).train_config().method_kwargs == {"init_diagonal": 0.5}


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"temperature": 0.0}, "temperature must be a positive number, got 0.0"),
        ({"logit_scale": -1.0}, "logit_scale must be a positive number, got -1.0"),
        ({"init_std": -0.1}, "init_std must be a finite number >= 0, got -0.1"),
        ({"init_diagonal": "big"}, "init_diagonal must be a finite number, got 'big'"),
        (
            {"column_scale": "rows"},
            r"Unknown column_scale 'rows'; choose one of \['none', 'count', 'phased-count'\]",
        ),
        ({"init_diag": 1.0}, r"Unknown method_kwargs \['init_diag'\] for the transmask method"),
    ],
)
def test_bad_mask_options_are_clear_errors(options: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        TrainConfig(method="transmask", method_kwargs=options)


def test_rows_per_element_sizes_the_mask_and_bad_values_are_clear_errors(tmp_path) -> None:
    three = TransMask(_box(4), rows_per_element=3)
    assert three.mask().shape == (12, 4) and three.features_dim == 12
    assert three.importance().shape == (4,)
    for bad in (0, 1.5, True):
        with pytest.raises(ValueError, match="rows_per_element must be a positive integer"):
            TransMask(_box(4), rows_per_element=bad)
    with pytest.raises(ValueError, match=r"rows_per_element must be a positive integer.*, got 0"):
        TrainConfig(method="transmask", method_kwargs={"rows_per_element": 0})
    # A saved mask names its rows; loading it into another row count says which to build.
    three.save_mask(tmp_path / "mask.pt")
    square = TransMask(_box(4), rows_per_element=1)
    with pytest.raises(ValueError, match=r"rows_per_element=3.* build it with rows_per_element=3"):
        square.load_mask(tmp_path / "mask.pt")
    TransMask(_box(4), rows_per_element=3).load_mask(tmp_path / "mask.pt")


def test_a_saved_mask_loads_only_under_the_scales_it_was_trained_with(tmp_path) -> None:
    TransMask(_box(4), row_scale="l2", column_scale="none").save_mask(tmp_path / "unscaled.pt")
    with pytest.raises(
        ValueError, match=r"trained with column_scale='none'.* build it with column_scale='none'"
    ):
        TransMask(_box(4), row_scale="l2", column_scale="count").load_mask(tmp_path / "unscaled.pt")
    TransMask(_box(4), row_scale="l2", column_scale="none").load_mask(tmp_path / "unscaled.pt")
    with pytest.raises(ValueError, match=r"trained with row_scale='l2'.*row_scale='l2'"):
        TransMask(_box(4), row_scale="none", column_scale="none").load_mask(
            tmp_path / "unscaled.pt"
        )


def test_a_saved_mask_loads_only_under_the_normaliser_and_temperature_it_was_trained_with(
    tmp_path,
) -> None:
    TransMask(_box(4), temperature=0.5).save_mask(tmp_path / "mask.pt")
    with pytest.raises(
        ValueError, match=r"normalization='softmax'.* build it with normalization='softmax'"
    ):
        TransMask(_box(4), normalization="sparsemax", temperature=0.5).load_mask(
            tmp_path / "mask.pt"
        )
    with pytest.raises(ValueError, match=r"trained with temperature=0.5"):
        TransMask(_box(4)).load_mask(tmp_path / "mask.pt")
    TransMask(_box(4), temperature=0.5).load_mask(tmp_path / "mask.pt")


def test_the_registry_writes_the_column_scale_out_and_a_saved_policy_keeps_it(tmp_path) -> None:
    # Written out, so a policy keeps its columns' scale if TransMask's default changes.
    assert TransMask(_box(4)).column_scale == "none"
    assert (
        get_method("transmask-sparsemax-3rows").extractor_kwargs["column_scale"] == "phased-count"
    )
    assert get_method("transmask").extractor_kwargs["column_scale"] == "none"
    assert get_method("transmask").extractor_kwargs["image_penalty"] == 1.0
    method = get_method("transmask-sparsemax-l2")
    policy = build_policy(
        method, "mlp", _box(6), _box(2), STATS, method_kwargs={"column_scale": "count"}
    )
    with torch.no_grad():  # every row on the first column: scaling it changes z
        policy.features_extractor.mask_logits.weight.zero_()
        policy.features_extractor.mask_logits.weight[:, 0] = 1.0
    path = tmp_path / "policy"
    policy.save(path)
    loaded = type(policy).load(path)
    assert loaded.features_extractor.column_scale == "count"
    obs = np.linspace(-1.0, 1.0, 6, dtype=np.float32)[None]
    np.testing.assert_array_equal(
        loaded.predict(obs, deterministic=True)[0], policy.predict(obs, deterministic=True)[0]
    )
    unscaled = build_policy(method, "mlp", _box(6), _box(2), STATS)
    unscaled.load_state_dict(policy.state_dict())
    assert not np.array_equal(
        unscaled.predict(obs, deterministic=True)[0], policy.predict(obs, deterministic=True)[0]
    )


def test_a_policy_saves_its_whole_mask_config_even_where_it_was_built_without_it(
    tmp_path,
) -> None:
    method = get_method("transmask-sparsemax-3rows")
    policy = build_policy(method, "mlp", _box(6), _box(2), STATS)
    # As a user's own policy would be: the extractor's keywords name only the state's scale.
    policy.features_extractor_kwargs = {
        key: policy.features_extractor_kwargs[key] for key in ("input_mean", "input_std")
    }
    policy.save(tmp_path / "policy")
    saved = json.loads((tmp_path / "policy" / "policy.json").read_text())
    kwargs = saved["data"]["features_extractor_kwargs"]
    assert sorted(kwargs) == ["config", "input_mean", "input_std"]
    assert kwargs["config"] == policy.features_extractor.config.to_dict()
    assert kwargs["config"]["column_scale"] == "phased-count"
    assert (
        kwargs["config"]["rows_per_element"] == 3
        and kwargs["config"]["format_version"] == CONFIG_FORMAT_VERSION
    )
