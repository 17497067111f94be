"""The TransMask extractor: contract, errors, read-out, SB3/imitation integration, and learning."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch
from conftest import bc_trainer, box, deterministic_actions
from stable_baselines3 import PPO, SAC, TD3
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.torch_layers import FlattenExtractor

from transmask_gym import StateLayout, TransMask
from transmask_gym.masking import (
    MaskCollapseWarning,
    NonFiniteObservationError,
    NormalizedFlattenExtractor,
    collapse_diagnostics,
    fit_standardization,
    importance_auroc,
)
from transmask_gym.masking.plotting import plot_mask
from transmask_gym.synthetic import make_causal_confusion_task

NORMALIZATIONS = ("softmax", "sparsemax", "entmax15")


@pytest.mark.parametrize("normalization", NORMALIZATIONS)
@pytest.mark.parametrize("parameterization", ["direct", "mlp"])
@pytest.mark.parametrize("rows_per_element", [1, 3])  # the paper's square mask, the default
def test_mask_rows_are_distributions_and_features_dim_is_the_rows(
    normalization, parameterization, rows_per_element
):
    extractor = TransMask(
        box(7),
        normalization=normalization,
        parameterization=parameterization,
        mlp_hidden=(16,),
        rows_per_element=rows_per_element,
    )
    rows = 7 * rows_per_element
    assert extractor.features_dim == rows
    mask = extractor.mask()
    assert mask.shape == (rows, 7)
    assert torch.all(mask >= 0)
    torch.testing.assert_close(mask.sum(dim=1), torch.ones(rows))
    z = extractor(torch.randn(5, 7))
    assert z.shape == (5, rows)
    importance = extractor.importance()
    assert importance.shape == (7,)
    assert importance.max() == pytest.approx(1.0)
    assert importance.min() >= 0.0


def test_mask_cache_without_autograd_follows_optimizer_steps():
    extractor = TransMask(box(4))
    optimizer = torch.optim.Adam(extractor.parameters(), lr=0.1)
    with torch.no_grad():
        first = extractor.mask()
        assert extractor.mask() is first
    extractor(torch.randn(8, 4)).pow(2).sum().backward()
    optimizer.step()
    with torch.no_grad():
        second = extractor.mask()
    assert not torch.equal(first, second)
    torch.testing.assert_close(second, extractor.mask().detach())


def test_forward_is_the_mask_weights_times_the_standardized_state():
    extractor = TransMask(
        box(3), standardize="fixed", input_mean=(1.0, 2.0, 3.0), input_std=(2.0, 2.0, 2.0)
    )
    obs = torch.tensor([[3.0, 2.0, 1.0]])
    expected = torch.tensor([[1.0, 0.0, -1.0]]) @ extractor.weights().T
    torch.testing.assert_close(extractor(obs), expected)


def test_temperature_sharpens_the_mask():
    torch.manual_seed(0)
    cold = TransMask(box(6), temperature=0.01, init_std=1.0)
    torch.manual_seed(0)
    warm = TransMask(box(6), temperature=10.0, init_std=1.0)
    assert cold.mask().max(dim=1).values.min() > warm.mask().max(dim=1).values.max()


def test_dict_space_is_flattened_in_key_order_with_names():
    space = gym.spaces.Dict({"robot": box(2), "cube_pos": box(3)})
    extractor = TransMask(space, standardize="none", rows_per_element=3)
    assert extractor.n == 5 and extractor.features_dim == 15  # 3 rows per element
    assert extractor.element_names()[:4] == [
        "cube_pos[0]",
        "cube_pos[1]",
        "cube_pos[2]",
        "robot[0]",
    ]
    obs = {"robot": torch.tensor([[10.0, 20.0]]), "cube_pos": torch.tensor([[1.0, 2.0, 3.0]])}
    expected = torch.tensor([[1.0, 2.0, 3.0, 10.0, 20.0]]) @ extractor.weights().T
    torch.testing.assert_close(extractor(obs), expected)
    groups = extractor.importance_by_group()
    assert list(groups) == ["cube_pos", "robot"]


def test_importance_by_group_uses_the_state_layout():
    layout = StateLayout.from_sizes([("robot", 2, True), ("distractor_0", 3, False)])
    extractor = TransMask(box(5), state_layout=layout.to_dict())
    assert extractor.element_names()[2] == "distractor_0[0]"
    assert set(extractor.importance_by_group()) == {"robot", "distractor_0"}
    with pytest.raises(ValueError, match="describes 5 elements but the observation space has 4"):
        TransMask(box(4), state_layout=layout.to_dict())
    with pytest.raises(ValueError, match="needs groups"):
        TransMask(box(5)).importance_by_group()


@pytest.mark.parametrize(
    ("space", "message"),
    [
        (gym.spaces.Discrete(4), "is a Discrete"),
        (gym.spaces.MultiBinary(4), "is a MultiBinary"),
        (gym.spaces.Box(0, 255, shape=(32, 32, 3), dtype=np.uint8), "looks like an image"),
        (
            gym.spaces.Dict({"camera": gym.spaces.Box(0, 255, (8, 8, 3), np.uint8)}),
            "Dict key 'camera'",
        ),
    ],
)
def test_unsupported_spaces_name_what_is_supported(space, message):
    with pytest.raises(TypeError, match=message) as error:
        TransMask(space)
    assert "a flat Box of floats, or a Dict of such Boxes" in str(error.value)


def test_bad_options_get_clear_errors():
    with pytest.raises(ValueError, match="Unknown normalization 'relu'"):
        TransMask(box(3), normalization="relu")
    with pytest.raises(ValueError, match="Unknown parameterization 'conv'"):
        TransMask(box(3), parameterization="conv")
    with pytest.raises(ValueError, match="temperature must be a positive number"):
        TransMask(box(3), temperature=0.0)
    with pytest.raises(ValueError, match="needs input_mean and input_std"):
        TransMask(box(3), standardize="fixed")
    with pytest.raises(ValueError, match="input_mean has 2 values but the observation has 3"):
        TransMask(box(3), standardize="fixed", input_mean=(0.0, 0.0), input_std=(1.0, 1.0))


def test_mlp_mask_too_large_for_memory_is_refused_with_the_alternative():
    with pytest.raises(
        ValueError, match=r"n=1000 \(1000 rows\) has 1,02\d,\d{3},\d{3} parameters.*'direct'"
    ):
        TransMask(box(1000), parameterization="mlp", rows_per_element=1)
    # The direct parameterization at the same size is fine, with 3 rows per element too.
    assert TransMask(box(1000), rows_per_element=3).features_dim == 3000


def test_loading_a_mask_of_another_size_names_both_sizes(tmp_path):
    small = TransMask(box(4))
    small.save_mask(tmp_path / "mask.pt")
    big = TransMask(box(6))
    with pytest.raises(ValueError, match=r"saved for n=4 .* this extractor has n=6"):
        big.load_mask(tmp_path / "mask.pt")
    same = TransMask(box(4))
    same.load_mask(tmp_path / "mask.pt")
    torch.testing.assert_close(same.mask(), small.mask())


def test_nonfinite_observations_raise_or_are_replaced_and_weights_stay_finite():
    extractor = TransMask(box(3))
    bad = torch.tensor([[1.0, float("nan"), 2.0], [0.0, 1.0, float("inf")]])
    with pytest.raises(NonFiniteObservationError, match=r"elements \[1, 2\]"):
        extractor(bad)
    tolerant = TransMask(box(3), nonfinite="zero")
    optimizer = torch.optim.Adam(tolerant.parameters(), lr=0.1)
    loss = tolerant(bad).pow(2).sum()
    loss.backward()
    optimizer.step()
    assert all(torch.isfinite(p).all() for p in tolerant.parameters())
    assert torch.isfinite(tolerant.standardizer.mean).all()
    assert torch.isfinite(tolerant(bad)).all()


def test_running_standardization_converges_to_the_data_statistics():
    rng = np.random.default_rng(0)
    data = rng.normal(loc=[5.0, -3.0], scale=[10.0, 0.5], size=(5000, 2)).astype(np.float32)
    extractor = NormalizedFlattenExtractor(box(2))
    extractor.train()
    for batch in np.array_split(data, 50):
        extractor(torch.as_tensor(batch))
    stats = fit_standardization(data)
    np.testing.assert_allclose(extractor.standardizer.mean.numpy(), stats["input_mean"], rtol=1e-4)
    np.testing.assert_allclose(
        torch.sqrt(extractor.standardizer.var).numpy(), stats["input_std"], rtol=1e-3
    )
    extractor.eval()
    before = extractor.standardizer.mean.clone()
    extractor(torch.full((4, 2), 1000.0))
    torch.testing.assert_close(extractor.standardizer.mean, before)


def test_collapse_is_diagnosed_and_warned():
    extractor = TransMask(box(5), standardize="none")
    with torch.no_grad():
        extractor.mask_logits.weight.zero_()
        extractor.mask_logits.weight[:, 2] = 1.0  # x logit_scale = 30: every row picks column 2
    diagnostics = extractor.collapse_diagnostics()
    assert diagnostics.collapsed
    assert diagnostics.distinct_columns == 1
    assert diagnostics.effective_rank < 1.5
    with pytest.warns(MaskCollapseWarning, match="has collapsed"):
        extractor.importance()
    healthy = collapse_diagnostics(np.eye(5))
    assert not healthy.collapsed
    assert healthy.effective_rank == pytest.approx(5.0)
    assert healthy.distinct_columns == 5


def test_plot_mask_writes_a_png_labelled_by_group(tmp_path):
    layout = StateLayout.from_sizes([("robot", 3, True), ("distractor_0", 4, False)])
    extractor = TransMask(box(7), state_layout=layout.to_dict())
    path = plot_mask(extractor, tmp_path / "mask.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert path.stat().st_size > 5000
    assert not list(tmp_path.glob(".*.tmp"))
    with pytest.raises(ValueError, match="layout describes 7 elements but the mask has n=3"):
        plot_mask(torch.eye(3), tmp_path / "bad.png", layout=layout)


# --- SB3 and imitation integration ------------------------------------------------------------


def _actor_extractor(model):
    """PPO shares one extractor; SAC and TD3 give the actor its own."""
    policy = model.policy
    return (
        policy.features_extractor
        if isinstance(policy, ActorCriticPolicy)
        else policy.actor.features_extractor
    )


@pytest.mark.parametrize("algorithm", [PPO, SAC, TD3])
def test_sb3_algorithms_train_save_and_load_to_the_same_actions(algorithm, tmp_path):
    env = gym.make("Pendulum-v1")
    kwargs = {"n_steps": 64, "batch_size": 32} if algorithm is PPO else {"learning_starts": 32}
    model = algorithm(
        "MlpPolicy",
        env,
        seed=0,
        policy_kwargs=dict(
            features_extractor_class=TransMask,
            features_extractor_kwargs=dict(normalization="sparsemax"),
            net_arch=[32, 32],
        ),
        **kwargs,
    )
    before = _actor_extractor(model).mask().detach().clone()
    model.learn(total_timesteps=128)
    extractor = _actor_extractor(model)
    assert isinstance(extractor, TransMask)
    assert not torch.allclose(extractor.mask().detach(), before), "the mask did not train"
    model.save(tmp_path / "model")
    loaded = algorithm.load(tmp_path / "model", device="cpu")
    obs = np.stack([env.observation_space.sample() for _ in range(16)])
    np.testing.assert_array_equal(
        model.predict(obs, deterministic=True)[0], loaded.predict(obs, deterministic=True)[0]
    )
    torch.testing.assert_close(_actor_extractor(loaded).mask(), extractor.mask())
    env.close()


def test_imitation_bc_policy_saves_and_loads_to_the_same_actions(tmp_path):
    task = make_causal_confusion_task(seed=1, n_train=512, n_test=64)
    stats = fit_standardization(task.train_obs)
    trainer = bc_trainer(
        task.train_obs, task.train_acts, TransMask, dict(standardize="fixed", **stats)
    )
    trainer.train(n_epochs=1, progress_bar=False, log_interval=10**9)
    trainer.policy.save(tmp_path / "policy.zip")
    loaded = ActorCriticPolicy.load(tmp_path / "policy.zip", device="cpu")
    np.testing.assert_array_equal(
        deterministic_actions(trainer.policy, task.test_obs),
        deterministic_actions(loaded, task.test_obs),
    )
    assert loaded.features_extractor.standardizer.mode == "fixed"


# --- evidence that it works -------------------------------------------------------------------


def _bc_shifted_mse(extractor_class, kwargs, task, epochs=20):
    trainer = bc_trainer(task.train_obs, task.train_acts, extractor_class, kwargs)
    trainer.train(n_epochs=epochs, progress_bar=False, log_interval=10**9)
    predicted = deterministic_actions(trainer.policy, task.test_obs)
    return float(np.mean((predicted - task.test_acts) ** 2)), trainer.policy.features_extractor


@pytest.fixture(scope="module")
def confusion_task():
    return make_causal_confusion_task(seed=0, n_train=2000, n_test=1000)


@pytest.fixture(scope="module")
def flatten_shifted_mse(confusion_task):
    mse, _ = _bc_shifted_mse(FlattenExtractor, {}, confusion_task)
    return mse


@pytest.mark.parametrize(
    ("normalization", "row_scale", "rows_per_element", "column_scale"),
    [
        ("sparsemax", "l2", 3, "phased-count"),  # the default before the dev-task re-check
        pytest.param("sparsemax", "l2", 3, "none", marks=pytest.mark.slow),
        ("sparsemax", "l2", 1, "none"),  # one row per element: sparsemax's exact zeros
        pytest.param("sparsemax", "none", 1, "none", marks=pytest.mark.slow),
        ("softmax", "none", 1, "none"),  # the paper's, the default
    ],
)
# Two ablations are experiments (3-5 CPU-s each) and run with -m slow; the scales they switch off
# keep their tiny default-run tests in test_row_scale.py (row_scale "none" against "l2",
# column_scale "none" against "phased-count").
def test_bc_with_transmask_ignores_confounders_and_survives_the_shift(
    normalization, row_scale, rows_per_element, column_scale, confusion_task, flatten_shifted_mse
):
    kwargs = {
        "normalization": normalization,
        "row_scale": row_scale,
        "rows_per_element": rows_per_element,
        "column_scale": column_scale,
    }
    mse, extractor = _bc_shifted_mse(TransMask, kwargs, confusion_task)
    importance = extractor.importance()
    relevant = confusion_task.layout.relevant_mask()
    assert importance_auroc(importance, relevant) >= 0.95
    assert mse * 5 <= flatten_shifted_mse, (mse, flatten_shifted_mse)
    assert not extractor.collapse_diagnostics().collapsed
    if normalization == "sparsemax" and rows_per_element == 1:
        exactly_zero = int((importance[~relevant] == 0.0).sum())
        assert exactly_zero > (~relevant).sum() / 2, importance
    if rows_per_element > 1:
        # Three times the rows leave a little mass on more irrelevant columns in these 20
        # epochs, but far below every relevant one.
        assert importance[~relevant].max() * 3 < importance[relevant].min(), importance


def test_gradients_reaching_irrelevant_columns_are_smaller_early_in_training(confusion_task):
    trainer = bc_trainer(confusion_task.train_obs, confusion_task.train_acts, TransMask)
    policy, extractor = trainer.policy, trainer.policy.features_extractor
    relevant = confusion_task.layout.relevant_mask()
    obs = torch.as_tensor(confusion_task.train_obs)
    acts = torch.as_tensor(confusion_task.train_acts)
    relevant_norms, irrelevant_norms = [], []
    for batch in range(4):
        rows = slice(batch * 500, (batch + 1) * 500)
        mask = extractor.mask()
        mask.retain_grad()
        latent_pi = policy.mlp_extractor.forward_actor(extractor.standardizer(obs[rows]) @ mask.T)
        predicted = policy.action_net(latent_pi)
        loss = 0.5 * ((predicted - acts[rows]) ** 2).sum(dim=1).mean()
        loss.backward()
        column_norms = mask.grad.norm(dim=0).numpy()
        relevant_norms.append(column_norms[relevant].mean())
        irrelevant_norms.append(column_norms[~relevant].mean())
        policy.optimizer.zero_grad()
    assert np.mean(irrelevant_norms) < np.mean(relevant_norms)
    assert all(i < r for i, r in zip(irrelevant_norms, relevant_norms, strict=True))


@pytest.mark.parametrize("standardize", ["fixed", "running", "none"])
def test_fused_rollout_path_matches_the_autograd_path(standardize):
    stats = fit_standardization(np.random.default_rng(0).normal(3.0, 2.0, size=(100, 6)))
    extractor = TransMask(box(6), standardize=standardize, init_std=1.0, **stats)
    extractor.eval()
    obs = torch.randn(9, 6) * 4 + 2
    reference = extractor(obs).detach()
    with torch.no_grad():
        fused = extractor(obs)
        assert extractor._affine_cache is not None
    torch.testing.assert_close(fused, reference)
    # The cache follows a parameter update.
    with torch.no_grad():
        extractor.mask_logits.weight[:, 0].add_(0.1)
        updated = extractor(obs)
    torch.testing.assert_close(updated, extractor(obs).detach())
    assert not torch.allclose(updated, fused)
