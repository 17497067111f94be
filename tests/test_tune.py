"""The validation search: held-out ID demonstrations only, the same grid for every method."""

from __future__ import annotations

import dataclasses

import pytest

from transmask_gym.data.collect import CollectConfig, collect_demonstrations
from transmask_gym.training.bc_train import TrainConfig
from transmask_gym.training.train import train_policy
from transmask_gym.training.tune import heldout_mse, split_demos, tune_hyperparameters


@pytest.fixture(scope="module")
def demos():
    return collect_demonstrations(
        CollectConfig(scene="TransMask/metaworld-push-v0", distractors=1, n_demos=5)
    )


def test_split_is_by_episode_and_disjoint(demos) -> None:
    fit, heldout = split_demos(demos, 0.4, seed=0)
    assert (len(fit.trajectories), len(heldout.trajectories)) == (3, 2)
    assert not set(fit.seeds) & set(heldout.seeds)
    assert sorted(fit.seeds + heldout.seeds) == sorted(demos.seeds)
    with pytest.raises(ValueError, match="holdout must be a fraction"):
        split_demos(demos, 1.0, seed=0)


@pytest.mark.parametrize("method", ["bc", "transmask"])
def test_search_prefers_the_point_that_generalises(demos, method: str) -> None:
    config = TrainConfig(method=method, batch_size=32, progress=False)
    result = tune_hyperparameters(config, demos, lrs=[1e-3], epochs=[1, 40], holdout=0.4)
    assert [p["epochs"] for p in result.points] == [1, 40]
    scores = {p["epochs"]: p["heldout_mse"] for p in result.points}
    assert scores[40] < scores[1]  # 1 epoch barely moves from the initialisation
    assert (result.lr, result.epochs) == (1e-3, 40)
    assert (result.n_fit, result.n_heldout) == (3, 2)
    assert result.to_dict()["points"][0]["lr"] == 1e-3


@pytest.mark.parametrize("method", ["bc", "transmask", "stg"])
def test_one_run_per_lr_scores_what_separate_runs_end_with(demos, method: str) -> None:
    config = TrainConfig(method=method, batch_size=32, progress=False)
    result = tune_hyperparameters(config, demos, lrs=[1e-3], epochs=[4, 2], holdout=0.4)
    fit, heldout = split_demos(demos, 0.4, seed=config.train_seed)
    for point in result.points:
        alone = dataclasses.replace(config, lr=point["lr"], epochs=int(point["epochs"]))
        trained = train_policy(alone, fit)
        assert point["heldout_mse"] == heldout_mse(trained.policy, heldout)
        assert point["final_loss"] == trained.metadata["final_loss"]
    assert [p["epochs"] for p in result.points] == [4, 2]  # the grid's order


def test_epoch_hook_is_refused_where_the_trainer_has_none(demos) -> None:
    config = TrainConfig(method="bc", head="dp", epochs=1, progress=False)
    with pytest.raises(ValueError, match="no per-epoch hook"):
        train_policy(config, demos, epoch_hook=lambda epoch, policy, loss: None)
