"""Waypoint experts for the robosuite scenes (OSC_POSE, Panda).

- :class:`RobosuiteWaypointExpert`: approach, grasp and lift / place / push, computed from the
  privileged observation alone: the phase is inferred from the state (where the cube is, whether
  the fingers hold it), so the expert keeps no memory and works unchanged in vectorised envs.
- :func:`make_robosuite_expert`: the expert for a ``TransMask/robosuite-*`` scene.

The expert reads the ``robot``, ``target_pose`` and ``goal`` groups of the scene's
:class:`~transmask_gym.layout.StateLayout` and never a distractor. Each step it picks a waypoint
for the end effector, a yaw that aligns the fingers with the cube's faces and a gripper command,
and turns them into a clipped proportional OSC_POSE delta.
"""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium
import numpy as np

from transmask_gym.layout import StateLayout

__all__ = ["ExpertGains", "RobosuiteWaypointExpert", "make_robosuite_expert"]

OPEN, CLOSE = -1.0, 1.0
_CUBE_WIDTH_MAX = 0.048  # finger opening when closed on the widest cube (0.044 m) plus margin
_CUBE_WIDTH_MIN = 0.025  # below this the fingers closed on nothing
_GRASP_OPENING = 0.062  # fingers open this wide (not fully, 0.08) to reach between neighbours
_STACK_CLEARANCE = 0.045  # A above B when resting: half sizes 0.02 + 0.025
_PUSH_CONTACT = 0.03  # end effector to cube centre when the closed fingers touch the cube
_PUSH_LEAD = 0.02  # how far ahead of the contact point the push waypoint lies
_PUSH_START = 0.06  # end effector to cube centre where the push starts (fingers clear it)


@dataclass(frozen=True)
class ExpertGains:
    """Controller constants of the waypoint expert.

    Attributes:
        position: Action per metre of end-effector position error.
        rotation: Action per radian of orientation error.
        hover: Height above the cube of the approach waypoint, metres.
        grasp_tolerance: xy distance to the cube under which the gripper descends, metres.
    """

    position: float = 12.0
    rotation: float = 2.0
    hover: float = 0.08
    grasp_tolerance: float = 0.008


def _quat_to_mat(quat: np.ndarray) -> np.ndarray:
    """Rotation matrix of a unit quaternion (scalar first)."""
    w, x, y, z = quat / np.linalg.norm(quat)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def _wrap_quarter(angle: float) -> float:
    """``angle`` modulo 90 degrees, in [-45, 45) degrees (a cube looks the same every 90)."""
    return float((angle + np.pi / 4) % (np.pi / 2) - np.pi / 4)


