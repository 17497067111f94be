"""Open registries: a method and a head from a module outside the package train and evaluate."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import plugin_example
import pytest

from transmask_gym.data import CollectConfig, SceneConfig, load_or_collect
from transmask_gym.policies import HEADS
from transmask_gym.policies.registry import register_head
from transmask_gym.registries import CLASSES, class_name
from transmask_gym.training import (
    METHODS,
    TrainConfig,
    evaluate_policy_success,
    load_trained_policy,
    train_policy,
)
from transmask_gym.training.methods import register_method

SCENE = "TransMask/metaworld-reach-v0"


@pytest.fixture
def plugin() -> Iterator[tuple[str, str]]:
    method, head = plugin_example.register()
    yield method, head
    METHODS.pop(method)
    HEADS.pop(head)
    for path in ("plugin_example:ScaledExtractor", "plugin_example:LinearPolicy"):
        CLASSES.pop(path)


def test_every_registered_class_of_the_package_has_a_name_for_checkpoints() -> None:
    for spec in METHODS.values():
        assert class_name(spec.extractor_class())
        if spec.policy is not None:
            assert class_name(spec.policy_class())
    for head in HEADS.values():
        assert class_name(head.policy_class())


def test_a_taken_name_is_refused_unless_replaced(plugin: tuple[str, str]) -> None:
    method, _ = plugin
    with pytest.raises(ValueError, match="'plugin-scaled' is registered already"):
        register_method(method, extractor="plugin_example:ScaledExtractor")
    with pytest.raises(ValueError, match="'mlp' is registered already"):
        register_head("mlp", policy="plugin_example:LinearPolicy", build="a:b", trainer="a:b")
    assert register_method(METHODS[method]) is METHODS[method]  # the same spec again: fine
    with pytest.raises(ValueError, match="Pass either a MethodSpec or a name with fields"):
        register_method(METHODS[method], description="x")


def test_a_plugged_in_method_and_head_train_save_load_and_evaluate(
    plugin: tuple[str, str], tmp_path: Path
) -> None:
    method, head = plugin
    with pytest.raises(ValueError, match=r"Unknown method_kwargs \['strenght'\]"):
        TrainConfig(method=method, head=head, method_kwargs={"strenght": 1.0})
    demos, _ = load_or_collect(
        CollectConfig(scene=SCENE, n_demos=2, seed=0, cache_dir=str(tmp_path), progress=False)
    )
    config = TrainConfig(
        method=method,
        head=head,
        epochs=3,
        batch_size=32,
        lr=1e-2,
        method_kwargs={"strength": 0.01},
        progress=False,
    )
    trained = train_policy(config, demos, tmp_path / "run")
    assert trained.curve[-1]["loss"] < trained.curve[0]["loss"]
    loaded = load_trained_policy(tmp_path / "run")
    assert isinstance(loaded.policy, plugin_example.LinearPolicy)
    assert isinstance(loaded.policy.features_extractor, plugin_example.ScaledExtractor)
    obs = demos.trajectories[0].obs[:5]
    np.testing.assert_array_equal(
        loaded.policy.predict(obs, deterministic=True)[0],
        trained.policy.predict(obs, deterministic=True)[0],
    )
    result = evaluate_policy_success(
        loaded.policy, SceneConfig(scene=SCENE), "id", n_rollouts=2, n_envs=1, progress=False
    )
    assert result["episodes"] == 2 and 0.0 <= result["success_rate"] <= 1.0
