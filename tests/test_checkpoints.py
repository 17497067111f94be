"""Checkpoints load without running code, and every older format converts (a test per format)."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import safetensors
import torch
from gymnasium import spaces

from transmask_gym.cli import main
from transmask_gym.layout import StateLayout
from transmask_gym.masking import TransMask, TransMaskConfig
from transmask_gym.masking.legacy import rows_per_element_from_state_dict
from transmask_gym.policies import TanhActorCriticPolicy, load_policy_checkpoint
from transmask_gym.rl import load_mask_source
from transmask_gym.training import load_trained_policy
from transmask_gym.training.methods import get_method
from transmask_gym.training.policy import build_policy

STATS = {"input_mean": (0.0,) * 6, "input_std": (1.0,) * 6}
OBS = np.linspace(-1.0, 1.0, 12, dtype=np.float32).reshape(2, 6)
# The five keywords the format-1 save wrote beside the extractor's own (its mask_keywords()).
FORMAT_1_KEYWORDS = (
    "normalization",
    "temperature",
    "row_scale",
    "rows_per_element",
    "column_scale",
)


def _box(n: int) -> spaces.Box:
    return spaces.Box(-1.0, 1.0, shape=(n,), dtype=np.float32)


def _policy(method: str = "transmask", seed: int = 0) -> TanhActorCriticPolicy:
    torch.manual_seed(seed)
    policy = build_policy(get_method(method), "mlp", _box(6), _box(2), STATS)
    assert isinstance(policy, TanhActorCriticPolicy)
    return policy


def _actions(policy: Any) -> np.ndarray:
    return policy.predict(OBS, deterministic=True)[0]


def _write_format_1(policy: TanhActorCriticPolicy, path: Path) -> None:
    """What the pickled ``policy.save`` wrote before format 2 (its code, reproduced)."""
    data = policy._get_constructor_parameters()
    extractor = policy.features_extractor
    named = {name: getattr(extractor, name) for name in FORMAT_1_KEYWORDS}
    data["features_extractor_kwargs"] = {**data["features_extractor_kwargs"], **named}
    torch.save({"state_dict": policy.state_dict(), "data": data, "head": "mlp"}, path)


def _write_format_0(policy: TanhActorCriticPolicy, path: Path, unnamed: tuple[str, ...]) -> None:
    """SB3's own ``BasePolicy.save`` (no head), keywords ``unnamed`` not yet in existence."""
    data = policy._get_constructor_parameters()
    kwargs = data["features_extractor_kwargs"]
    data["features_extractor_kwargs"] = {k: v for k, v in kwargs.items() if k not in unnamed}
    torch.save({"state_dict": policy.state_dict(), "data": data}, path)


def _run_dir(directory: Path) -> Path:
    directory.mkdir(parents=True, exist_ok=True)
    metadata = {"config": {"method": "transmask", "head": "mlp"}, "scene": "none"}
    (directory / "training.json").write_text(json.dumps(metadata))
    return directory


# --- format 2: safetensors + JSON ---------------------------------------------------------------


def test_a_checkpoint_is_safetensors_and_json_and_loads_the_same_policy(tmp_path: Path) -> None:
    policy = _policy()
    policy.save(tmp_path / "ck")
    assert sorted(p.name for p in (tmp_path / "ck").iterdir()) == [
        "model.safetensors",
        "policy.json",
    ]
    with safetensors.safe_open(tmp_path / "ck" / "model.safetensors", "pt") as weights:
        assert "features_extractor.mask_logits.weight" in set(weights.keys())
    saved = json.loads((tmp_path / "ck" / "policy.json").read_text())
    assert (saved["format_version"], saved["head"]) == (2, "mlp")
    assert saved["policy_class"] == "TanhActorCriticPolicy"
    assert saved["data"]["features_extractor_class"] == {"$class": "TransMask"}
    config = saved["data"]["features_extractor_kwargs"]["config"]
    assert TransMaskConfig.from_dict(config) == policy.features_extractor.config
    loaded = load_policy_checkpoint(tmp_path / "ck")
    assert isinstance(loaded, TanhActorCriticPolicy)
    np.testing.assert_array_equal(_actions(loaded), _actions(policy))
    for name, tensor in policy.state_dict().items():
        torch.testing.assert_close(loaded.state_dict()[name], tensor, rtol=0, atol=0)


def test_a_pixel_transmask_keeps_its_own_keywords_beside_the_whole_config(tmp_path: Path) -> None:
    layout = StateLayout.from_sizes(
        [("image_env", 3 * 8 * 8, False), ("image_ego", 3 * 8 * 8, False), ("robot", 4, True)]
    )
    space = spaces.Box(0.0, 255.0, shape=(layout.size,), dtype=np.float32)
    torch.manual_seed(0)
    policy = build_policy(
        get_method("transmask-pixels"),
        "mlp",
        space,
        _box(2),
        {"input_mean": [100.0] * layout.size, "input_std": [50.0] * layout.size},
        state_layout=layout.to_dict(),
        method_kwargs={"rows_per_element": 2},
    )
    policy.save(tmp_path / "pixels")
    saved = json.loads((tmp_path / "pixels" / "policy.json").read_text())
    kwargs = saved["data"]["features_extractor_kwargs"]
    assert kwargs["config"]["rows_per_element"] == 2 and "rows_per_element" not in kwargs
    assert kwargs["standardize"] == "fixed"  # its own keyword (the non-image groups') stays
    assert kwargs["config"]["standardize"] == "none"  # the mask sees the encoded state
    loaded = load_policy_checkpoint(tmp_path / "pixels")
    assert loaded.features_extractor.config == policy.features_extractor.config
    pixels = np.random.default_rng(0).uniform(0, 255, (2, layout.size)).astype(np.float32)
    np.testing.assert_allclose(
        loaded.predict(pixels, deterministic=True)[0], policy.predict(pixels, deterministic=True)[0]
    )


