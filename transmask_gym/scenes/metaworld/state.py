"""The privileged state of a Meta-World scene: its layout and how it is read from the simulator.

- :func:`privileged_layout`: the :class:`~transmask_gym.layout.StateLayout` for N distractors.
- :func:`privileged_space`: the matching float32 ``Box``.
- :class:`PrivilegedState`: builds the vector from Meta-World's observation and ``MjData``.
- :data:`NATIVE_HAND`, :data:`NATIVE_GRIPPER`, :data:`NATIVE_TARGET_POS`,
  :data:`NATIVE_TARGET_QUAT`, :data:`NATIVE_SECOND_POSE`, :data:`NATIVE_GOAL`: slices of
  Meta-World's 39-d observation.

Layout (``14 + 7 N`` elements)::

    robot         hand xyz, gripper opening in [0, 1]            4   relevant
    target_pose   target position xyz + quaternion (w, x, y, z)  7   relevant (not for reach)
    distractor_i  position xyz + quaternion (w, x, y, z)         7   irrelevant, i = 0..N-1
    goal          goal xyz                                       3   relevant

The target position is Meta-World's own object position (for dial-turn: the point on the dial's
rim that the scripted policy pushes, which moves with the dial's angle); the quaternion is the
world orientation of the body the target's joint moves (for dial-turn: the rotating knob, so the
angle shows in it). Quaternions use MuJoCo's (w, x, y, z) order.

Range tasks (every other MT50 task) take both object poses from Meta-World's observation layout
(hand, gripper, object 1 pose, object 2 pose, goal): ``target_pose`` is object 1's position and
quaternion as Meta-World reports them, and tasks with a second object (its slots are zero
padding in the others) get a relevant ``object2_pose`` group after it (``21 + 7 N`` elements).

Example:
    >>> layout = privileged_layout(2)
    >>> layout.names
    ['robot', 'target_pose', 'distractor_0', 'distractor_1', 'goal']
    >>> layout.size, int(layout.relevant_mask().sum())
    (28, 14)
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from transmask_gym.layout import StateLayout

__all__ = [
    "NATIVE_GOAL",
    "NATIVE_GRIPPER",
    "NATIVE_HAND",
    "NATIVE_SECOND_POSE",
    "NATIVE_SIZE",
    "NATIVE_TARGET_POS",
    "NATIVE_TARGET_QUAT",
    "POSITION_BOUND",
    "PrivilegedState",
    "native_space",
    "privileged_layout",
    "privileged_space",
]

NATIVE_SIZE = 39
NATIVE_HAND = slice(0, 3)
NATIVE_GRIPPER = slice(3, 4)
NATIVE_TARGET_POS = slice(4, 7)
NATIVE_TARGET_QUAT = slice(7, 11)
NATIVE_SECOND_POSE = slice(11, 18)
NATIVE_GOAL = slice(36, 39)

_POSE = 7
POSITION_BOUND = 4.0
"""Bound (m) on every position coordinate: the floor plane's half size; obs are clipped to it."""
_HAND_LOW = (-0.525, 0.348, -0.0525)  # Meta-World's SawyerXYZEnv._HAND_SPACE, which clips it
_HAND_HIGH = (0.525, 1.025, 0.7)


def privileged_layout(
    distractors: int, target_relevant: bool = True, second_object: bool = False
) -> StateLayout:
    """The layout of the privileged state with ``distractors`` distractors.

    Args:
        distractors: Number of distractor groups.
        target_relevant: Whether ``target_pose`` is relevant (false for reach, whose task
            ignores Meta-World's object).
        second_object: Add the ``object2_pose`` group (range tasks with two objects).
    """
    sizes = [("robot", 4, True), ("target_pose", _POSE, bool(target_relevant))]
    if second_object:
        sizes.append(("object2_pose", _POSE, True))
    sizes += [(f"distractor_{i}", _POSE, False) for i in range(distractors)]
    sizes.append(("goal", 3, True))
    return StateLayout.from_sizes(sizes)


def privileged_space(layout: StateLayout) -> spaces.Box:
    """The float32 ``Box`` of the privileged state (positions within :data:`POSITION_BOUND`)."""
    low = np.full(layout.size, -POSITION_BOUND, dtype=np.float32)
    high = np.full(layout.size, POSITION_BOUND, dtype=np.float32)
    robot = layout.group("robot").slice
    low[robot] = (*_HAND_LOW, 0.0)
    high[robot] = (*_HAND_HIGH, 1.0)
    for group in layout.groups:
        if group.size == _POSE:
            low[group.slice.start + 3 : group.slice.stop] = -1.0
            high[group.slice.start + 3 : group.slice.stop] = 1.0
    return spaces.Box(low, high, dtype=np.float32)


def native_space(metaworld_space: spaces.Box) -> spaces.Box:
    """Meta-World's observation space as float32, its infinite bounds replaced by finite ones."""
    low = np.nan_to_num(metaworld_space.low, neginf=-POSITION_BOUND).astype(np.float32)
    high = np.nan_to_num(metaworld_space.high, posinf=POSITION_BOUND).astype(np.float32)
    return spaces.Box(low, high, dtype=np.float32)


class PrivilegedState:
    """Builds the privileged vector of one scene.

    Args:
        target_body: Body id whose orientation is the target's quaternion; ``None``: the
            quaternion of Meta-World's observation (range tasks).
        distractor_bodies: Body ids of the distractors, in layout order.
        target_relevant: Whether the layout marks ``target_pose`` relevant.
        second_object: Whether the state carries Meta-World's second object pose.
    """

    def __init__(
        self,
        target_body: int | None,
        distractor_bodies: list[int],
        target_relevant: bool = True,
        second_object: bool = False,
    ) -> None:
        self.layout = privileged_layout(len(distractor_bodies), target_relevant, second_object)
        self.space = privileged_space(self.layout)
        self._target_body = None if target_body is None else int(target_body)
        self._second = bool(second_object)
        self._distractors = np.asarray(distractor_bodies, dtype=np.int64)
        start = 18 if second_object else 11
        self._distractor_slice = slice(start, start + _POSE * len(distractor_bodies))

    def build(self, native: np.ndarray, data: Any) -> np.ndarray:
        """The privileged vector from Meta-World's 39-d observation and the simulator state.

        Args:
            native: Meta-World's observation (hand, gripper and target position, goal).
            data: The scene's ``MjData`` (for quaternions and distractor poses).

        Returns:
            float32 vector laid out as :attr:`layout`, clipped into :attr:`space` (which only
            matters for an object that fell off the floor).
        """
        out = np.empty(self.layout.size, dtype=np.float32)
        out[0:7] = native[0:7]
        if self._target_body is None:
            out[7:11] = native[NATIVE_TARGET_QUAT]
        else:
            out[7:11] = data.xquat[self._target_body]
        if self._second:
            out[11:18] = native[NATIVE_SECOND_POSE]
        if self._distractors.size:
            poses = np.concatenate(
                (data.xpos[self._distractors], data.xquat[self._distractors]), axis=1
            )
            out[self._distractor_slice] = poses.ravel()
        out[-3:] = native[NATIVE_GOAL]
        return np.clip(out, self.space.low, self.space.high, out=out)
