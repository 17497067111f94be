"""A method's extractor in front of a head: :func:`build_policy` (and the heads' re-exports).

- :func:`build_policy`: the untrained policy of a method (its extractor and keywords) and a head.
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

from transmask_gym.policies import HEADS, check_head, get_head
from transmask_gym.policies.mlp import DEFAULT_NET_ARCH, TanhActorCriticPolicy
from transmask_gym.training.methods import MethodSpec, extractor_kwargs

__all__ = ["DEFAULT_NET_ARCH", "HEADS", "TanhActorCriticPolicy", "build_policy", "check_head"]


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
    """
    spec = get_head(head)
    options: Mapping[str, Any]
    if spec.options is None:
        spec.parse_options(head_kwargs or {})
        options = {"net_arch": tuple(net_arch), "activation": activation}
    else:
        options = dict(head_kwargs or {})
    return spec.builder()(
        method.extractor_class(),
        extractor_kwargs(method, standardization, state_layout),
        observation_space,
        action_space,
        options,
    )
