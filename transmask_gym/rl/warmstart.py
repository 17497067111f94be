"""Warm start from behaviour cloning: a BC run's mask (and actor) in an RL policy.

- :func:`load_bc_run`: a BC run directory, checked against the RL scene (scene id, state size).
- :func:`warm_extractor_kwargs`: the BC extractor's keywords (normaliser, statistics, layout).
- :func:`apply_warm_start`: copies the mask into every extractor, freezes it if asked, and
  optionally copies the BC actor MLP.

Standardisation. A BC run standardises with the demonstrations' mean and standard deviation
(``standardize="fixed"``); the mask was learnt on that input, so the RL extractor takes the same
fixed statistics (never the RL warm-up's): the mask then sees what it was trained on.

Frozen. :meth:`~transmask_gym.TransMask.freeze_mask` turns the mask's parameters into buffers in
the actor's, the critic's and the target networks' extractors alike (see
:mod:`~transmask_gym.rl.algorithms`), so no optimiser and no Polyak update can touch it: the
mask stays bit-identical through RL updates. A model saved and loaded again (``SAC.load``) has
trainable mask parameters again; call ``freeze_mask`` on its extractors before training it on.

Actor. ``warm_policy=True`` copies the Linear layers of the BC actor (``mlp_extractor.policy_net``
and the tanh-bounded ``action_net``) into the RL actor: SAC's ``latent_pi`` + ``mu`` (SAC's
deterministic action is ``tanh(mu)``, the same function as BC's), TD3's ``mu`` (ending in tanh)
and its target, PPO's ``policy_net`` + ``action_net`` (PPO has no tanh: its mean is unbounded and
clipped). The widths must match (``net_arch``).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import torch
from gymnasium import spaces
from stable_baselines3.common.base_class import BaseAlgorithm

from transmask_gym.masking import TransMask
from transmask_gym.rl.algorithms import policy_extractors
from transmask_gym.training.bc_train import TrainedPolicy

__all__ = ["apply_warm_start", "load_bc_run", "warm_extractor_kwargs"]


def load_bc_run(directory: str, scene: str, observation_space: spaces.Space) -> TrainedPolicy:
    """Loads a BC run and checks that it fits the RL scene.

    Raises:
        FileNotFoundError: If ``directory`` is not a BC run directory.
        ValueError: If the run was trained on another scene, another state size, or without a
            mask.
    """
    trained = TrainedPolicy.load(directory)
    if trained.metadata.get("scene") != scene:
        raise ValueError(
            f"The BC run {directory} was trained on {trained.metadata.get('scene')}, not {scene}; "
            "warm-start from a run of the same scene."
        )
    expected = trained.policy.observation_space.shape
    if expected != observation_space.shape:
        raise ValueError(
            f"The BC run {directory} has states of shape {expected} but {scene} with these "
            f"keywords gives {observation_space.shape}: use the distractor count it was trained "
            "with."
        )
    if not isinstance(trained.policy.features_extractor, TransMask):
        raise ValueError(
            f"The BC run {directory} used method {trained.method!r}, which has no mask to load; "
            "warm-start from a transmask run."
        )
    return trained


def warm_extractor_kwargs(trained: TrainedPolicy) -> dict[str, Any]:
    """The BC extractor's keywords: normaliser, fixed demo statistics and layout (plain data)."""
    return dict(trained.policy.features_extractor_kwargs)


def _linears(modules: Iterable[torch.nn.Module]) -> list[torch.nn.Linear]:
    return [
        layer
        for module in modules
        for layer in module.modules()
        if isinstance(layer, torch.nn.Linear)
    ]


def _actor_targets(model: BaseAlgorithm) -> list[list[torch.nn.Module]]:
    policy: Any = model.policy
    if hasattr(policy, "actor") and hasattr(policy.actor, "latent_pi"):  # SAC
        return [[policy.actor.latent_pi, policy.actor.mu]]
    if hasattr(policy, "actor"):  # TD3
        return [[policy.actor.mu], [policy.actor_target.mu]]
    return [[policy.mlp_extractor.policy_net, policy.action_net]]  # PPO


def _copy_actor(trained: TrainedPolicy, model: BaseAlgorithm) -> None:
    bc: Any = trained.policy
    source = _linears([bc.mlp_extractor.policy_net, bc.action_net])
    for modules in _actor_targets(model):
        target = _linears(modules)
        shapes = [tuple(layer.weight.shape) for layer in source]
        if shapes != [tuple(layer.weight.shape) for layer in target]:
            raise ValueError(
                f"The BC actor's layers {shapes} do not match the RL actor's "
                f"{[tuple(layer.weight.shape) for layer in target]}: pass the BC run's net_arch "
                f"({trained.metadata['config'].get('net_arch')})."
            )
        with torch.no_grad():
            for dst, src in zip(target, source, strict=True):
                dst.weight.copy_(src.weight)
                dst.bias.copy_(src.bias)


def apply_warm_start(
    model: BaseAlgorithm, trained: TrainedPolicy, mask: str, warm_policy: bool
) -> None:
    """Puts the BC run's mask (and actor) into ``model``'s policy, in place.

    Args:
        model: An SB3 algorithm built with the BC extractor's keywords.
        trained: The BC run (:func:`load_bc_run`).
        mask: ``frozen`` (copied, then made constant), ``finetune`` (copied) or ``fresh``.
        warm_policy: Also copy the BC actor MLP.
    """
    source: Any = trained.policy.features_extractor
    state = {key: value.clone() for key, value in source.mask_logits.state_dict().items()}
    for extractor in policy_extractors(model.policy):
        if not isinstance(extractor, TransMask):
            raise TypeError(f"Expected TransMask extractors, got {type(extractor).__name__}.")
        if mask != "fresh":
            extractor.mask_logits.load_state_dict(state)
        if mask == "frozen":
            extractor.freeze_mask()
    if warm_policy:
        _copy_actor(trained, model)
