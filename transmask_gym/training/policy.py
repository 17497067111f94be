"""A method's extractor in front of a head: :func:`build_policy` (and the heads' re-exports).

- :func:`build_policy`: the untrained policy of a method (its extractor and keywords) and a head.
- :func:`prepare_representation`: runs the method's ``pretrain`` on the policy's training
  extractor and freezes it where the method says so (every head's trainer calls it).
- Re-exported from :mod:`transmask_gym.policies` for existing imports: :data:`HEADS`,
  :func:`check_head`, :class:`TanhActorCriticPolicy`, :data:`DEFAULT_NET_ARCH`.

This is where methods meet heads: the head gets the extractor class and keywords only, so it
never knows which method made ``z``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from gymnasium import spaces
from stable_baselines3.common.policies import BasePolicy

from transmask_gym.baselines.protocol import training_extractor
from transmask_gym.policies import HEADS, check_head, get_head
from transmask_gym.policies.mlp import DEFAULT_NET_ARCH, TanhActorCriticPolicy
from transmask_gym.training.methods import MethodSpec, extractor_kwargs

__all__ = [
    "DEFAULT_NET_ARCH",
    "HEADS",
    "TanhActorCriticPolicy",
    "build_policy",
    "check_head",
    "prepare_representation",
]


def build_policy(
    method: MethodSpec,
    head: str,
    observation_space: spaces.Space,
    action_space: spaces.Space,
    standardization: Mapping[str, Any],
    state_layout: Mapping[str, Any] | None = None,
    net_arch: Sequence[int] = DEFAULT_NET_ARCH,
    activation: str = "relu",
    head_kwargs: Mapping[str, Any] | None = None,
    method_kwargs: Mapping[str, Any] | None = None,
) -> BasePolicy:
    """Builds the untrained policy of ``method`` with ``head``.

    Args:
        method: From :func:`~transmask_gym.training.methods.get_method`.
        head: A name in :data:`HEADS`.
        observation_space: The scene's flat Box observation space.
        action_space: The scene's Box action space.
        standardization: Input statistics for the extractor (``input_mean`` / ``input_std``).
        state_layout: ``StateLayout.to_dict()`` of the scene (for the mask's read-out).
        net_arch: Hidden widths of the MLP head.
        activation: ``relu`` or ``tanh`` between the MLP head's hidden layers.
        head_kwargs: Options of heads that have an options dataclass (e.g. ``dp``).
        method_kwargs: Options of methods that have an options dataclass (e.g. ``stg``).

    Raises:
        ValueError: For bad options, or a method that does not work with ``head``.
    """
    method.check_head(head)
    spec = get_head(head)
    options: Mapping[str, Any]
    if spec.options is None:
        spec.parse_options(head_kwargs or {})
        options = {"net_arch": tuple(net_arch), "activation": activation}
    else:
        options = dict(head_kwargs or {})
    return spec.builder()(
        method.extractor_class(),
        extractor_kwargs(method, standardization, state_layout, method_kwargs),
        observation_space,
        action_space,
        options,
    )


def prepare_representation(method: MethodSpec, policy: BasePolicy, demos: Any, config: Any) -> None:
    """Runs the method's ``pretrain`` on the policy's extractor, then freezes it if ``frozen``.

    Does nothing for a method without ``pretrain``; the heads' trainers call it before the
    head's training.

    Args:
        method: The method.
        policy: The untrained policy (its :func:`training_extractor` is pre-trained).
        demos: The demonstrations (a :class:`~transmask_gym.data.DemoSet`).
        config: The ``TrainConfig``.
    """
    pretrain = method.pretrain_function()
    if pretrain is None:
        return
    extractor = training_extractor(policy)
    pretrain(extractor, demos, config)
    if method.frozen:
        extractor.requires_grad_(False)
