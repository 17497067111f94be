"""Scripted experts, one factory per simulator.

- :class:`Expert`: the protocol: ``expert(obs) -> action``, and ``reset()`` at episode start.
- :func:`make_expert`: the expert for a TransMask scene, looked up by the scene's simulator.

The factory modules (``transmask_gym.experts.<simulator>``) are imported only when used.

On a visual scene (``obs_mode="visual"`` / ``"boxes"``) the expert is made for the privileged
scene inside the :class:`~transmask_gym.observations.VisualObservation` wrapper and acts on its
:attr:`~transmask_gym.observations.VisualObservation.privileged_observation`: the demonstrations
record the visual state, the expert still reads the true object poses.
"""

from __future__ import annotations

import importlib
from typing import Protocol, runtime_checkable

import gymnasium
import numpy as np

from transmask_gym.observations.wrapper import VisualObservation, find_visual_wrapper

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
    visual = find_visual_wrapper(env)
    if visual is not None:
        return _PrivilegedExpert(factory(visual.env), visual)
    expert: Expert = factory(env)
    return expert


class _PrivilegedExpert:
    """An expert of the privileged scene that acts in a visual scene (reads its true state)."""

    def __init__(self, expert: Expert, visual: VisualObservation) -> None:
        self._expert = expert
        self._visual = visual

    def __call__(self, observation: np.ndarray) -> np.ndarray:
        """The action for the privileged state behind the visual ``observation``."""
        privileged = self._visual.privileged_observation
        if privileged is None:
            raise RuntimeError("Reset the visual scene before asking its expert for an action.")
        return self._expert(privileged)

    def reset(self) -> None:
        """Resets the wrapped expert."""
        self._expert.reset()
