"""Distractors and table textures injected into any single-arm robosuite manipulation env.

- :class:`InjectionMixin`: put in front of a robosuite env class; adds distractor boxes and the
  table textures to its model, widens its own object sampler, places the distractors outside a
  keep-out after every reset and switches the surface's texture.
- :func:`injected_class`: the (cached) subclass of a registered robosuite env with the mixin.
- :class:`InjectedRobosuiteScene`: the gymnasium env around it: split presets, privileged state
  from the env's object observables with a :class:`~transmask_gym.layout.StateLayout`.
- :data:`INJECTION_ENVS`: the envs it is tested on (any single-arm env of robosuite's registry
  works the same way).

How the injection works, for any env (no per-env code):

- Spawn of the task's objects: the env's own placement sampler (its ``UniformRandomSampler``, or
  every sampler of a ``SequentialCompositeSampler``), its x / y ranges widened about their centre
  by ``target_radius / 0.1`` (1 in ID, 2 in the OOD target splits).
- The surface: a ray cast straight down (visual geoms) at the mean position of the task's free
  objects (of its fixtures where it has none, as Door) finds the wide geom they stand on (the
  table top; PickPlace: the source bin's floor) and its height. Its material is the one whose
  texture :meth:`InjectionMixin.set_table` switches.
- Distractors: 2 cm boxes, drawn in a rectangle about that point (half extents 0.15 x 0.2 m,
  widened by ``distractor_radius / 0.1``, kept within the surface geom), outside the keep-out:
  the xy boxes of every fixture and object geom that stands on the surface (door frames, pegs,
  bin walls), discs around the task's free objects, and the corridors from the gripper to each
  of them (:mod:`transmask_gym.scenes.keepout`).

Actions: the env's own (OSC_POSE deltas and the gripper for the default Panda). When the action
ends in one gripper command, a command below
:data:`~transmask_gym.scenes.robosuite.scene.GRIPPER_HOLD_BAND` in magnitude holds the fingers,
as in the hand-wired scenes (robosuite's grippers move by the command's sign).

Privileged state (float32): ``robot`` (the env's ``robot0_eef_pos``, ``robot0_eef_quat`` and
``robot0_gripper_qpos`` observables, relevant), one relevant group per enabled observable of
the ``object`` modality, named as robosuite names it (``cube_pos``, ``SquareNut_quat``,
``handle_qpos``, ...), then ``distractor_<i>`` (xyz and quaternion, irrelevant).

robosuite is imported by this module: import it only where robosuite is used.

Example:
    >>> env = InjectedRobosuiteScene("Door", distractors=2)
    >>> obs, info = env.reset(seed=0)
    >>> env.state_layout.names[:3], env.state_layout.names[-1]
    (['robot', 'door_pos', 'handle_pos'], 'distractor_1')
    >>> obs.shape == env.observation_space.shape, info["table"]
    (True, 'light-wood')
    >>> env.close()
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from transmask_gym.layout import StateLayout
from transmask_gym.scenes.common import canonical_quat, set_material_texture
from transmask_gym.scenes.keepout import (
    DistractorRegion,
    KeepOut,
    geometry_boxes,
    place_outside,
)
from transmask_gym.scenes.options import reject_visual_mode, resolve_scene_options
from transmask_gym.scenes.robosuite.presets import (
    CUBE_HALF_SIZE,
    ROBOSUITE_PRESETS,
    TABLE_TEXTURES,
)
from transmask_gym.scenes.robosuite.scene import hold_gripper_band, osc_pose_config
from transmask_gym.scenes.robosuite.tasks import (
    declare_table_textures,
    make_distractor_boxes,
    table_texture_name,
)

__all__ = ["INJECTION_ENVS", "InjectedRobosuiteScene", "InjectionMixin", "injected_class"]

INJECTION_ENVS: tuple[str, ...] = ("Lift", "Stack", "PickPlace", "NutAssembly", "Door")
"""Single-arm robosuite envs the injection is tested on."""

_ID_RADIUS = ROBOSUITE_PRESETS["id"].spawn_radius
_REGION_HALF = (0.15, 0.2)
_OBJECT_RADIUS = 0.05
_PATH_WIDTH = 0.03
_GEOMETRY_MARGIN = 0.01
_GEOMETRY_HEIGHT = 0.15
_SURFACE_EXTENT = 0.5
_SURFACE_TOP = 0.005
_SURFACE_MIN_HALF = 0.1
_VISUAL_GROUP = 1
_SCENE_ROOT_SUFFIXES = ("_eef_target",)
_SCENE_ROOTS = frozenset({"table", "world"})
_ROBOT_OBSERVABLES = ("robot0_eef_pos", "robot0_eef_quat", "robot0_gripper_qpos")


def _widen(sampler: Any, scale: float) -> None:
    """Widens a robosuite sampler's x / y ranges about their centres by ``scale``, in place."""
    for inner in getattr(sampler, "samplers", {}).values():
        _widen(inner, scale)
    for name in ("x_range", "y_range"):
        bounds = getattr(sampler, name, None)
        if bounds is None:
            continue
        centre, half = (bounds[0] + bounds[1]) / 2.0, (bounds[1] - bounds[0]) / 2.0
        setattr(sampler, name, [centre - scale * half, centre + scale * half])