class RobosuiteWaypointExpert:
    """A stateless waypoint expert for one robosuite task.

    Args:
        task: ``"Lift"``, ``"Stack"`` or ``"Push"``.
        layout: The scene's privileged state layout.
        action_low: Lower bound of the action space.
        action_high: Upper bound of the action space.
        gains: Controller constants.
    """

    def __init__(
        self,
        task: str,
        layout: StateLayout,
        action_low: np.ndarray,
        action_high: np.ndarray,
        gains: ExpertGains | None = None,
    ) -> None:
        planners = {"Lift": self._lift, "Stack": self._stack, "Push": self._push}
        if task not in planners:
            raise ValueError(
                f"No robosuite expert for task {task!r}; known tasks: {list(planners)}."
            )
        self.task = task
        self._plan = planners[task]
        self._robot = layout.group("robot").slice
        self._target = layout.group("target_pose").slice
        self._goal = layout.group("goal").slice
        self._low = np.asarray(action_low, dtype=np.float32)
        self._high = np.asarray(action_high, dtype=np.float32)
        self.gains = gains or ExpertGains()

    def reset(self) -> None:
        """Nothing to forget: the expert's phase is a function of the observation."""

    def __call__(self, observation: np.ndarray) -> np.ndarray:
        """The action (float32, OSC_POSE deltas and gripper) for one observation, or a batch."""
        obs = np.asarray(observation, dtype=np.float64)
        if obs.ndim == 2:
            return np.stack([self(row) for row in obs])
        robot, target, goal = obs[self._robot], obs[self._target], obs[self._goal]
        eef, eef_rot = robot[:3], _quat_to_mat(robot[3:7])
        opening = float(robot[7] - robot[8])
        waypoint, yaw_error, gripper = self._plan(eef, eef_rot, opening, target, goal)
        # Keep the fingers pointing down (site z axis to world -z) and turn about world z.
        tilt = np.cross(eef_rot[:, 2], np.array([0.0, 0.0, -1.0]))
        rotation = tilt + np.array([0.0, 0.0, yaw_error])
        action = np.concatenate(
            [
                self.gains.position * (waypoint - eef),
                self.gains.rotation * rotation,
                [gripper],
            ]
        )
        return np.clip(action, self._low, self._high).astype(np.float32)

    # --- shared phases --------------------------------------------------------------------------
    @staticmethod
    def _holding(eef: np.ndarray, cube: np.ndarray, opening: float) -> bool:
        """The fingers are closed around the cube."""
        near = np.linalg.norm(cube[:2] - eef[:2]) < 0.02 and abs(cube[2] - eef[2]) < 0.025
        return bool(near and _CUBE_WIDTH_MIN < opening < _CUBE_WIDTH_MAX)

    def _grasp(
        self, eef: np.ndarray, eef_rot: np.ndarray, opening: float, cube: np.ndarray
    ) -> tuple[np.ndarray, float, float]:
        """Approach from above with open fingers aligned to the cube, descend, close."""
        position, quat = cube[:3], cube[3:7]
        w, x, y, z = quat
        cube_yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
        fingers_yaw = np.arctan2(eef_rot[1, 1], eef_rot[0, 1])
        yaw_error = _wrap_quarter(cube_yaw - fingers_yaw)
        xy_error = float(np.linalg.norm(position[:2] - eef[:2]))
        above = np.array([position[0], position[1], position[2] + self.gains.hover])
        at_cube = xy_error < self.gains.grasp_tolerance and eef[2] - position[2] < 0.01
        if at_cube and opening > _CUBE_WIDTH_MIN:
            return position.copy(), yaw_error, CLOSE  # close on the cube
        # Open to a little more than the cube, not fully, so the fingers fit between neighbours.
        # robosuite's gripper integrates the sign of the command and holds its width under 0.
        gripper = OPEN if opening < _GRASP_OPENING - 0.004 else 0.0
        gripper = CLOSE if opening > _GRASP_OPENING + 0.006 else gripper
        if eef[2] - position[2] < 0.04 and xy_error > 2 * self.gains.grasp_tolerance:
            return np.array([eef[0], eef[1], above[2]]), 0.0, gripper  # low and off: rise first
        ready = opening > _GRASP_OPENING - 0.008 and abs(yaw_error) < 0.1
        if xy_error < self.gains.grasp_tolerance and ready:
            return position.copy(), yaw_error, gripper  # descend
        return above, yaw_error, gripper

    # --- tasks ----------------------------------------------------------------------------------
    def _lift(
        self,
        eef: np.ndarray,
        eef_rot: np.ndarray,
        opening: float,
        cube: np.ndarray,
        goal: np.ndarray,
    ) -> tuple[np.ndarray, float, float]:
        if self._holding(eef, cube[:3], opening):
            return eef + (goal - cube[:3]), 0.0, CLOSE
        return self._grasp(eef, eef_rot, opening, cube)

    def _stack(
        self,
        eef: np.ndarray,
        eef_rot: np.ndarray,
        opening: float,
        cube: np.ndarray,
        base: np.ndarray,
    ) -> tuple[np.ndarray, float, float]:
        cube_pos = cube[:3]
        xy_error = float(np.linalg.norm(base[:2] - cube_pos[:2]))
        height = float(cube_pos[2] - base[2])
        if self._holding(eef, cube_pos, opening):
            if xy_error < 0.008 and height < _STACK_CLEARANCE + 0.012:
                return eef.copy(), 0.0, OPEN  # resting on B: release
            carry = base + np.array([0.0, 0.0, _STACK_CLEARANCE + 0.06])
            if xy_error < 0.008:
                carry[2] = base[2] + _STACK_CLEARANCE + 0.005  # lower onto B
            elif height < _STACK_CLEARANCE + 0.04:
                carry = np.array([cube_pos[0], cube_pos[1], carry[2]])  # lift clear of B first
            return eef + (carry - cube_pos), 0.0, CLOSE
        if xy_error < 0.02 and height > _STACK_CLEARANCE - 0.01:
            return np.array([eef[0], eef[1], cube_pos[2] + 0.1]), 0.0, OPEN  # stacked: retreat
        return self._grasp(eef, eef_rot, opening, cube)

    def _push(
        self,
        eef: np.ndarray,
        eef_rot: np.ndarray,
        opening: float,
        cube: np.ndarray,
        goal: np.ndarray,
    ) -> tuple[np.ndarray, float, float]:
        cube_pos = cube[:3]
        offset = goal[:2] - cube_pos[:2]
        distance = float(np.linalg.norm(offset))
        push_z = goal[2] + 0.02  # the cube's centre height
        if distance < 0.01:
            return np.array([eef[0], eef[1], push_z + 0.06]), 0.0, CLOSE  # on the goal: back off
        direction = offset / distance
        relative = eef[:2] - cube_pos[:2]
        along = float(relative @ direction)
        lateral = float(np.linalg.norm(relative - along * direction))
        if along < -0.02 and lateral < 0.025 and eef[2] < push_z + 0.015:
            # Push: a little ahead of the contact point on the line through cube and goal, and
            # back onto that line faster than the cube drifts off it.
            off_line = relative - along * direction
            lead = min(_PUSH_LEAD, distance)
            target_xy = cube_pos[:2] + (lead - _PUSH_CONTACT) * direction - off_line
            return np.array([target_xy[0], target_xy[1], push_z]), 0.0, CLOSE
        start = cube_pos[:2] - _PUSH_START * direction
        to_start = float(np.linalg.norm(eef[:2] - start))
        high = cube_pos[2] + self.gains.hover
        if to_start < 0.02:
            return np.array([start[0], start[1], push_z]), 0.0, CLOSE  # descend behind the cube
        if eef[2] < high - 0.03:
            return np.array([eef[0], eef[1], high]), 0.0, CLOSE  # rise before moving across
        return np.array([start[0], start[1], high]), 0.0, CLOSE


def make_robosuite_expert(env: gymnasium.Env) -> RobosuiteWaypointExpert:
    """The waypoint expert of a robosuite TransMask scene.

    Args:
        env: A ``TransMask/robosuite-*`` scene with ``obs_mode="privileged"`` (wrappers are fine).

    Returns:
        The expert; call it on each observation, and ``reset()`` after each ``env.reset``.

    Raises:
        ValueError: If the scene does not expose the privileged state.
    """
    options = env.get_wrapper_attr("options")
    if options.obs_mode != "privileged":
        raise ValueError(
            f"The robosuite expert reads the privileged state; make the scene with "
            f"obs_mode='privileged' (got {options.obs_mode!r})."
        )
    space = env.action_space
    if not isinstance(space, gymnasium.spaces.Box):
        raise TypeError(f"Expected a Box action space, actual type: {type(space).__name__}.")
    return RobosuiteWaypointExpert(
        env.get_wrapper_attr("task"), env.get_wrapper_attr("state_layout"), space.low, space.high
    )
