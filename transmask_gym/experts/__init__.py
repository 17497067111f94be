"""Scripted experts, one factory per simulator.

- :class:`Expert`: the protocol: ``expert(obs) -> action``, and ``reset()`` at episode start.
- :func:`make_expert`: the expert for a TransMask scene, looked up by the scene's simulator.

The factory modules (``transmask_gym.experts.<simulator>``) are imported only when used.
"""

from __future__ import annotations

import importlib
from typing import Protocol, runtime_checkable

import gymnasium
import numpy as np

__all__ = ["EXPERT_FACTORIES", "Expert", "make_expert"]

EXPERT_FACTORIES: dict[str, str] = {
    "metaworld": "transmask_gym.experts.metaworld:make_metaworld_expert",
    "robosuite": "transmask_gym.experts.robosuite:make_robosuite_expert",
}


@runtime_checkable
class Expert(Protocol):
    """A scripted expert for one environment instance."""

    def __call__(self, observation: np.ndarray) -> np.ndarray:
        """Maps one observation of the environment to one action."""
        ...

    def reset(self) -> None:
        """Forgets episode state; call it after every ``env.reset``."""
        ...


def make_expert(env: gymnasium.Env) -> Expert:
    """Returns the scripted expert for a TransMask scene.

    Args:
        env: A scene made by ``gymnasium.make("TransMask/...")`` (wrappers are fine).

    Returns:
        A callable mapping one observation of ``env`` to one action.

    Raises:
        TypeError: If ``env`` is not a TransMask scene.
    """
    try:
        simulator = env.get_wrapper_attr("simulator")
    except AttributeError as error:
        raise TypeError(
            f"make_expert needs a TransMask scene (gymnasium.make('TransMask/...')), got {env!r}."
        ) from error
    if simulator not in EXPERT_FACTORIES:
        raise ValueError(
            f"No expert for simulator {simulator!r}; known simulators: {sorted(EXPERT_FACTORIES)}."
        )
    module_name, _, function_name = EXPERT_FACTORIES[simulator].partition(":")
    factory = getattr(importlib.import_module(module_name), function_name)
    expert: Expert = factory(env)
    return expert