def _set_rng(sampler: Any, rng: np.random.Generator) -> None:
    """Makes a robosuite sampler (and every inner one) draw from ``rng``."""
    sampler.rng = rng
    for inner in getattr(sampler, "samplers", {}).values():
        _set_rng(inner, rng)


class InjectionMixin:
    """Distractors, table textures and widened spawn ranges for a robosuite env class.

    Args:
        distractors: Number of distractor boxes.
        tables: Table textures to declare in the model (the first is shown).
        distractor_scale: Factor on the distractor rectangle's half extents.
        range_scale: Factor on the half-widths of the env's own object sampler ranges.
        **kwargs: The robosuite env's keywords.
    """

    sim: Any
    model: Any
    rng: np.random.Generator
    robots: Any
    placement_initializer: Any

    def __init__(
        self,
        *,
        distractors: int = 4,
        tables: Sequence[str] = ("light-wood",),
        distractor_scale: float = 1.0,
        range_scale: float = 1.0,
        **kwargs: Any,
    ) -> None:
        self.num_distractors = int(distractors)
        self.tables = tuple(tables)
        self.table = self.tables[0]
        self.distractor_scale = float(distractor_scale)
        self.range_scale = float(range_scale)
        self.distractor_objects: list[Any] = []
        self.keepout: KeepOut | None = None
        self.distractor_region: DistractorRegion | None = None
        self._surface_material: int | None = None
        super().__init__(**kwargs)

    def _load_model(self) -> None:
        super()._load_model()  # type: ignore[misc]
        self.distractor_objects = make_distractor_boxes(self.num_distractors)
        self.model.merge_objects(self.distractor_objects)
        declare_table_textures(self.model, self.tables)
        if self.placement_initializer is not None:
            _widen(self.placement_initializer, self.range_scale)

    def _setup_references(self) -> None:
        super()._setup_references()  # type: ignore[misc]
        model = self.sim.model
        self.distractor_body_ids = [
            model.body_name2id(obj.root_body) for obj in self.distractor_objects
        ]

    def task_bodies(self) -> list[int]:
        """Root bodies of the task's objects and fixtures (not robot, table or distractors)."""
        model = self.sim.model._model
        skip = set(self.distractor_body_ids)
        return [
            body
            for body in range(1, model.nbody)
            if model.body_parentid[body] == 0
            and body not in skip
            and model.body(body).name not in _SCENE_ROOTS
            and not model.body(body).name.startswith(("robot", "mount", "gripper"))
            and not model.body(body).name.endswith(_SCENE_ROOT_SUFFIXES)
        ]

    def _surface(self, xy: np.ndarray, movable: list[int]) -> tuple[int, float]:
        """The wide visual geom under ``xy`` (below the objects) and the height of its top.

        Hits on the robot, the free objects, the distractors and on geoms narrower than
        :data:`_SURFACE_MIN_HALF` (a door's frame) are passed through.
        """
        import mujoco

        model, data = self.sim.model._model, self.sim.data._data
        groups = np.zeros(6, dtype=np.uint8)
        groups[_VISUAL_GROUP] = 1
        robot_and_objects = set(movable) | set(self.distractor_body_ids)
        start = np.array([xy[0], xy[1], 3.0])
        geom = np.zeros(1, dtype=np.int32)
        while True:
            distance = mujoco.mj_ray(
                model, data, start, np.array([0.0, 0.0, -1.0]), groups, 1, -1, geom
            )
            if geom[0] < 0:
                raise RuntimeError(f"No surface found below {xy.tolist()} in this robosuite env.")
            root = int(model.body_rootid[model.geom_bodyid[geom[0]]])
            top = float(start[2] - distance)
            rotation = data.geom_xmat[geom[0]].reshape(3, 3)
            wide = (np.abs(rotation) @ model.geom_aabb[geom[0], 3:])[:2].min() >= _SURFACE_MIN_HALF
            robot = model.body(root).name.startswith(("robot", "gripper", "mount"))
            if wide and root not in robot_and_objects and not robot:
                return int(geom[0]), top
            start = np.array([xy[0], xy[1], top - 1e-4])

    def _place_distractors(self) -> None:
        """Moves the distractors to positions outside this reset's keep-out."""
        import mujoco

        model, data = self.sim.model._model, self.sim.data._data
        mujoco.mj_forward(model, data)
        bodies = self.task_bodies()
        free = {int(model.jnt_bodyid[j]) for j in range(model.njnt) if model.jnt_type[j] == 0}
        movable = [body for body in bodies if body in free] or bodies  # Door: only fixtures
        object_xy = np.array([data.xpos[body][:2] for body in movable]).reshape(-1, 2)
        centre = object_xy.mean(axis=0) if len(object_xy) else np.zeros(2)
        surface_geom, floor_z = self._surface(centre, movable)
        self._surface_material = int(model.geom_matid[surface_geom])
        if not self.num_distractors:
            return
        rotation = data.geom_xmat[surface_geom].reshape(3, 3)
        surface_centre = data.geom_xpos[surface_geom] + rotation @ model.geom_aabb[surface_geom, :3]
        surface_half = (np.abs(rotation) @ model.geom_aabb[surface_geom, 3:])[:2]
        half = np.asarray(_REGION_HALF) * self.distractor_scale
        low = np.maximum(centre - half, surface_centre[:2] - surface_half + CUBE_HALF_SIZE * 2)
        high = np.minimum(centre + half, surface_centre[:2] + surface_half - CUBE_HALF_SIZE * 2)
        self.distractor_region = DistractorRegion(low=tuple(low), high=tuple(high))
        geoms = np.flatnonzero(np.isin(model.geom_bodyid, self._bodies_below(bodies)))
        eef = data.site_xpos[self.robots[0].eef_site_id["right"]][:2]
        self.keepout = KeepOut(
            boxes=geometry_boxes(
                model,
                data,
                geoms,
                margin=_GEOMETRY_MARGIN,
                height=_GEOMETRY_HEIGHT,
                surface_extent=_SURFACE_EXTENT,
                floor_z=floor_z,
                surface_top=_SURFACE_TOP,
            ),
            discs=np.array([[*xy, _OBJECT_RADIUS] for xy in object_xy]).reshape(-1, 3),
            corridors=np.array([[*eef, *xy, _PATH_WIDTH] for xy in object_xy]).reshape(-1, 5),
        )
        xy = place_outside(
            self.rng,
            self.distractor_region,
            self.keepout,
            count=self.num_distractors,
            footprint=CUBE_HALF_SIZE * np.sqrt(2.0),
            task=type(self).__name__,
        )
        for (x, y), obj in zip(xy, self.distractor_objects, strict=True):
            qpos = [x, y, floor_z + CUBE_HALF_SIZE + 1e-3, 1.0, 0.0, 0.0, 0.0]
            self.sim.data.set_joint_qpos(obj.joints[0], np.array(qpos))

    def _bodies_below(self, roots: list[int]) -> list[int]:
        model = self.sim.model._model
        return [body for body in range(1, model.nbody) if int(model.body_rootid[body]) in roots]

    def _reset_internal(self) -> None:
        if self.placement_initializer is not None:
            _set_rng(self.placement_initializer, self.rng)
        super()._reset_internal()  # type: ignore[misc]
        self._place_distractors()
        self.set_table(self.table)

    def set_table(self, table: str) -> None:
        """Shows texture ``table`` (one of :attr:`tables`) on the surface, from now on."""
        if table not in self.tables:
            raise ValueError(
                f"Table texture {table!r} is not declared in this scene; declared: "
                f"{list(self.tables)}."
            )
        self.table = table
        if self._surface_material is None or self._surface_material < 0:
            return
        import mujoco

        model = self.sim.model._model
        material = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_MATERIAL, self._surface_material)
        context = getattr(self.sim, "_render_context_offscreen", None)
        set_material_texture(
            model,
            material,
            table_texture_name(table),
            contexts=() if context is None else (context.con,),
        )


