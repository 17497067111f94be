"""The methods registry's contract: options, capabilities, the extractor protocol, the hooks.

A method from ``tests/plugin_example.py`` (the registry docstring's example: a learned
per-element scale with an L1 penalty) is registered for the test only, so the contract is
checked on a method the pipeline has never seen: both heads' trainers add its
``auxiliary_loss()``, the read-out uses its ``importance()``, ``pretrain`` / ``frozen`` /
``trainer`` / ``policy`` are honoured, and bad input is a clear error. Real training, small
sizes.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch
from plugin_example import ScaledExtractor

from transmask_gym.baselines.protocol import training_extractor
from transmask_gym.data.arrays import demoset_from_arrays
from transmask_gym.layout import StateLayout
from transmask_gym.masking import fit_standardization
from transmask_gym.registries import CLASSES
from transmask_gym.sweep.spec import SweepSpecError, parse_sweep
from transmask_gym.training import (
    ExperimentConfig,
    TrainConfig,
    TrainedPolicy,
    mask_summary,
    train_bc,
    train_policy,
    write_mask_heatmap,
)
from transmask_gym.training.methods import METHODS, MethodSpec, extractor_kwargs, get_method

TINY_DP = {"pred_horizon": 4, "action_horizon": 2, "down_dims": [16, 32], "step_embed_dim": 16}
SCENE = "TransMask/metaworld-pick-place-v0"


PRETRAINED: list[tuple[Any, Any, Any]] = []


def set_weights_to_two(extractor: ScaledExtractor, demos: Any, config: Any) -> None:
    PRETRAINED.append((extractor, demos, config))
    with torch.no_grad():
        extractor.weight.fill_(2.0)


OWN_TRAINER_CALLS: list[str] = []


def own_trainer(config: TrainConfig, demos: Any, out_dir: Any) -> TrainedPolicy:
    OWN_TRAINER_CALLS.append(config.method)
    import dataclasses

    return train_bc(dataclasses.replace(config, head="mlp"), demos, out_dir)


def _spec(**changes: Any) -> MethodSpec:
    fields: dict[str, Any] = {
        "name": "scaled",
        "extractor": "plugin_example:ScaledExtractor",
        "options": "plugin_example:ScaledOptions",
        "description": "a learned per-element scale with an L1 penalty (test only)",
    }
    return MethodSpec(**(fields | changes))


@pytest.fixture
def scaled(monkeypatch: pytest.MonkeyPatch) -> MethodSpec:
    spec = _spec()
    monkeypatch.setitem(METHODS, "scaled", spec)
    return spec


def _demos(episodes: int = 8, length: int = 12, n: int = 6, m: int = 2, seed: int = 0):
    rng = np.random.default_rng(seed)
    obs = rng.normal(size=(episodes * length, n)).astype(np.float32)
    acts = np.tanh(obs[:, :m]).astype(np.float32)
    layout = StateLayout.from_sizes([("relevant", m, True), ("other", n - m, False)])
    return demoset_from_arrays(obs, acts, [length] * episodes, layout)


def _train(head: str, strength: float, **extra: Any) -> TrainedPolicy:
    head_kwargs = TINY_DP if head == "dp" else {}
    config = TrainConfig(
        method="scaled",
        head=head,
        epochs=4,
        batch_size=16,
        lr=0.05,
        progress=False,
        head_kwargs=head_kwargs,
        method_kwargs={"strength": strength},
        **extra,
    )
    return train_policy(config, _demos())


@pytest.mark.parametrize("head", ["mlp", "dp"])
def test_both_heads_trainers_add_the_extractors_auxiliary_loss(scaled, head: str) -> None:
    free = training_extractor(_train(head, 0.0).policy)
    penalised = training_extractor(_train(head, 1.0).policy)
    free_mean = float(free.weight.detach().abs().mean())
    penalised_mean = float(penalised.weight.detach().abs().mean())
    assert penalised_mean < 0.85 < free_mean + 0.1, (penalised_mean, free_mean)
    assert penalised_mean + 0.1 < free_mean


def test_readout_uses_any_extractors_importance(scaled, tmp_path: Path) -> None:
    trained = _train("mlp", 0.3)
    layout = _demos().layout
    summary = mask_summary(trained.policy, layout)
    assert summary is not None and summary["collapse"] is None
    assert np.isfinite(summary["auroc"]) and set(summary["importance"]) == {"relevant", "other"}
    assert summary["auroc"] > 0.5  # the penalty shrinks the unused elements first
    path = write_mask_heatmap(trained.policy, layout, tmp_path / "importance.png")
    assert path is not None and path.stat().st_size > 0
    bc = train_policy(TrainConfig(method="bc", epochs=1, batch_size=16, progress=False), _demos())
    assert mask_summary(bc.policy, layout) is None


def test_pretrain_runs_before_the_head_and_frozen_keeps_it(monkeypatch) -> None:
    monkeypatch.setitem(
        METHODS, "scaled", _spec(pretrain=f"{__name__}:set_weights_to_two", frozen=True)
    )
    PRETRAINED.clear()
    trained = _train("mlp", 1.0)
    assert len(PRETRAINED) == 1 and PRETRAINED[0][2].method == "scaled"
    weights = training_extractor(trained.policy).weight
    assert torch.equal(weights.detach(), torch.full_like(weights, 2.0))  # penalised, not moved


def test_a_method_with_its_own_trainer_and_policy(monkeypatch, tmp_path: Path) -> None:
    # A saved policy names its extractor by registered name (register_method does this).
    path = "plugin_example:ScaledExtractor"
    monkeypatch.setitem(CLASSES, path, path)
    monkeypatch.setitem(
        METHODS,
        "scaled",
        _spec(
            trainer=f"{__name__}:own_trainer",
            policy="transmask_gym.policies.mlp:TanhActorCriticPolicy",
        ),
    )
    OWN_TRAINER_CALLS.clear()
    config = TrainConfig(method="scaled", epochs=1, batch_size=16, progress=False)
    trained = train_policy(config, _demos(), tmp_path / "run")
    assert OWN_TRAINER_CALLS == ["scaled"]
    loaded = TrainedPolicy.load(tmp_path / "run")
    obs = _demos().observations()[:5].astype(np.float32)
    np.testing.assert_array_equal(
        trained.policy.predict(obs, deterministic=True)[0],
        loaded.policy.predict(obs, deterministic=True)[0],
    )


def test_method_options_are_checked_by_the_method(scaled) -> None:
    with pytest.raises(ValueError, match=r"The bc method takes no method_kwargs \(got \['x'\]\)"):
        TrainConfig(method="bc", method_kwargs={"x": 1})
    with pytest.raises(ValueError, match=r"Unknown method_kwargs \['strenght'\] .* \['strength'\]"):
        ExperimentConfig(method="scaled", method_kwargs={"strenght": 1})
    with pytest.raises(ValueError, match="strength must be >= 0, got -1"):
        TrainConfig(method="scaled", method_kwargs={"strength": -1})
    assert ExperimentConfig(
        method="scaled", method_kwargs={"strength": 2.0}
    ).train_config().method_kwargs == {"strength": 2.0}


def test_capabilities_are_clear_errors(monkeypatch) -> None:
    with pytest.raises(ValueError, match="the dp head does not act on"):
        ExperimentConfig(head="dp", tune_lr=(1e-3,))
    ExperimentConfig(head="mlp", tune_lr=(1e-3,))
    monkeypatch.setitem(METHODS, "scaled", _spec(validation_search=False))
    with pytest.raises(ValueError, match="does not apply to the scaled method"):
        ExperimentConfig(method="scaled", tune_epochs=(2,))
    monkeypatch.setitem(METHODS, "scaled", _spec(heads=("mlp",)))
    with pytest.raises(ValueError, match=r"works with the heads \['mlp'\], not head='dp'"):
        TrainConfig(method="scaled", head="dp")
    monkeypatch.setitem(METHODS, "scaled", _spec(needs_images=True))
    with pytest.raises(ValueError, match="needs image features in the state, but obs_mode="):
        ExperimentConfig(method="scaled", obs_mode="privileged")
    with pytest.raises(ValueError, match="needs image features"):
        train_policy(TrainConfig(method="scaled", progress=False), _demos())
    stats = fit_standardization(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="needs the scene's state layout"):
        extractor_kwargs(_spec(needs_layout=True), stats, state_layout=None)


def _sweep(method_kwargs: Any) -> dict[str, Any]:
    return {
        "grid": {
            "scenes": [SCENE],
            "methods": ["bc", "scaled"],
            "heads": ["mlp"],
            "n_demos": [2],
            "seeds": [0],
        },
        "settings": {"epochs": 1, "n_rollouts": 2, "method_kwargs": method_kwargs},
    }


def test_sweep_files_set_options_per_method(scaled) -> None:
    from transmask_gym.sweep.spec import expand_cells

    spec = parse_sweep(_sweep({"scaled": {"strength": 0.5}}))
    configs = {cell.method: cell.experiment_config() for cell in expand_cells(spec)}
    assert configs["scaled"].method_kwargs == {"strength": 0.5}
    assert configs["bc"].method_kwargs == {}
    # A method the grid does not run may keep its options (a narrowed grid stays valid) ...
    narrowed = parse_sweep(_sweep({"stg": {"strength": 0.5}}))
    assert {cell.method for cell in expand_cells(narrowed)} == {"bc", "scaled"}
    # ... but a name that is no method is a typo.
    with pytest.raises(SweepSpecError, match=r"settings.method_kwargs: unknown key 'stgg'"):
        parse_sweep(_sweep({"stgg": {"strength": 0.5}}))
    with pytest.raises(SweepSpecError, match=r"method scaled.*Unknown method_kwargs"):
        parse_sweep(_sweep({"scaled": {"sigma": 0.5}}))


def test_unknown_method_lists_the_known_ones() -> None:
    with pytest.raises(ValueError, match=r"Unknown method 'nope'; known methods: \['bc', "):
        get_method("nope")
