"""The RL algorithms registry and where each algorithm's policy keeps its features extractors.

- :class:`AlgorithmSpec`: one SB3 algorithm (class path, the action spaces it accepts; data).
- :data:`ALGORITHMS`: ``ppo``, ``sac``, ``td3``.
- :func:`get_algorithm`: looks a name up; an unknown name lists the known ones.
- :func:`check_action_space`: a clear error when an algorithm does not fit the action space.
- :func:`policy_extractors`: every features extractor of a policy (actor, critic, targets).
- :func:`acting_extractor`: the extractor whose features the policy acts on.

Where the extractors are. PPO's ``ActorCriticPolicy`` shares one extractor between the actor and
the value function (``share_features_extractor=True``, SB3's default). SAC and TD3 build one for
the actor, one for the critic (``share_features_extractor=False``, their default) and one for each
target network (TD3: actor target and critic target; SAC: critic target), so a TransMask appears
up to four times. Loading or freezing a mask must reach all of them; the actor's is the one that
acts, and the one the read-out, the heat-map and :class:`~transmask_gym.rl.MaskObservation` use.

Example:
    >>> get_algorithm("sac").off_policy
    True
    >>> from gymnasium import spaces
    >>> check_action_space(get_algorithm("sac"), spaces.Discrete(3))
    Traceback (most recent call last):
    ...
    ValueError: sac needs a continuous Box action space, but the scene has Discrete; use ppo.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Any

from gymnasium import spaces
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

__all__ = [
    "ALGORITHMS",
    "AlgorithmSpec",
    "acting_extractor",
    "check_action_space",
    "get_algorithm",
    "policy_extractors",
]


@dataclass(frozen=True)
class AlgorithmSpec:
    """One SB3 algorithm.

    Attributes:
        name: Registry name.
        cls: ``"module:Class"`` of the SB3 algorithm.
        action_spaces: Names of the ``gymnasium.spaces`` classes it accepts.
        off_policy: Replay buffer and target networks (SAC, TD3) or on-policy rollouts (PPO).
    """

    name: str
    cls: str
    action_spaces: tuple[str, ...]
    off_policy: bool

    def algorithm_class(self) -> type[BaseAlgorithm]:
        """Imports and returns the algorithm class."""
        module_name, _, class_name = self.cls.partition(":")
        algorithm: type[BaseAlgorithm] = getattr(importlib.import_module(module_name), class_name)
        return algorithm


ALGORITHMS: dict[str, AlgorithmSpec] = {
    spec.name: spec
    for spec in (
        AlgorithmSpec(
            "ppo",
            "stable_baselines3:PPO",
            ("Box", "Discrete", "MultiDiscrete", "MultiBinary"),
            False,
        ),
        AlgorithmSpec("sac", "stable_baselines3:SAC", ("Box",), True),
        AlgorithmSpec("td3", "stable_baselines3:TD3", ("Box",), True),
    )
}


def get_algorithm(name: str) -> AlgorithmSpec:
    """The algorithm called ``name``.

    Raises:
        ValueError: For an unknown name; the message lists the known ones.
    """
    if name not in ALGORITHMS:
        raise ValueError(f"Unknown algorithm {name!r}; known algorithms: {sorted(ALGORITHMS)}.")
    return ALGORITHMS[name]


def check_action_space(spec: AlgorithmSpec, action_space: spaces.Space) -> None:
    """Raises ``ValueError`` when ``spec`` cannot act in ``action_space``, naming one that can."""
    kind = type(action_space).__name__
    if kind in spec.action_spaces:
        return
    fitting = [name for name, other in ALGORITHMS.items() if kind in other.action_spaces]
    hint = f"use {' or '.join(fitting)}" if fitting else "no registered algorithm fits it"
    needs = "a continuous Box" if spec.action_spaces == ("Box",) else f"one of {spec.action_spaces}"
    raise ValueError(f"{spec.name} needs {needs} action space, but the scene has {kind}; {hint}.")


def _networks(policy: BasePolicy) -> list[Any]:
    names = ("actor", "actor_target", "critic", "critic_target")
    found = [getattr(policy, name) for name in names if getattr(policy, name, None) is not None]
    return found or [policy]


def policy_extractors(policy: BasePolicy) -> list[BaseFeaturesExtractor]:
    """Every distinct features extractor of ``policy``, the acting one first."""
    extractors: list[BaseFeaturesExtractor] = []
    for network in _networks(policy):
        for name in ("features_extractor", "pi_features_extractor", "vf_features_extractor"):
            extractor = getattr(network, name, None)
            if extractor is not None and all(extractor is not seen for seen in extractors):
                extractors.append(extractor)
    return extractors


def acting_extractor(policy: BasePolicy) -> BaseFeaturesExtractor:
    """The extractor whose features the policy's actions are computed from."""
    actor = getattr(policy, "actor", None)
    if actor is not None:
        extractor: BaseFeaturesExtractor = actor.features_extractor
        return extractor
    pi = getattr(policy, "pi_features_extractor", None)
    return pi if pi is not None else policy.features_extractor