# --- formats 0 and 1: pickled policy.pt, converted ----------------------------------------------


def test_format_1_policy_pt_converts_to_the_same_policy_and_config(tmp_path: Path) -> None:
    policy = _policy()
    run = _run_dir(tmp_path / "run")
    _write_format_1(policy, run / "policy.pt")
    loaded = load_trained_policy(run)
    assert loaded.policy.features_extractor.config == policy.features_extractor.config
    np.testing.assert_array_equal(_actions(loaded.policy), _actions(policy))
    # Saving it again moves the run to the current format.
    loaded.save(tmp_path / "moved")
    assert (tmp_path / "moved" / "policy.json").is_file()
    np.testing.assert_array_equal(
        _actions(load_trained_policy(tmp_path / "moved").policy), _actions(policy)
    )


@pytest.mark.parametrize(
    ("method", "rows"), [("transmask-sparsemax-l2", 1), ("transmask-sparsemax-3rows", 3)]
)
def test_format_0_policy_pt_reads_the_unnamed_row_count_off_its_mask(
    tmp_path: Path, method: str, rows: int
) -> None:
    # From before masks had rows (square), or built with TransMask's defaults of that time
    # before save named them (3 per element): the one place that reads a shape.
    policy = _policy(method)
    _write_format_0(policy, tmp_path / "policy.pt", unnamed=("rows_per_element",))
    loaded = load_policy_checkpoint(tmp_path / "policy.pt")
    assert loaded.features_extractor.config.rows_per_element == rows
    np.testing.assert_array_equal(_actions(loaded), _actions(policy))


def test_format_0_policy_pt_without_a_column_scale_loads_unscaled(tmp_path: Path) -> None:
    policy = _policy("transmask")
    _write_format_0(policy, tmp_path / "policy.pt", unnamed=("column_scale",))
    loaded = TanhActorCriticPolicy.load(tmp_path / "policy.pt")  # no head: counts as mlp
    assert loaded.features_extractor.config.column_scale == "none"


def test_the_row_count_of_a_checkpoint_without_mask_logits_is_refused() -> None:
    with pytest.raises(ValueError, match=r"no TransMask mask logits of a multiple of 4\^2"):
        rows_per_element_from_state_dict(
            {"mlp_extractor.policy_net.0.weight": torch.zeros(8, 4)}, 4
        )
    with pytest.raises(ValueError, match=r"found sizes \[10\]"):
        rows_per_element_from_state_dict(
            {"features_extractor.mask_logits.weight": torch.zeros(5, 2)}, 4
        )


# --- mask files: format 0 converted ---------------------------------------------------------


def _mask_file_format_0(extractor: TransMask, path: Path, unnamed: tuple[str, ...]) -> None:
    """What ``save_mask`` wrote before format 1 (flat keys), keys ``unnamed`` not yet saved."""
    extractor.save_mask(path)
    saved = torch.load(path, weights_only=True)
    config = saved.pop("config")
    del saved["format_version"]
    saved.update({name: config[name] for name in (*FORMAT_1_KEYWORDS, "parameterization")})
    torch.save({k: v for k, v in saved.items() if k not in unnamed}, path)


def test_format_0_mask_file_without_scales_was_unscaled(tmp_path: Path) -> None:
    unscaled = TransMask(_box(4), row_scale="none", column_scale="none")
    _mask_file_format_0(unscaled, tmp_path / "old.pt", unnamed=("row_scale", "column_scale"))
    TransMask(_box(4), row_scale="none", column_scale="none").load_mask(tmp_path / "old.pt")
    with pytest.raises(ValueError, match=r"trained with row_scale='none'.*row_scale='l2'"):
        TransMask(_box(4), row_scale="l2").load_mask(tmp_path / "old.pt")


def test_format_0_mask_file_without_normaliser_or_rows_loads_square_under_either(
    tmp_path: Path,
) -> None:
    square = TransMask(_box(4), rows_per_element=1, temperature=0.5)
    _mask_file_format_0(square, tmp_path / "old.pt", ("normalization", "temperature", "rows"))
    loaded = TransMask(_box(4), rows_per_element=1, normalization="softmax")
    loaded.load_mask(tmp_path / "old.pt")  # normaliser and temperature not recorded
    torch.testing.assert_close(loaded.mask_logits.weight, square.mask_logits.weight)
    with pytest.raises(ValueError, match="trained with rows_per_element=1"):
        TransMask(_box(4), rows_per_element=3).load_mask(tmp_path / "old.pt")