@functools.cache
def injected_class(env_name: str) -> type:
    """The subclass of robosuite's registered env ``env_name`` with :class:`InjectionMixin`.

    Raises:
        ValueError: For a name robosuite does not register; the message lists the known ones.
    """
    from robosuite.environments.base import REGISTERED_ENVS

    if env_name not in REGISTERED_ENVS:
        raise ValueError(
            f"Unknown robosuite env {env_name!r}; registered envs: {sorted(REGISTERED_ENVS)}."
        )
    base = REGISTERED_ENVS[env_name]
    return type(f"TransMaskInjected{base.__name__}", (InjectionMixin, base), {})


def _ends_in_one_gripper_command(robot: Any, action_size: int) -> bool:
    """Whether ``robot``'s action ends in the command of its one 1-DoF gripper."""
    grippers = getattr(robot, "gripper", {})
    splits = getattr(robot, "_action_split_indexes", {})
    if len(grippers) != 1:
        return False
    ((arm, gripper),) = grippers.items()
    return bool(
        gripper.dof == 1
        and tuple(splits.get(f"{arm}_gripper", ())) == (action_size - 1, action_size)
    )


class InjectedRobosuiteScene(gymnasium.Env[np.ndarray, np.ndarray]):
    """Any single-arm robosuite env with distractors, table textures and ID/OOD presets.

    Args:
        env_name: A robosuite env name (``"Lift"``, ``"Stack"``, ``"PickPlace"``,
            ``"NutAssembly"``, ``"Door"``, ...); two-arm envs are refused.
        split: A split of :data:`~transmask_gym.scenes.robosuite.presets.ROBOSUITE_PRESETS`
            (look-alike distractors are not offered here).
        distractors: Number of distractor boxes (0 to 8).
        table: A texture name or several (one drawn per reset); ``None`` keeps the split's.
        spawn_radius: Sets both scales below through ``radius / 0.1``.
        target_radius: Scale ``target_radius / 0.1`` of the env's own object ranges.
        distractor_radius: Scale ``distractor_radius / 0.1`` of the distractor rectangle.
        obs_mode: ``"privileged"`` only.
        robots: The robot (one arm).
        **robosuite_kwargs: Further keywords of the robosuite env.

    Attributes:
        holds_gripper: Whether the action ends in one gripper command, which the hold band
            applies to (``True`` for the Panda).

    Raises:
        ValueError: For an unknown env, a two-arm env, a look-alike split, an unknown split,
            table or observation mode, or a distractor count out of range.
        SpawnError: If the distractors cannot be placed outside the keep-out.
    """

    metadata: dict[str, Any] = {"render_modes": [], "render_fps": 20}  # noqa: RUF012
    simulator = "robosuite-injected"

    def __init__(
        self,
        env_name: str = "Lift",
        *,
        split: str = "id",
        distractors: int = 4,
        table: str | Sequence[str] | None = None,
        spawn_radius: float | None = None,
        target_radius: float | None = None,
        distractor_radius: float | None = None,
        obs_mode: str = "privileged",
        robots: str = "Panda",
        **robosuite_kwargs: Any,
    ) -> None:
        reject_visual_mode(obs_mode)
        if obs_mode != "privileged":
            raise ValueError(
                f"InjectedRobosuiteScene builds the privileged state only, not {obs_mode!r}."
            )
        self.options = resolve_scene_options(
            ROBOSUITE_PRESETS,
            TABLE_TEXTURES,
            split=split,
            distractors=distractors,
            table=table,
            spawn_radius=spawn_radius,
            obs_mode=obs_mode,
            target_radius=target_radius,
            distractor_radius=distractor_radius,
        )
        if self.options.lookalike:
            raise ValueError(
                "Look-alike distractors are offered by the hand-wired robosuite scenes "
                "(TransMask/robosuite-lift-v0, -stack-v0, -push-v0), not by the injection."
            )
        self.env_name = env_name
        cls = injected_class(env_name)
        keywords: dict[str, Any] = {
            "robots": robots,
            "controller_configs": osc_pose_config() if robots == "Panda" else None,
            "has_renderer": False,
            "has_offscreen_renderer": False,
            "use_camera_obs": False,
            "use_object_obs": True,
            "reward_shaping": True,
            "ignore_done": True,
            "hard_reset": False,
            "control_freq": 20,
            "seed": 0,
        }
        keywords.update(robosuite_kwargs)
        self._env: Any = cls(
            distractors=self.options.distractors,
            tables=tuple(dict.fromkeys(self.options.tables)),
            distractor_scale=self.options.distractor_radius / _ID_RADIUS,
            range_scale=self.options.target_radius / _ID_RADIUS,
            **keywords,
        )
        if len(self._env.robots) != 1:
            self._env.close()
            raise ValueError(f"{env_name} has {len(self._env.robots)} arms; use a single-arm env.")
        observations = self._env.reset()
        self._object_keys = [
            name
            for name, observable in self._env._observables.items()
            if observable.modality == "object"
            and observable.is_enabled()
            and observable.is_active()
            and name in observations
        ]
        groups = [("robot", sum(np.size(observations[key]) for key in _ROBOT_OBSERVABLES), True)]
        groups += [(key, int(np.size(observations[key])), True) for key in self._object_keys]
        groups += [(f"distractor_{i}", 7, False) for i in range(self.options.distractors)]
        self.state_layout: StateLayout = StateLayout.from_sizes(groups)
        self.observation_space = spaces.Box(
            -np.inf, np.inf, shape=(self.state_layout.size,), dtype=np.float32
        )
        low, high = self._env.action_spec
        self._action_low = np.asarray(low, np.float32)
        self._action_high = np.asarray(high, np.float32)
        self.action_space = spaces.Box(self._action_low, self._action_high, dtype=np.float32)
        self.holds_gripper = _ends_in_one_gripper_command(
            self._env.robots[0], self._action_low.size
        )

    @property
    def robosuite_env(self) -> Any:
        """The injected robosuite env."""
        return self._env

    @property
    def keepout(self) -> KeepOut | None:
        """The last reset's distractor keep-out."""
        return self._env.keepout

    def distractor_positions(self) -> np.ndarray:
        """``(N, 3)`` world positions of the distractors now."""
        return np.array([self._env.sim.data.body_xpos[b] for b in self._env.distractor_body_ids])

    def _observation(self, observations: dict[str, Any]) -> np.ndarray:
        parts = [np.ravel(observations[key]) for key in (*_ROBOT_OBSERVABLES, *self._object_keys)]
        data = self._env.sim.data._data
        for body in self._env.distractor_body_ids:
            parts += [data.xpos[body], canonical_quat(data.xquat[body])]
        return np.concatenate(parts).astype(np.float32)

    def _info(self) -> dict[str, Any]:
        return {"success": bool(self._env._check_success()), "table": self._env.table}

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """New placement (the env's sampler, then the distractors) and texture from the seed."""
        super().reset(seed=seed)
        self._env.rng = np.random.default_rng(int(self.np_random.integers(2**63)))
        self._env.table = self.options.choose_table(self.np_random)
        observations = self._env.reset()
        return self._observation(observations), self._info()

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """One control step; never terminates (gymnasium's time limit truncates).

        A gripper command below the hold band holds the fingers (:attr:`holds_gripper`).
        """
        array = np.clip(np.asarray(action, dtype=np.float64), self._action_low, self._action_high)
        if self.holds_gripper:
            array = hold_gripper_band(array)
        observations, reward, _, _ = self._env.step(array)
        return self._observation(observations), float(reward), False, False, self._info()

    def set_table(self, table: str) -> None:
        """Switches the surface's texture until the next reset."""
        self._env.set_table(table)

    def close(self) -> None:
        """Frees the simulator."""
        if getattr(self, "_env", None) is not None:
            self._env.close()
            self._env = None
