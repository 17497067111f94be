"""The robosuite scene: a Gymnasium env around a TransMask robosuite task.

- :class:`RobosuiteScene`: Panda arm, OSC_POSE controller, tasks ``Lift`` / ``Stack`` / ``Push``
  with distractors, switchable table textures, ID/OOD spawn discs and a privileged state with a
  :class:`~transmask_gym.layout.StateLayout`.
- :func:`osc_pose_config`: robosuite's BASIC composite controller config for the Panda's arm.
- :data:`EEF_REFERENCE_QUAT`: the hemisphere the end effector's quaternion is kept in.

Actions are robosuite's OSC_POSE deltas and one gripper command; a gripper command below
:data:`GRIPPER_HOLD_BAND` in magnitude holds the fingers (:func:`hold_gripper_band`: robosuite's
gripper moves by the command's sign, which would turn a learned policy's small errors around
"hold" into full-speed closing). The task's cubes spawn with a yaw within a quarter turn (every
pose a cube can have; see :class:`~transmask_gym.scenes.robosuite.placement.DiscSampler`).

The model is built once and reset softly (``hard_reset=False``): every reset places the objects
anew through the sampler and switches the table texture on the live model, in milliseconds.

Domain randomisation takes the Meta-World scenes' keywords (``distractor_range``,
``distractor_colors``, ``light_intensity``, ``light_direction``, plus ``table=[...]``; see
:mod:`~transmask_gym.scenes.randomization`): drawn per reset from the env's ``np_random``,
written into the live model (:mod:`~transmask_gym.scenes.robosuite.randomize`; inactive
distractors parked on the floor beside the table) and recorded in ``info["randomization"]``.

Privileged observation (float32, positions in robosuite's world frame, metres; quaternions scalar
first; the objects' with a non-negative scalar part, the end effector's in the hemisphere of
:data:`EEF_REFERENCE_QUAT`, the gripper pointing down, so that it never flips sign as the
gripper turns about the vertical, as a non-negative scalar part would, the scalar part of a
downward gripper being near 0):

- ``robot`` (relevant, 9): end-effector xyz, end-effector quaternion, the two finger joints.
- ``target_pose`` (relevant, 7): the manipulated cube's xyz and quaternion (Stack: cube A).
- ``distractor_<i>`` (irrelevant, 7 each): each distractor's xyz and quaternion.
- ``goal`` (relevant, 3): Lift: the cube's start xy at ``LIFT_HEIGHT`` above the table;
  Stack: the base cube B's centre; Push: the goal marker's centre on the table.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from transmask_gym._gl import prepare_simulator, require_gl
from transmask_gym.layout import StateLayout
from transmask_gym.observations.objects import (
    CameraRoles,
    VisualObject,
    robot_and_gripper,
    visual_object,
)
from transmask_gym.scenes.common import canonical_quat, upright
from transmask_gym.scenes.model_cache import cached_xml_compiles
from transmask_gym.scenes.options import reject_visual_mode, resolve_scene_options
from transmask_gym.scenes.randomization import (
    Randomization,
    RandomizationDraw,
    resolve_randomization,
)
from transmask_gym.scenes.robosuite.catalog import ROBOSUITE_SCENES
from transmask_gym.scenes.robosuite.presets import ROBOSUITE_PRESETS, TABLE_TEXTURES, TASKS

prepare_simulator("robosuite")  # the extra is there, the GL back end chosen: then robosuite

import robosuite  # noqa: E402
from robosuite.controllers import load_composite_controller_config  # noqa: E402

from transmask_gym.scenes.robosuite.randomize import RobosuiteRandomizer  # noqa: E402
from transmask_gym.scenes.robosuite.tasks import TASK_CLASSES  # noqa: E402

__all__ = [
    "EEF_REFERENCE_QUAT",
    "GRIPPER_HOLD_BAND",
    "RobosuiteScene",
    "hold_gripper_band",
    "osc_pose_config",
]

RENDER_MODES = ("rgb_array",)
# The Panda's end effector pointing down, fingers along y (w, x, y, z): its home orientation.
EEF_REFERENCE_QUAT = (0.0, 0.7071068, 0.7071068, 0.0)
_MJOBJ_GEOM = 5  # mujoco.mjtObj.mjOBJ_GEOM
_HORIZONS = {spec.task: spec.max_episode_steps for spec in ROBOSUITE_SCENES}
GRIPPER_HOLD_BAND = 0.5


def hold_gripper_band(action: np.ndarray, band: float = GRIPPER_HOLD_BAND) -> np.ndarray:
    """``action`` with its gripper command (the last element) set to 0 when ``|g| < band``.

    robosuite's Panda gripper integrates the *sign* of its command (a fifth of its travel per
    step; exactly 0 holds the fingers), so a learned policy, which never outputs exactly 0,
    would turn every small error around a "hold" into a full-speed open or close. The scripted
    experts command exactly -1 (open), 0 (hold) or +1 (close), which the band leaves as they
    are; a policy's command then means the same: below ``band`` in magnitude it holds.

    Example:
        >>> hold_gripper_band(np.array([0.3, -0.2, 0.09])).tolist()
        [0.3, -0.2, 0.0]
        >>> hold_gripper_band(np.array([0.0, -0.7])).tolist()
        [0.0, -0.7]
    """
    held = np.array(action, dtype=np.float64)
    if abs(held[-1]) < band:
        held[-1] = 0.0
    return held


def osc_pose_config() -> dict[str, Any]:
    """The BASIC composite controller config: OSC_POSE on the Panda's single (right) arm."""
    robosuite.ROBOSUITE_DEFAULT_LOGGER.setLevel("ERROR")  # it logs every file it loads
    config: dict[str, Any] = load_composite_controller_config(controller="BASIC", robot="Panda")
    config["body_parts"] = {"right": config["body_parts"]["right"]}
    return config


