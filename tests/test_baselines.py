"""The baselines (oracle, group lasso, stochastic gates, VAE): what they learn and that the
pipeline trains, evaluates, saves and loads each with either head. Real training, small sizes.
"""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch

from transmask_gym.baselines.group_lasso import GroupLassoExtractor
from transmask_gym.baselines.oracle import OracleExtractor
from transmask_gym.baselines.protocol import training_extractor
from transmask_gym.baselines.stg import StgExtractor
from transmask_gym.baselines.vae import VaeExtractor
from transmask_gym.cli import build_parser, main
from transmask_gym.data import CollectConfig, SceneConfig, load_or_collect
from transmask_gym.data.arrays import demoset_from_arrays
from transmask_gym.layout import StateLayout
from transmask_gym.synthetic import make_causal_confusion_task
from transmask_gym.training import (
    RESULT_FILE,
    ExperimentConfig,
    TrainConfig,
    TrainedPolicy,
    evaluate_policy_success,
    mask_summary,
    run_experiment,
    train_policy,
)
from transmask_gym.training.methods import METHODS

SCENE = "TransMask/metaworld-pick-place-v0"
NEW_METHODS = ("oracle", "group-lasso", "stg", "vae")
RANKING_METHODS = ("group-lasso", "stg")
TINY_DP = {"down_dims": [16, 32], "step_embed_dim": 16}


def _box(n: int) -> gym.spaces.Box:
    return gym.spaces.Box(-np.inf, np.inf, shape=(n,), dtype=np.float32)


# --- the synthetic causal-confusion task -------------------------------------------------------


@pytest.fixture(scope="module")
def confusion() -> dict[str, tuple[float, float]]:
    """``method -> (training error, shifted error)`` after the same training of each."""
    task = make_causal_confusion_task(seed=0, n_train=2000, n_test=1000)
    demos = demoset_from_arrays(task.train_obs, task.train_acts, [1] * 2000, task.layout)
    errors = {}
    for method in ("bc", "transmask", *NEW_METHODS):
        config = TrainConfig(
            method=method, epochs=20, batch_size=64, lr=1e-3, net_arch=(64, 64), progress=False
        )
        policy = train_policy(config, demos).policy

        def error(obs: np.ndarray, acts: np.ndarray, policy=policy) -> float:
            return float(np.mean((policy.predict(obs, deterministic=True)[0] - acts) ** 2))

        errors[method] = (
            error(task.train_obs, task.train_acts),
            error(task.test_obs, task.test_acts),
        )
    return errors


def test_oracle_and_transmask_beat_bc_under_the_shift(confusion) -> None:
    # Both reach the task's noise floor (~1e-4); BC, which reads the confounders, does not.
    shifted = {method: numbers[1] for method, numbers in confusion.items()}
    assert shifted["oracle"] * 10 <= shifted["bc"], shifted
    assert shifted["transmask"] * 10 <= shifted["bc"], shifted


@pytest.mark.parametrize("method", NEW_METHODS)
def test_every_baseline_fits_the_training_data(confusion, method: str) -> None:
    # The expert's actions have a variance of ~0.11 per dimension; an untrained head's error
    # is of that order. Each baseline fits to a tenth of it or better.
    assert confusion[method][0] <= 0.015, confusion[method]


# --- each extractor's own behaviour ------------------------------------------------------------


def test_oracle_keeps_exactly_the_relevant_elements() -> None:
    layout = StateLayout.from_sizes([("a", 2, False), ("b", 1, True), ("c", 2, True)])
    extractor = OracleExtractor(_box(5), state_layout=layout.to_dict(), standardize="none")
    assert extractor.features_dim == 3
    assert extractor(torch.arange(5.0)[None]).tolist() == [[2.0, 3.0, 4.0]]
    with pytest.raises(ValueError, match="needs state_layout"):
        OracleExtractor(_box(5))
    nothing = StateLayout.from_sizes([("a", 5, False)])
    with pytest.raises(ValueError, match="marks no element relevant"):
        OracleExtractor(_box(5), state_layout=nothing.to_dict())
    with pytest.raises(ValueError, match="describes 5 elements, but the observation space has 4"):
        OracleExtractor(_box(4), state_layout=layout.to_dict())


