"""The Meta-World expert: Meta-World's own scripted policy, fed with the true target and goal.

- :class:`MetaWorldExpert`: maps one scene observation to one action.
- :func:`make_metaworld_expert`: the expert of a Meta-World TransMask scene.
- :func:`native_from_privileged`: rebuilds Meta-World's 39-d observation from the privileged one.

For the privileged observation the expert rebuilds Meta-World's layout from the ``robot``,
``target_pose`` (and, where the task has one, ``object2_pose``) and ``goal`` groups (the other
elements: zero padding and the previous frame, which the scripted policies parse but never use)
and calls the scripted policy; it never reads a distractor. It is a pure function of the
observation, so it works inside vectorised environments. For the native observation the policy is
called directly.

Example:
    >>> import gymnasium, transmask_gym
    >>> env = gymnasium.make("TransMask/metaworld-push-v0", distractors=1)
    >>> expert = transmask_gym.make_expert(env)
    >>> obs, _ = env.reset(seed=0)
    >>> action = expert(obs)
    >>> action.dtype, env.action_space.contains(action)
    (dtype('float32'), True)
    >>> env.close()
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np

from transmask_gym._optional import import_optional
from transmask_gym.layout import StateLayout
from transmask_gym.noise import quiet_metaworld_policies
from transmask_gym.scenes.metaworld.state import (
    NATIVE_GOAL,
    NATIVE_GRIPPER,
    NATIVE_HAND,
    NATIVE_SECOND_POSE,
    NATIVE_SIZE,
    NATIVE_TARGET_POS,
    NATIVE_TARGET_QUAT,
)

__all__ = ["MetaWorldExpert", "make_metaworld_expert", "native_from_privileged"]


def native_from_privileged(observation: np.ndarray, layout: StateLayout) -> np.ndarray:
    """Meta-World's 39-d observation with the scene's robot, target and goal (float64).

    Args:
        observation: A privileged observation of a Meta-World scene.
        layout: The scene's state layout.

    Returns:
        The native observation; the target quaternion keeps the scene's (w, x, y, z) order
        (Meta-World's policies ignore it), a second object's pose (range tasks with two objects)
        fills its slots, and the unused elements are zero.
    """
    state = np.asarray(observation, dtype=np.float64)
    robot = state[layout.group("robot").slice]
    target = state[layout.group("target_pose").slice]
    native = np.zeros(NATIVE_SIZE, dtype=np.float64)
    native[NATIVE_HAND] = robot[:3]
    native[NATIVE_GRIPPER] = robot[3:4]
    native[NATIVE_TARGET_POS] = target[:3]
    native[NATIVE_TARGET_QUAT] = target[3:7]
    if "object2_pose" in layout.names:
        native[NATIVE_SECOND_POSE] = state[layout.group("object2_pose").slice]
    native[NATIVE_GOAL] = state[layout.group("goal").slice]
    return native


class MetaWorldExpert:
    """Meta-World's scripted policy for one scene.

    Args:
        policy: An instance of the task's ``metaworld.policies`` class.
        layout: The scene's state layout for privileged observations; ``None`` for native ones.
        action_space: The scene's action space (actions are clipped into it).
    """

    def __init__(
        self, policy: Any, layout: StateLayout | None, action_space: gymnasium.spaces.Box
    ) -> None:
        self.policy = policy
        self.layout = layout
        self._low = np.asarray(action_space.low, dtype=np.float32)
        self._high = np.asarray(action_space.high, dtype=np.float32)

    def __call__(self, observation: np.ndarray) -> np.ndarray:
        """The scripted policy's action for one observation, float32 within the action space."""
        if self.layout is None:
            native = np.asarray(observation, dtype=np.float64)
        else:
            native = native_from_privileged(observation, self.layout)
        action = np.asarray(self.policy.get_action(native), dtype=np.float32)
        return np.clip(action, self._low, self._high)

    def reset(self) -> None:
        """Meta-World's scripted policies keep no episode state: nothing to forget."""


def make_metaworld_expert(env: gymnasium.Env) -> MetaWorldExpert:
    """The scripted expert of a Meta-World TransMask scene.

    Args:
        env: A scene made by ``gymnasium.make("TransMask/metaworld-...")`` (wrappers are fine).

    Returns:
        The expert for that scene's task and observation mode.

    Raises:
        TypeError: If ``env`` is not a Meta-World scene.
    """
    try:
        task = env.get_wrapper_attr("task")
        options = env.get_wrapper_attr("options")
        layout = env.get_wrapper_attr("state_layout")
    except AttributeError as error:
        raise TypeError(
            f"make_metaworld_expert needs a Meta-World TransMask scene, got {env!r}."
        ) from error
    quiet_metaworld_policies()  # its policies warn on every saturated action
    policies = import_optional(
        "metaworld.policies", extra="metaworld", purpose="The Meta-World experts"
    )

    policy_class: Any = (
        policies.ENV_POLICY_MAP[task.name]
        if task.policy is None
        else getattr(policies, task.policy)
    )
    policy = policy_class()
    action_space = env.action_space
    if not isinstance(action_space, gymnasium.spaces.Box):
        raise TypeError(f"Expected a Box action space, actual type: {type(action_space).__name__}.")
    return MetaWorldExpert(
        policy, layout if options.obs_mode == "privileged" else None, action_space
    )