def test_format_0_mask_file_without_weights_applies_its_mask(tmp_path: Path) -> None:
    # Before row_scale, M itself multiplied the state: MaskObservation reads it so.
    unscaled = TransMask(_box(4), row_scale="none", column_scale="none")
    _mask_file_format_0(unscaled, tmp_path / "old.pt", ("row_scale", "column_scale", "weights"))
    source = load_mask_source(tmp_path / "old.pt")
    np.testing.assert_array_equal(source.weights, source.mask)
    np.testing.assert_allclose(source.mask, unscaled.mask().detach().numpy())


# --- crafted and corrupt files ----------------------------------------------------------------


class _RunsAShellCommand:
    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self) -> tuple[Any, tuple[str]]:
        return os.system, (f"touch {self.marker}",)


def test_a_crafted_pickle_is_refused_naming_the_file_and_runs_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    marker = tmp_path / "it-ran"
    run = _run_dir(tmp_path / "run")
    payload = {"state_dict": {}, "data": {"x": _RunsAShellCommand(marker)}, "head": "mlp"}
    torch.save(payload, run / "policy.pt")
    with pytest.raises(ValueError, match=r"Refusing to load .*policy\.pt.*Nothing from it was"):
        load_trained_policy(run)
    with pytest.raises(SystemExit) as exit_info:
        main(["evaluate", "--policy", str(run), "--n-rollouts", "1", "--no-progress"])
    assert exit_info.value.code == 2
    assert f"Refusing to load {run / 'policy.pt'}" in capsys.readouterr().err
    torch.save({"n": 4, "state_dict": {}, "x": _RunsAShellCommand(marker)}, tmp_path / "m.pt")
    with pytest.raises(ValueError, match=r"Refusing to load .*m\.pt"):
        TransMask(_box(4)).load_mask(tmp_path / "m.pt")
    assert not marker.exists()


def _saved(tmp_path: Path) -> tuple[Path, dict[str, Any]]:
    _policy().save(tmp_path / "ck")
    return tmp_path / "ck", json.loads((tmp_path / "ck" / "policy.json").read_text())


def _rewrite(directory: Path, document: dict[str, Any]) -> None:
    (directory / "policy.json").write_text(json.dumps(document))


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (
            lambda d: d["data"].update(activation_fn={"$class": "os:system"}),
            r"'os:system' is not a registered class name; known: \[",
        ),
        (lambda d: d.update(policy_class="Popen"), "'Popen' is not a registered class name"),
        (
            lambda d: d["data"].update(surprise=1),
            r"unexpected constructor keys \['surprise'\] for TanhActorCriticPolicy",
        ),
        (
            lambda d: d["data"]["features_extractor_kwargs"].update(surprise=1),
            r"does not build a TanhActorCriticPolicy: Unknown TransMask options \['surprise'\]",
        ),
        (lambda d: d.update(extra=1), r"unexpected keys \['extra'\]"),
        (lambda d: d.update(format_version=3), "of checkpoint format 3"),
        (lambda d: d["data"].update(net_arch={"$eval": "1"}), "unknown tag '\\$eval'"),
        (lambda d: d.update(head="dp"), "checkpoint of the 'dp' head, not of the 'mlp' head"),
    ],
)
def test_a_crafted_policy_json_is_a_clear_error_naming_the_file(
    tmp_path: Path, change, message: str
) -> None:
    directory, document = _saved(tmp_path)
    change(document)
    _rewrite(directory, document)
    with pytest.raises(ValueError, match=message) as error:
        TanhActorCriticPolicy.load(directory)
    assert str(directory) in str(error.value)


def test_corrupt_files_are_clear_errors_naming_the_file(tmp_path: Path) -> None:
    directory, _ = _saved(tmp_path)
    weights = directory / "model.safetensors"
    weights.write_bytes(weights.read_bytes()[:100])
    with pytest.raises(ValueError, match=r"Refusing to load .*model\.safetensors"):
        load_policy_checkpoint(directory)
    (directory / "policy.json").write_text('{"format_version": 2, "head": ')
    with pytest.raises(ValueError, match=r"policy\.json is not a JSON file"):
        load_policy_checkpoint(directory)
    policy = _policy()
    _write_format_1(policy, tmp_path / "policy.pt")
    (tmp_path / "policy.pt").write_bytes((tmp_path / "policy.pt").read_bytes()[:-200])
    with pytest.raises(ValueError, match=r"Refusing to load .*policy\.pt"):
        load_policy_checkpoint(tmp_path / "policy.pt")


def test_weights_of_another_policy_are_refused(tmp_path: Path) -> None:
    _policy("transmask-sparsemax-3rows").save(tmp_path / "three")
    _policy("transmask-softmax").save(tmp_path / "square")
    (tmp_path / "square" / "model.safetensors").replace(tmp_path / "three" / "model.safetensors")
    with pytest.raises(ValueError, match=r"weights in .*model\.safetensors do not fit its policy"):
        load_policy_checkpoint(tmp_path / "three")