def test_group_lasso_penalises_columns_per_element_or_per_layout_group() -> None:
    layout = StateLayout.from_sizes([("a", 2, True), ("b", 3, False)])
    by_element = GroupLassoExtractor(_box(5), strength=0.5, standardize="none")
    by_group = GroupLassoExtractor(
        _box(5), strength=0.5, groups="layout", state_layout=layout.to_dict(), standardize="none"
    )
    by_group.first_layer.load_state_dict(by_element.first_layer.state_dict())
    weight = by_element.first_layer.weight.detach()
    columns = torch.linalg.vector_norm(weight, dim=0)
    torch.testing.assert_close(by_element.auxiliary_loss(), 0.5 * columns.sum())
    a, b = weight[:, :2].norm(), weight[:, 2:].norm()
    expected = 0.5 * (np.sqrt(2) * a + np.sqrt(3) * b)
    torch.testing.assert_close(by_group.auxiliary_loss(), expected)
    np.testing.assert_allclose(by_element.importance(), (columns / columns.max()).numpy())
    with pytest.raises(ValueError, match="groups='layout' needs state_layout"):
        GroupLassoExtractor(_box(5), groups="layout")


def test_stochastic_gates_are_noisy_in_training_and_deterministic_at_evaluation() -> None:
    torch.manual_seed(0)
    gates = StgExtractor(_box(4), strength=1.0, sigma=0.5, standardize="none")
    obs = torch.ones(3, 4)
    assert not torch.equal(gates(obs), gates(obs))  # fresh noise per forward pass
    gates.eval()
    torch.testing.assert_close(gates(obs), torch.full((3, 4), 0.5))
    assert torch.equal(gates(obs), gates(obs))
    phi = 0.5 * (1 + torch.erf(torch.tensor(1.0) / np.sqrt(2)))  # P(N(0.5, 0.5^2) > 0)
    torch.testing.assert_close(gates.auxiliary_loss(), 4 * phi)
    np.testing.assert_allclose(gates.importance(), np.full(4, float(phi)), rtol=1e-6)


def test_vae_samples_in_training_and_returns_the_mean_at_evaluation() -> None:
    torch.manual_seed(0)
    vae = VaeExtractor(_box(6), latent_dim=3, beta=0.5, hidden=(8,), standardize="none")
    obs = torch.randn(4, 6)
    sample = vae(obs)
    kl = vae.auxiliary_loss()
    assert sample.shape == (4, 3) and kl is not None and float(kl) > 0
    mean, log_var = vae.encode(obs)
    expected = 0.5 * 0.5 * (mean.pow(2) + log_var.exp() - 1 - log_var).sum(-1).mean()
    torch.testing.assert_close(kl, expected)
    vae.eval()
    torch.testing.assert_close(vae(obs), mean)
    assert vae.auxiliary_loss() is None


@pytest.mark.parametrize(
    ("method", "kwargs", "message"),
    [
        ("group-lasso", {"strength": -1}, "strength must be a number >= 0.0, got -1"),
        ("group-lasso", {"groups": "objects"}, "Unknown groups 'objects'; choose one of"),
        ("group-lasso", {"width": 0}, "width must be an int >= 1 or None, got 0"),
        ("stg", {"sigma": 0}, "sigma must be a number > 0.0, got 0"),
        ("stg", {"strength": "lots"}, "strength must be a number >= 0.0, got 'lots'"),
        ("vae", {"latent_dim": 0}, "latent_dim must be an int >= 1, got 0"),
        ("vae", {"beta": float("nan")}, "beta must be a number >= 0.0, got nan"),
        ("vae", {"latent": 4}, "Unknown method_kwargs ['latent'] for the vae method; known: "),
        ("oracle", {"strength": 1}, "The oracle method takes no method_kwargs"),
    ],
)
def test_bad_option_values_are_clear_errors(method: str, kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError) as caught:
        TrainConfig(method=method, method_kwargs=kwargs)
    assert message in str(caught.value)


# --- the command line --------------------------------------------------------------------------


def test_train_help_lists_every_method_with_its_description(capsys) -> None:
    with pytest.raises(SystemExit):
        build_parser().parse_args(["train", "--help"])
    lines = capsys.readouterr().out.splitlines()
    for name, spec in METHODS.items():
        assert spec.description, name
        assert any(line.split() == [name, *spec.description.split()] for line in lines), name


def test_cli_rejects_bad_method_input_in_one_line(tmp_path: Path, capsys) -> None:
    base = ["train", "--cache-dir", str(tmp_path), "--out", str(tmp_path / "run")]
    with pytest.raises(SystemExit) as caught:
        main([*base, "--method", "stg", "--method-kwargs", '{"sigma": -1}'])
    assert caught.value.code == 2
    error = capsys.readouterr().err
    assert "sigma must be a number > 0.0, got -1" in error and len(error.splitlines()) == 1
    with pytest.raises(SystemExit):
        main([*base, "--method", "lasso"])
    error = capsys.readouterr().err
    assert "Unknown method 'lasso'; known methods: ['bc', " in error
    assert "'group-lasso', 'oracle'" in error