class RobosuiteScene(gymnasium.Env[np.ndarray, np.ndarray]):
    """A robosuite task with distractors, table textures and ID/OOD spawn regions.

    Args:
        task: ``"Lift"``, ``"Stack"`` or ``"Push"``.
        split: ``"id"`` (light-wood table, 0.1 m disc), ``"ood"`` (ceramic table, 0.2 m) or a
            one-factor split (``"ood-texture"``, ``"ood-distractors"``, ``"ood-target"``,
            ``"ood-lookalike"``, see :func:`~transmask_gym.scenes.options.factor_presets`).
        distractors: Number of distractor boxes (0 to 8).
        table: A texture name (a robosuite texture file stem, see
            :data:`~transmask_gym.scenes.robosuite.presets.TABLE_TEXTURES`), or several to draw
            one per reset; ``None`` keeps the split's.
        spawn_radius: Spawn disc radius in metres of every object; ``None`` keeps the split's.
        lookalike: Distractors look like the target (red-wood cubes of its size) in every split
            (``False``: as the split says; only ``ood-lookalike`` turns them into look-alikes).
        obs_mode: ``"privileged"`` (flat state, :attr:`state_layout`) or ``"native"``
            (robosuite's ``object-state`` and ``robot0_proprio-state``, which omit distractors).
        render_mode: ``"rgb_array"`` or ``None``.
        camera: robosuite camera name for :meth:`render`.
        width: Render width in pixels.
        height: Render height in pixels.
        max_episode_steps: Steps after which the scene itself truncates an episode; ``None``
            (default): never, and ``gymnasium.make`` adds its time limit (the registered horizon
            of the task, or its own ``max_episode_steps``), as for any gymnasium env.
        hard_reset: Rebuild the model at every reset (robosuite's default; slow, for comparison).
        target_radius: Spawn radius of the target and the goal alone (wins over
            ``spawn_radius``); ``None`` keeps the split's.
        distractor_radius: Spawn radius of the distractors alone; ``None`` keeps the split's.
        distractor_range: ``(low, high)``: draw the number of active distractors per reset
            (``distractors`` is then the maximum; unused slots are parked, see
            :mod:`~transmask_gym.scenes.robosuite.randomize`).
        distractor_colors: Draw the distractors' colours per reset.
        light_intensity: ``(low, high)`` factor on every light, drawn per reset.
        light_direction: Largest tilt (degrees) of the directional lights, drawn per reset.

    With any randomisation, ``info["randomization"]`` of ``reset`` and ``step`` records the
    episode's draw.

    Example:
        >>> env = RobosuiteScene("Lift", distractors=2)
        >>> obs, info = env.reset(seed=0)
        >>> obs.dtype, obs.shape == env.observation_space.shape, info["table"]
        (dtype('float32'), True, 'light-wood')
        >>> env.state_layout.names
        ['robot', 'target_pose', 'distractor_0', 'distractor_1', 'goal']
        >>> env.close()
    """

    metadata: dict[str, Any] = {"render_modes": list(RENDER_MODES), "render_fps": 20}  # noqa: RUF012
    simulator = "robosuite"
    visual_cameras = CameraRoles(env="agentview", ego="robot0_eye_in_hand")
    geom_groups: tuple[int, ...] = (1,)  # robosuite's visual geoms; group 0 is collision
    site_groups: tuple[int, ...] = ()

    def __init__(
        self,
        task: str = "Lift",
        *,
        split: str = "id",
        distractors: int = 4,
        table: str | tuple[str, ...] | list[str] | None = None,
        spawn_radius: float | None = None,
        lookalike: bool = False,
        obs_mode: str = "privileged",
        render_mode: str | None = None,
        camera: str = "agentview",
        width: int = 128,
        height: int = 128,
        max_episode_steps: int | None = None,
        hard_reset: bool = False,
        target_radius: float | None = None,
        distractor_radius: float | None = None,
        distractor_range: Sequence[int] | None = None,
        distractor_colors: bool = False,
        light_intensity: Sequence[float] | None = None,
        light_direction: float | None = None,
    ) -> None:
        if task not in TASK_CLASSES:
            raise ValueError(f"Unknown robosuite task {task!r}; known tasks: {list(TASKS)}.")
        reject_visual_mode(obs_mode)
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ValueError(
                f"Unknown render_mode {render_mode!r}; choose one of {list(RENDER_MODES)} or None."
            )
        if int(width) <= 0 or int(height) <= 0:
            raise ValueError(f"width and height must be positive, got {width}x{height}.")
        if render_mode is not None:
            require_gl(f"A robosuite scene with render_mode={render_mode!r}")
        self.options = resolve_scene_options(
            ROBOSUITE_PRESETS,
            TABLE_TEXTURES,
            split=split,
            distractors=distractors,
            table=table,
            spawn_radius=spawn_radius,
            lookalike=lookalike,
            obs_mode=obs_mode,
            target_radius=target_radius,
            distractor_radius=distractor_radius,
        )
        self.randomization: Randomization = resolve_randomization(
            self.options.distractors,
            distractor_range=distractor_range,
            distractor_colors=distractor_colors,
            light_intensity=light_intensity,
            light_direction=light_direction,
            lookalike=self.options.lookalike,
        )
        self.task = task
        self.render_mode = render_mode
        self.camera = camera
        self.width, self.height = int(width), int(height)
        self.max_episode_steps = max_episode_steps
        declared = tuple(dict.fromkeys(self.options.tables))
        task_class: Any = TASK_CLASSES[task]  # a robosuite env class with the scene mixin
        with cached_xml_compiles():  # the robot's and the scene's model, compiled once each
            self._env: Any = task_class(
                distractors=self.options.distractors,
                lookalike=self.options.lookalike,
                tables=declared,
                spawn_radius=self.options.target_radius,
                distractor_spawn_radius=self.options.distractor_radius,
                robots="Panda",
                controller_configs=osc_pose_config(),
                has_renderer=False,
                has_offscreen_renderer=render_mode is not None,
                use_camera_obs=False,
                use_object_obs=True,
                reward_shaping=True,
                ignore_done=True,
                hard_reset=bool(hard_reset),
                horizon=_HORIZONS[task],  # unused: ignore_done=True, the time limit truncates
                control_freq=20,
                seed=0,
            )
        if render_mode is not None and camera not in self._env.sim.model.camera_names:
            cameras = list(self._env.sim.model.camera_names)
            self._env.close()
            raise ValueError(f"Unknown camera {camera!r}; known cameras: {cameras}.")
        low, high = self._env.action_spec
        self._action_low = np.asarray(low, np.float32)
        self._action_high = np.asarray(high, np.float32)
        self.action_space = spaces.Box(self._action_low, self._action_high, dtype=np.float32)
        self.state_layout = self._make_layout()
        self.observation_space = spaces.Box(
            -np.inf, np.inf, shape=(self.state_layout.size,), dtype=np.float32
        )
        self._steps = 0
        self._needs_reset = True
        self._draw: RandomizationDraw | None = None
        self._bind_ids()

    # --- layout and observation -----------------------------------------------------------------
    def _make_layout(self) -> StateLayout:
        if self.options.obs_mode == "native":
            native = self._env._get_observations(force_update=True)
            return StateLayout.from_sizes(
                [
                    ("object-state", np.size(native["object-state"]), True),
                    ("robot0_proprio-state", np.size(native["robot0_proprio-state"]), True),
                ]
            )
        sizes = [("robot", 9, True), ("target_pose", 7, True)]
        sizes += [(f"distractor_{i}", 7, False) for i in range(self.options.distractors)]
        sizes.append(("goal", 3, True))
        return StateLayout.from_sizes(sizes)

    def _bind_ids(self) -> None:
        """Caches the model ids the observation reads (again after a hard reset)."""
        env = self._env
        robot = env.robots[0]
        self._eef_site = int(robot.eef_site_id["right"])
        self._finger_qpos = np.asarray(robot._ref_gripper_joint_pos_indexes["right"])
        self._object_bodies = [env.target_body_id(), *env.distractor_body_ids]
        self._randomizer = RobosuiteRandomizer(
            env.sim.model._model,
            env.distractor_body_ids,
            [float(obj.size[2]) for obj in env.distractor_objects],
        )

    def _observation(self) -> np.ndarray:
        data = self._env.sim.data._data
        if self.options.obs_mode == "native":
            native = self._env._get_observations()
            return np.concatenate([native["object-state"], native["robot0_proprio-state"]]).astype(
                np.float32
            )
        import mujoco

        eef_quat = np.empty(4)
        mujoco.mju_mat2Quat(eef_quat, data.site_xmat[self._eef_site])
        parts = [
            data.site_xpos[self._eef_site],
            canonical_quat(eef_quat, reference=EEF_REFERENCE_QUAT),
            data.qpos[self._finger_qpos],
        ]
        for body in self._object_bodies:
            parts += [data.xpos[body], canonical_quat(data.xquat[body])]
        parts.append(self._env.goal_position())
        return np.concatenate(parts).astype(np.float32)

    def _info(self) -> dict[str, Any]:
        info = {"success": bool(self._env._check_success()), "table": self._env.table}
        if self._draw is not None:
            info["randomization"] = self._draw.to_info()
        return info

    # --- gymnasium API --------------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Starts an episode: new object placement, robot noise and table texture from the seed.

        With randomisation, the episode's draw (from the same seeded generator) is applied to
        the live model and the inactive distractors are parked.
        """
        super().reset(seed=seed)
        self._env.rng = np.random.default_rng(int(self.np_random.integers(2**63)))
        self._env.table = self.options.choose_table(self.np_random)
        if self.randomization.enabled:
            self._draw = self.randomization.draw(self.np_random, self._randomizer.n_lights)
        self._env.reset()
        if self._env.hard_reset:
            self._bind_ids()
        if self._draw is not None:
            self._randomizer.apply(self._draw)
            self._randomizer.park(self.data, self._draw)
            self._env.sim.forward()
        self._steps = 0
        self._needs_reset = False
        return self._observation(), self._info()

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """One control step (20 Hz), the action clipped to the action space.

        A gripper command below :data:`GRIPPER_HOLD_BAND` in magnitude holds the fingers
        (:func:`hold_gripper_band`); robosuite moves them by the command's sign otherwise.

        ``terminated`` is always ``False`` (the tasks have no terminal state); ``truncated`` is
        ``True`` at ``max_episode_steps`` (gymnasium's time limit, or the scene's own limit when
        one was given); ``info["success"]`` is the task's success flag.
        """
        if self._needs_reset:
            raise RuntimeError("Call reset() before step() (and again after an episode ends).")
        array = np.asarray(action, dtype=np.float64)
        if array.shape != self.action_space.shape:
            raise ValueError(
                f"Expected an action of shape {self.action_space.shape} (OSC_POSE deltas and "
                f"gripper), actual shape: {array.shape}."
            )
        array = hold_gripper_band(np.clip(array, self._action_low, self._action_high))
        _, reward, _, _ = self._env.step(array)
        self._steps += 1
        truncated = self.max_episode_steps is not None and self._steps >= self.max_episode_steps
        self._needs_reset = truncated
        return self._observation(), float(reward), False, truncated, self._info()

    def set_table(self, table: str) -> None:
        """Shows table texture ``table`` (one of :attr:`options` ``.tables``) until the next reset.

        The switch changes one texture id of the live model; nothing is rebuilt.
        """
        self._env.set_table(table)

    def render(self) -> np.ndarray | None:
        """An RGB image (height, width, 3, uint8) of :attr:`camera`, right side up."""
        if self.render_mode is None:
            return None
        image = self._env.sim.render(width=self.width, height=self.height, camera_name=self.camera)
        return upright(image)

    def render_segmentation(self) -> np.ndarray:
        """Geom id per pixel (height, width, int32; -1 where no geom) of :attr:`camera`, upright.

        Raises:
            RuntimeError: If the scene was made without ``render_mode="rgb_array"``.
        """
        if self.render_mode is None:
            raise RuntimeError(
                "render_segmentation needs a scene made with render_mode='rgb_array'."
            )
        ids = self._env.sim.render(
            width=self.width, height=self.height, camera_name=self.camera, segmentation=True
        )
        geom = np.where(ids[..., 0] == _MJOBJ_GEOM, ids[..., 1], -1).astype(np.int32)
        return upright(geom)

    @property
    def model(self) -> Any:
        """The live ``mujoco.MjModel`` (a new one after each reset with ``hard_reset=True``)."""
        return self._env.sim.model._model

    @property
    def data(self) -> Any:
        """The live ``mujoco.MjData``."""
        return self._env.sim.data._data

    def visual_objects(self) -> tuple[VisualObject, ...]:
        """The objects the visual state boxes: robot, gripper, target, distractors, goal, table.

        The goal is Stack's base cube and Push's marker; Lift's goal (a point above the cube's
        start) has no geometry and no box.
        """
        env, model, groups = self._env, self.model, self.geom_groups
        gripper_root = model.body(env.robots[0].gripper["right"].root_body).id
        robot, gripper = robot_and_gripper(model, gripper_root, geom_groups=groups)
        objects = [robot, gripper]
        objects.append(
            visual_object(model, "target", [env.target_body_id()], True, geom_groups=groups)
        )
        objects += [
            visual_object(model, f"distractor_{i}", [body], False, geom_groups=groups)
            for i, body in enumerate(env.distractor_body_ids)
        ]
        goal_body = getattr(env, "cubeB_body_id", None) or env.goal_marker_body_id
        if goal_body is not None:
            objects.append(visual_object(model, "goal", [goal_body], True, geom_groups=groups))
        objects.append(
            visual_object(model, "table", [model.body("table").id], False, geom_groups=groups)
        )
        return tuple(objects)

    @property
    def robosuite_env(self) -> Any:
        """The underlying robosuite environment.

        A task of :mod:`transmask_gym.scenes.robosuite.tasks`.
        """
        return self._env

    def close(self) -> None:
        """Frees the simulator and its renderer."""
        if getattr(self, "_env", None) is not None:
            self._env.close()
            self._env = None
