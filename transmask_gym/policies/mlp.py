"""The MLP head: an SB3 ``ActorCriticPolicy`` with tanh-bounded actions.

- :class:`TanhActorCriticPolicy`: ``ActorCriticPolicy`` whose action mean passes through ``tanh``.
- :func:`build_mlp_policy`: the head's builder for the heads registry.
- :data:`DEFAULT_NET_ARCH`, :data:`ACTIVATIONS`.

Why a subclass: SB3's ``squash_output=True`` is only allowed with gSDE, so the paper's tanh output
is added here as ``action_net = Sequential(Linear, Tanh)``. The mean (the deterministic action,
which the MSE loss trains and evaluation uses) lies in ``[-1, 1]``; ``predict`` maps it to the
action space's bounds with SB3's ``unscale_action`` (the identity for the scenes' ``[-1, 1]``
spaces), and training targets are mapped the other way with ``scale_action``. The class round-trips
through ``TanhActorCriticPolicy.load`` (``bc.reconstruct_policy`` fails on torch >= 2.6), which
refuses a checkpoint of another head.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import torch
from gymnasium import spaces
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from stable_baselines3.common.type_aliases import Schedule

from transmask_gym.policies.checkpoint import HeadCheckpointMixin

__all__ = ["ACTIVATIONS", "DEFAULT_NET_ARCH", "TanhActorCriticPolicy", "build_mlp_policy"]

DEFAULT_NET_ARCH: tuple[int, ...] = (256, 256)
ACTIVATIONS: dict[str, type[torch.nn.Module]] = {"relu": torch.nn.ReLU, "tanh": torch.nn.Tanh}


class TanhActorCriticPolicy(HeadCheckpointMixin, ActorCriticPolicy):
    """An ``ActorCriticPolicy`` whose action mean is ``tanh``-bounded to ``[-1, 1]``.

    Accepts every ``ActorCriticPolicy`` argument; ``use_sde`` must stay false. ``predict``
    rescales the bounded mean to the action space (``squash_output`` is reported true).
    """

    head_name = "mlp"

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


def build_mlp_policy(
    extractor_class: type[BaseFeaturesExtractor],
    extractor_kwargs: Mapping[str, Any],
    observation_space: spaces.Space,
    action_space: spaces.Space,
    options: Mapping[str, Any],
) -> TanhActorCriticPolicy:
    """The untrained MLP head behind ``extractor_class``.

    Args:
        extractor_class: The method's features extractor.
        extractor_kwargs: Its keywords (plain data, saved with the policy).
        observation_space: The scene's flat Box observation space.
        action_space: The scene's Box action space.
        options: ``net_arch`` (hidden widths) and ``activation`` (``relu`` or ``tanh``).

    Raises:
        TypeError: If the action space is not a ``Box``.
        ValueError: For an unknown activation.
    """
    if not isinstance(action_space, spaces.Box):
        raise TypeError(
            f"The mlp head needs a continuous Box action space, got {type(action_space).__name__}."
        )
    net_arch = list(options.get("net_arch", DEFAULT_NET_ARCH))
    activation = str(options.get("activation", "relu"))
    if activation not in ACTIVATIONS:
        raise ValueError(f"Unknown activation {activation!r}; choose one of {sorted(ACTIVATIONS)}.")
    return TanhActorCriticPolicy(
        observation_space=observation_space,
        action_space=action_space,
        lr_schedule=_lr_never_used,
        net_arch={"pi": net_arch, "vf": []},
        activation_fn=ACTIVATIONS[activation],
        features_extractor_class=extractor_class,
        features_extractor_kwargs=dict(extractor_kwargs),
    )