# --- a real scene, end to end ------------------------------------------------------------------


@pytest.fixture(scope="module")
def cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("baselines-cache")


@pytest.fixture(scope="module")
def demos(cache: Path):
    config = CollectConfig(scene=SCENE, n_demos=2, seed=0, cache_dir=str(cache), progress=False)
    return load_or_collect(config)[0]


@pytest.mark.parametrize("head", ["mlp", pytest.param("dp", marks=pytest.mark.slow)])
@pytest.mark.parametrize("method", NEW_METHODS)
def test_each_method_trains_evaluates_and_round_trips_on_a_real_scene(
    demos, tmp_path: Path, method: str, head: str
) -> None:
    config = TrainConfig(
        method=method,
        head=head,
        epochs=1,
        batch_size=32,
        progress=False,
        head_kwargs=TINY_DP if head == "dp" else {},
    )
    trained = train_policy(config, demos, tmp_path / "run")
    loaded = TrainedPolicy.load(tmp_path / "run")
    assert type(training_extractor(loaded.policy)) is type(training_extractor(trained.policy))
    scene = SceneConfig(scene=SCENE, scene_kwargs={"max_episode_steps": 15})
    runs = [
        evaluate_policy_success(policy, scene, "ood", 2, seed=3, n_envs=2, progress=False)
        for policy in (trained.policy, loaded.policy, trained.policy)
    ]
    assert runs[0]["episodes"] == 2
    assert runs[0]["outcomes"] == runs[1]["outcomes"] == runs[2]["outcomes"]  # deterministic
    summary = mask_summary(loaded.policy, loaded.layout)
    if method in RANKING_METHODS:
        assert summary is not None and np.isfinite(summary["auroc"])
        assert list(summary["importance"]) == [group.name for group in demos.layout.groups]
    else:
        assert summary is None


@pytest.mark.parametrize("method", RANKING_METHODS)
def test_experiment_cell_reports_the_baselines_importance(
    cache: Path, tmp_path: Path, method: str
) -> None:
    config = ExperimentConfig(
        scene=SCENE,
        method=method,
        n_demos=2,
        seed=0,
        epochs=2,
        batch_size=32,
        n_rollouts=1,
        n_envs=1,
        splits=("id",),
        expert_ceiling=False,
        cache_dir=str(cache),
        progress=False,
        method_kwargs={"strength": 0.05},
    )
    result = run_experiment(config, tmp_path)
    assert json.loads((tmp_path / RESULT_FILE).read_text())["config"]["method_kwargs"] == {
        "strength": 0.05
    }
    assert result["demos"]["cache_hit"]
    assert 0.0 <= result["auroc"] <= 1.0 and result["collapse"] is None
    assert result["informative"]["auroc"] is not None
    assert (tmp_path / "mask.png").stat().st_size > 1000
    saved = json.loads((tmp_path / "policy" / "training.json").read_text())
    assert saved["config"]["method_kwargs"] == {"strength": 0.05}


def test_the_baselines_sweep_file_validates_at_full_and_small_size() -> None:
    from transmask_gym.sweep.spec import expand_cells, load_sweep

    path = Path(__file__).parents[1] / "benchmarks" / "sweeps" / "baselines_privileged.yaml"
    spec = load_sweep(path)
    assert spec.grid.methods == (
        "bc",
        "vae",
        "oracle",
        "group-lasso",
        "stg",
        "vinn",
        "class",
        "class-mlp",
        "transmask",
    )
    assert spec.settings.splits == ("id", "ood", "ood-distractors", "ood-target")
    small = load_sweep(
        path,
        [
            "grid.scenes=[TransMask/metaworld-pick-place-v0, TransMask/robosuite-lift-v0]",
            "grid.seeds=[0]",
            "grid.n_demos=[30]",
            "settings.epochs=100",
            "settings.n_rollouts=20",
            "settings.scene_overrides={}",
        ],
    )
    cells = {cell.method: cell.experiment_config() for cell in expand_cells(small)}
    assert len(expand_cells(small)) == 18
    mixes = {
        (cell.scene, cell.method): cell.experiment_config().collect_config().table_mix
        for cell in expand_cells(small)
    }
    assert mixes[("TransMask/robosuite-lift-v0", "vinn")] == ("light-wood", "ceramic")
    assert mixes[("TransMask/metaworld-pick-place-v0", "class")] == ("wood", "marble")
    assert mixes[("TransMask/metaworld-pick-place-v0", "stg")] == ()
    assert cells["stg"].method_kwargs == {"strength": 0.01, "sigma": 0.5}
