"""How a TransMask method's mask starts and moves: ``method_kwargs`` reach the extractor."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from gymnasium import spaces

from transmask_gym.masking import TransMask
from transmask_gym.masking.normalizers import row_normalize
from transmask_gym.masking.parameterization import DirectMaskLogits
from transmask_gym.policies.checkpoint import saved_rows_per_element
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
    method = get_method("transmask")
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
        ({"temperature": 0.0}, "temperature must be a positive finite number, got 0.0"),
        ({"logit_scale": -1.0}, "logit_scale must be a positive finite number, got -1.0"),
        ({"init_std": -0.1}, "init_std must be a finite number >= 0, got -0.1"),
        ({"init_diagonal": "big"}, "init_diagonal must be a finite number, got 'big'"),
        (
            {"column_scale": "rows"},
            r"column_scale must be one of \['none', 'count', 'phased-count'\], got 'rows'",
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
    with pytest.raises(ValueError, match="rows_per_element must be a positive integer, got 0"):
        TrainConfig(method="transmask", method_kwargs={"rows_per_element": 0})
    # A saved mask names its rows; loading it into another row count says which to build.
    three.save_mask(tmp_path / "mask.pt")
    square = TransMask(_box(4), rows_per_element=1)
    with pytest.raises(ValueError, match=r"has 12 rows .* build it with rows_per_element=3"):
        square.load_mask(tmp_path / "mask.pt")
    TransMask(_box(4), rows_per_element=3).load_mask(tmp_path / "mask.pt")


def test_a_saved_mask_loads_only_under_the_scales_it_was_trained_with(tmp_path) -> None:
    TransMask(_box(4), column_scale="none").save_mask(tmp_path / "unscaled.pt")
    with pytest.raises(
        ValueError, match=r"trained with column_scale='none'.* build it with column_scale='none'"
    ):
        TransMask(_box(4), column_scale="count").load_mask(tmp_path / "unscaled.pt")
    TransMask(_box(4), column_scale="none").load_mask(tmp_path / "unscaled.pt")
    with pytest.raises(ValueError, match=r"trained with row_scale='l2'.*row_scale='l2'"):
        TransMask(_box(4), row_scale="none", column_scale="none").load_mask(
            tmp_path / "unscaled.pt"
        )
    # A file from before the scales were saved: they did not exist, so it loads unscaled.
    saved = torch.load(tmp_path / "unscaled.pt", weights_only=True)
    del saved["column_scale"], saved["row_scale"]
    torch.save(saved, tmp_path / "old.pt")
    TransMask(_box(4), row_scale="none", column_scale="none").load_mask(tmp_path / "old.pt")
    with pytest.raises(ValueError, match=r"trained with row_scale='none'"):
        TransMask(_box(4)).load_mask(tmp_path / "old.pt")  # the default: row_scale="l2"


def test_a_saved_mask_loads_only_under_the_normaliser_and_temperature_it_was_trained_with(
    tmp_path,
) -> None:
    TransMask(_box(4), temperature=0.5).save_mask(tmp_path / "mask.pt")
    with pytest.raises(
        ValueError, match=r"normalization='sparsemax'.* build it with normalization='sparsemax'"
    ):
        TransMask(_box(4), normalization="softmax", temperature=0.5).load_mask(tmp_path / "mask.pt")
    with pytest.raises(ValueError, match=r"trained with temperature=0.5"):
        TransMask(_box(4)).load_mask(tmp_path / "mask.pt")
    TransMask(_box(4), temperature=0.5).load_mask(tmp_path / "mask.pt")
    # A file from before they were saved does not say, so it loads under either.
    saved = torch.load(tmp_path / "mask.pt", weights_only=True)
    del saved["normalization"], saved["temperature"]
    torch.save(saved, tmp_path / "old.pt")
    TransMask(_box(4), normalization="softmax").load_mask(tmp_path / "old.pt")


@pytest.mark.parametrize(("method", "rows"), [("transmask-sparsemax-l2", 6), ("transmask", 18)])
def test_the_registry_writes_the_rows_out_and_checkpoints_without_them_load_the_saved_rows(
    tmp_path, method: str, rows: int
) -> None:
    assert get_method("transmask").extractor_kwargs["rows_per_element"] == 3
    assert get_method("transmask-softmax").extractor_kwargs["rows_per_element"] == 1
    policy = build_policy(get_method(method), "mlp", _box(6), _box(2), STATS)
    path = tmp_path / "policy.pt"
    policy.save(str(path))
    # A checkpoint whose extractor keywords do not name the rows: one from before masks had
    # rows (square), or one built with TransMask's defaults before save wrote them (3 per element).
    saved = torch.load(path, weights_only=False)
    del saved["data"]["features_extractor_kwargs"]["rows_per_element"]
    torch.save(saved, path)
    loaded = type(policy).load(str(path))
    assert loaded.features_extractor.mask().shape == (rows, 6)
    obs = np.linspace(-1.0, 1.0, 6, dtype=np.float32)[None]
    np.testing.assert_array_equal(
        loaded.predict(obs, deterministic=True)[0], policy.predict(obs, deterministic=True)[0]
    )


def test_the_row_count_of_a_checkpoint_without_mask_logits_is_refused() -> None:
    with pytest.raises(ValueError, match=r"no TransMask mask logits of a multiple of 4\^2"):
        saved_rows_per_element({"mlp_extractor.policy_net.0.weight": torch.zeros(8, 4)}, 4)
    with pytest.raises(ValueError, match=r"found sizes \[10\]"):
        saved_rows_per_element({"features_extractor.mask_logits.weight": torch.zeros(5, 2)}, 4)


def test_the_registry_writes_the_column_scale_out_and_a_saved_policy_keeps_it(tmp_path) -> None:
    # Written out, so a policy keeps its columns' scale if TransMask's default changes.
    assert TransMask(_box(4)).column_scale == "phased-count"
    assert get_method("transmask").extractor_kwargs["column_scale"] == "phased-count"
    assert get_method("transmask-softmax").extractor_kwargs["column_scale"] == "none"
    method = get_method("transmask-sparsemax-l2")
    policy = build_policy(
        method, "mlp", _box(6), _box(2), STATS, method_kwargs={"column_scale": "count"}
    )
    with torch.no_grad():  # every row on the first column: scaling it changes z
        policy.features_extractor.mask_logits.weight.zero_()
        policy.features_extractor.mask_logits.weight[:, 0] = 1.0
    path = tmp_path / "policy.pt"
    policy.save(str(path))
    loaded = type(policy).load(str(path))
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


def test_a_policy_saves_its_mask_keywords_even_where_it_was_built_without_them(tmp_path) -> None:
    method = get_method("transmask")
    policy = build_policy(method, "mlp", _box(6), _box(2), STATS)
    # As a user's own policy would be: the extractor's keywords name only the state's scale.
    policy.features_extractor_kwargs = {
        key: policy.features_extractor_kwargs[key] for key in ("input_mean", "input_std")
    }
    path = tmp_path / "policy.pt"
    policy.save(str(path))
    saved = torch.load(path, weights_only=False)["data"]["features_extractor_kwargs"]
    assert saved["column_scale"] == "phased-count" and saved["rows_per_element"] == 3
    # A checkpoint from before columns could be scaled (no column_scale) loads unscaled.
    old = torch.load(path, weights_only=False)
    del old["data"]["features_extractor_kwargs"]["column_scale"]
    torch.save(old, path)
    assert type(policy).load(str(path)).features_extractor.column_scale == "none"
