"""Policy heads: an SB3 ``ActorCriticPolicy`` with tanh-bounded actions, and the heads registry.

- :class:`TanhActorCriticPolicy`: ``ActorCriticPolicy`` whose action mean passes through ``tanh``.
- :data:`HEADS`: head name to builder (``mlp`` for now; a diffusion head comes later).
- :func:`build_policy`: the policy of a method and head for given spaces and demo statistics.

Why a subclass: SB3's ``squash_output=True`` is only allowed with gSDE, so the paper's tanh output
is added here as ``action_net = Sequential(Linear, Tanh)``. The mean (the deterministic action,
which the MSE loss trains and evaluation uses) lies in ``[-1, 1]``; ``predict`` maps it to the
action space's bounds with SB3's ``unscale_action`` (the identity for the scenes' ``[-1, 1]``
spaces), and training targets are mapped the other way with ``scale_action``. The class round-trips
through ``TanhActorCriticPolicy.load`` (``bc.reconstruct_policy`` fails on torch >= 2.6).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import torch
from gymnasium import spaces
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.type_aliases import Schedule

from transmask_gym.training.methods import MethodSpec, extractor_kwargs

__all__ = ["DEFAULT_NET_ARCH", "HEADS", "TanhActorCriticPolicy", "build_policy", "check_head"]

DEFAULT_NET_ARCH: tuple[int, ...] = (256, 256)


class TanhActorCriticPolicy(ActorCriticPolicy):
    """An ``ActorCriticPolicy`` whose action mean is ``tanh``-bounded to ``[-1, 1]``.

    Accepts every ``ActorCriticPolicy`` argument; ``use_sde`` must stay false. ``predict``
    rescales the bounded mean to the action space (``squash_output`` is reported true).
    """

    def _build(self, lr_schedule: Schedule) -> None:
        super()._build(lr_schedule)
        self.action_net = torch.nn.Sequential(self.action_net, torch.nn.Tanh())
        self.optimizer = self.optimizer_class(  # type: ignore[call-arg]
            self.parameters(), lr=lr_schedule(1), **self.optimizer_kwargs
        )

    @property
    def squash_output(self) -> bool:
        """Actions are bounded by tanh, so ``predict`` unscales instead of clipping."""
        return True


def _lr_never_used(_: float) -> float:
    # imitation's BC builds its own optimizer; this large rate makes any accidental use obvious.
    return float(torch.finfo(torch.float32).max)


def _build_mlp(
    method: MethodSpec,
    observation_space: spaces.Space,
    action_space: spaces.Space,
    standardization: Mapping[str, Any],
    state_layout: Mapping[str, Any] | None,
    net_arch: Sequence[int],
    activation: str,
) -> ActorCriticPolicy:
    if not isinstance(action_space, spaces.Box):
        raise TypeError(
            f"The mlp head needs a continuous Box action space, got {type(action_space).__name__}."
        )
    activations: dict[str, type[torch.nn.Module]] = {"relu": torch.nn.ReLU, "tanh": torch.nn.Tanh}
    if activation not in activations:
        raise ValueError(f"Unknown activation {activation!r}; choose one of {sorted(activations)}.")
    return TanhActorCriticPolicy(
        observation_space=observation_space,
        action_space=action_space,
        lr_schedule=_lr_never_used,
        net_arch={"pi": list(net_arch), "vf": []},
        activation_fn=activations[activation],
        features_extractor_class=method.extractor_class(),
        features_extractor_kwargs=extractor_kwargs(method, standardization, state_layout),
    )


HEADS: dict[str, Callable[..., ActorCriticPolicy]] = {"mlp": _build_mlp}


def check_head(head: str) -> None:
    """Raises ``ValueError`` listing the known heads when ``head`` is not one of them."""
    if head not in HEADS:
        raise ValueError(f"Unknown head {head!r}; known heads: {sorted(HEADS)}.")


def build_policy(
    method: MethodSpec,
    head: str,
    observation_space: spaces.Space,
    action_space: spaces.Space,
    standardization: Mapping[str, Any],
    state_layout: Mapping[str, Any] | None = None,
    net_arch: Sequence[int] = DEFAULT_NET_ARCH,
    activation: str = "relu",
) -> ActorCriticPolicy:
    """Builds the untrained policy of ``method`` with ``head``.

    Args:
        method: From :func:`~transmask_gym.training.methods.get_method`.
        head: A name in :data:`HEADS`.
        observation_space: The scene's flat Box observation space.
        action_space: The scene's Box action space.
        standardization: ``fit_standardization`` of the demonstrations' observations.
        state_layout: ``StateLayout.to_dict()`` of the scene (for the mask's read-out).
        net_arch: Hidden widths of the policy MLP.
        activation: ``relu`` or ``tanh`` between hidden layers.
    """
    check_head(head)
    return HEADS[head](
        method, observation_space, action_space, standardization, state_layout, net_arch, activation
    )
