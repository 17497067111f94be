"""The Meta-World TransMask scene: a gymnasium environment around Meta-World's own task env.

- :class:`MetaWorldScene`: distractors, table textures, ID/OOD spawn regions, privileged state,
  for the four hand-wired tasks (spawn discs) and every other MT50 task (Meta-World's own spawn
  range, distractors outside a per-task keep-out).

Example:
    >>> env = MetaWorldScene("push-v3", split="ood", distractors=2)
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape, info["table"], env.options.spawn_radius
    ((28,), 'marble', 0.2)
    >>> obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    >>> bool(info["success"]), env.observation_space.contains(obs)
    (False, True)
    >>> env.close()
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from typing import Any, ClassVar

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding

from transmask_gym.layout import StateLayout
from transmask_gym.observations.objects import (
    CameraRoles,
    VisualObject,
    robot_and_gripper,
    visual_object,
)
from transmask_gym.scenes.keepout import DistractorRegion, KeepOut, place_outside
from transmask_gym.scenes.metaworld.keepout import task_bodies, task_keepout
from transmask_gym.scenes.metaworld.model import (
    BLOCK_HALF_SIZE,
    FRONT_CAMERA,
    TABLE_MATERIAL,
    WRIST_CAMERA,
    SceneEdit,
    distractor_name,
    table_texture_name,
)
from transmask_gym.scenes.metaworld.placement import (
    CROWDED_WIDENING,
    DEFAULT_PLACEMENT,
    PRESET,
    placement_region,
    resolve_placement,
)
from transmask_gym.scenes.metaworld.randomize import MetaWorldRandomizer, parked_xy
from transmask_gym.scenes.metaworld.ranges import scaled_range
from transmask_gym.scenes.metaworld.rendering import SceneRenderer
from transmask_gym.scenes.metaworld.sim import make_metaworld_env
from transmask_gym.scenes.metaworld.spawn import Placement, SpawnPlan
from transmask_gym.scenes.metaworld.state import (
    NATIVE_SECOND_POSE,
    PrivilegedState,
    native_space,
)
from transmask_gym.scenes.metaworld.tasks import (
    METAWORLD_PRESETS,
    METAWORLD_TABLE_NAMES,
    METAWORLD_TASKS,
    get_task,
)
from transmask_gym.scenes.options import SceneOptions, reject_visual_mode, resolve_scene_options
from transmask_gym.scenes.randomization import (
    Randomization,
    RandomizationDraw,
    resolve_randomization,
)
from transmask_gym.scenes.sampling import SpawnError

__all__ = ["MetaWorldScene"]

_RGB_ROLE = 1  # mjtTextureRole.mjTEXROLE_RGB
_RANGE_RESET_ATTEMPTS = 10  # object draws per reset of a range task before a SpawnError


class MetaWorldScene(gymnasium.Env[np.ndarray, np.ndarray]):
    """A Meta-World task with distractors, a chosen table texture and a spawn region.

    Hand-wired tasks (pick-place, push, dial-turn, reach): the target and the goal (where the
    task samples one) spawn uniformly in a disc of ``target_radius``, the distractors in one of
    ``distractor_radius`` around the workspace centre (both ``spawn_radius`` unless set apart),
    without overlap (:mod:`~transmask_gym.scenes.metaworld.spawn`).

    Every other MT50 task (a range task, :func:`~transmask_gym.scenes.metaworld.tasks.range_task`):
    Meta-World draws the objects and the goal from the task's own range, widened about its centre
    by ``range_scale`` (default ``target_radius / 0.1``: 1 for ID, 2 for OOD;
    :mod:`~transmask_gym.scenes.metaworld.ranges`); the distractors are drawn in a rectangle
    (``distractor_placement``, :mod:`~transmask_gym.scenes.metaworld.placement`: a fixed table
    rectangle, or one around the target's spawn range; widened by ``distractor_radius / 0.1``)
    outside the episode's keep-out (:attr:`keepout`): the task's
    geometry, its objects, goal and the hand's path. Look-alike distractors are for the
    hand-wired tasks only. Meta-World's reset, reward and success code run
    unchanged; ``info["success"]`` is Meta-World's success flag, ``info["table"]`` the texture.

    Observations: ``obs_mode="privileged"`` gives the flat float32 state described by
    :attr:`state_layout` (:mod:`~transmask_gym.scenes.metaworld.state`); ``"native"`` gives
    Meta-World's 39-d observation (float32, goal visible).

    Rendering: ``render()`` returns an RGB image of ``camera`` (default: an added front camera;
    Meta-World's ``corner`` camera is turned right side up); :meth:`render_segmentation` returns
    per-pixel MuJoCo object ids and :attr:`object_geoms` names the geoms of each object.
    The visual state (``obs_mode="visual"`` / ``"boxes"`` through ``make_scene``) wraps the scene
    in :class:`~transmask_gym.observations.VisualObservation`, which reads
    :meth:`visual_objects` and :attr:`visual_cameras` (the front camera and a wrist camera).

    Args:
        task: Meta-World task of MT50 (``pick-place-v3``, ``push-v3``, ``dial-turn-v3`` and
            ``reach-v3`` are hand-wired; the registry registers the covered ones,
            :mod:`~transmask_gym.scenes.metaworld.coverage`).
        split: ``"id"`` (wood, 0.1 m), ``"ood"`` (marble, 0.2 m) or a one-factor split
            (``"ood-texture"``, ``"ood-distractors"``, ``"ood-target"``, ``"ood-lookalike"``, see
            :func:`~transmask_gym.scenes.options.factor_presets`): the preset the other options
            start from.
        distractors: Number of distractors, 0 to 8.
        table: Texture name, or several to draw one per reset; ``None`` keeps the split's.
        spawn_radius: Spawn disc radius in metres of every object; ``None`` keeps the split's.
        lookalike: Distractors copy the target's shape and colour in every split (``False``: as
            the split says; only ``ood-lookalike`` turns them into look-alikes).
        obs_mode: ``"privileged"`` or ``"native"``.
        render_mode: ``None`` or ``"rgb_array"``.
        camera: Camera name for ``render()``.
        width: Render width in pixels.
        height: Render height in pixels.
        target_radius: Spawn radius of the target and the goal alone (wins over
            ``spawn_radius``); ``None`` keeps the split's.
        distractor_radius: Spawn radius of the distractors alone; ``None`` keeps the split's.
        distractor_range: ``(low, high)``: draw the number of active distractors per reset
            (``distractors`` is then the maximum; unused slots are parked, see
            :mod:`~transmask_gym.scenes.randomization`).
        distractor_colors: Draw the distractors' colours per reset.
        light_intensity: ``(low, high)`` factor on every light, drawn per reset.
        light_direction: Largest tilt (degrees) of the directional lights, drawn per reset.
        range_scale: Range tasks: the factor on the half-widths of the task's own spawn range
            (``None``: ``target_radius / 0.1``, so 1 in ID and 2 in the OOD target splits).
        distractor_placement: Range tasks: where the distractors are drawn, ``"region"`` (a
            fixed table rectangle), ``"near-target"`` (around the target's spawn range, so
            their coordinates overlap the target's) or ``"near-path"`` (around the target's
            range and the hand's start), or ``"preset"`` (the task's measured confusing
            placement, :func:`~transmask_gym.scenes.metaworld.placement.distractor_preset`; on
            a hand-wired task, its disc); ``None``: ``"region"``.

    With any randomisation, ``info["randomization"]`` of ``reset`` and ``step`` records the
    episode's draw.

    Raises:
        ValueError: For an unknown task, split, table, observation or render mode, a distractor
            count out of range, or a spawn radius beyond the robot's reach.
        SpawnError: If the spawn radius is too small to fit the objects, or (range tasks) the
            distractors cannot be placed outside the keep-out.
    """

    simulator: ClassVar[str] = "metaworld"
    visual_cameras: ClassVar[CameraRoles] = CameraRoles(env=FRONT_CAMERA, ego=WRIST_CAMERA)
    geom_groups: ClassVar[tuple[int, ...]] = (0, 1, 2)
    site_groups: ClassVar[tuple[int, ...]] = (0, 1, 2)
    metadata = {"render_modes": ["rgb_array"], "render_fps": 80}  # noqa: RUF012

    def __init__(
        self,
        task: str = "pick-place-v3",
        *,
        split: str = "id",
        distractors: int = 4,
        table: str | Sequence[str] | None = None,
        spawn_radius: float | None = None,
        lookalike: bool = False,
        obs_mode: str = "privileged",
        render_mode: str | None = None,
        camera: str = FRONT_CAMERA,
        width: int = 224,
        height: int = 224,
        distractor_range: Sequence[int] | None = None,
        distractor_colors: bool = False,
        light_intensity: Sequence[float] | None = None,
        light_direction: float | None = None,
        target_radius: float | None = None,
        distractor_radius: float | None = None,
        range_scale: float | None = None,
        distractor_placement: str | None = None,
    ) -> None:
        self.task = get_task(task)
        reject_visual_mode(obs_mode)
        self.options: SceneOptions = resolve_scene_options(
            METAWORLD_PRESETS,
            tuple(METAWORLD_TABLE_NAMES),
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
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(
                f"Unknown render_mode {render_mode!r}; choose None or one of "
                f"{self.metadata['render_modes']}."
            )
        self.render_mode = render_mode
        self._ranged = self.task.spawn == "range"
        self._plan: SpawnPlan | None = None
        self.distractor_placement: str | None = None
        placement = resolve_placement(distractor_placement or DEFAULT_PLACEMENT, self.task.name)
        if self._ranged:
            self.distractor_placement = placement
            if self.options.lookalike:
                raise ValueError(
                    "Look-alike distractors (split 'ood-lookalike' or lookalike=True) are made "
                    f"for the hand-wired tasks {list(METAWORLD_TASKS)}; {self.task.name} has no "
                    "single target body to copy. Use another split."
                )
        else:
            if distractor_placement not in (None, PRESET):  # a preset here is the disc
                raise ValueError(
                    f"distractor_placement applies to range tasks; {self.task.name} draws its "
                    "distractors in the target's own disc: set distractor_radius instead."
                )
            if range_scale is not None:
                raise ValueError(
                    f"range_scale applies to range tasks; {self.task.name} spawns in a disc: "
                    "set spawn_radius or target_radius instead."
                )
            self._plan = SpawnPlan.for_task(
                self.task,
                radius=self.options.target_radius,
                distractors=self.options.distractors,
                lookalike=self.options.lookalike,
                distractor_spawn_radius=self.options.distractor_radius,
            )
        rest_z = self.task.object_z if self.options.lookalike else BLOCK_HALF_SIZE
        self._rest_z = rest_z
        self._mw = make_metaworld_env(
            self.task.name,
            SceneEdit(
                distractors=self.options.distractors,
                lookalike=self.options.lookalike,
                target_joint=self.task.target_joint,
                rest_z=rest_z,
                width=int(width),
                height=int(height),
            ),
        )
        model = self._mw.model
        self._table_material = model.material(TABLE_MATERIAL).id
        self._table_textures = {
            name: model.texture(table_texture_name(name)).id for name in METAWORLD_TABLE_NAMES
        }
        self._distractor_bodies = [
            model.body(distractor_name(i)).id for i in range(self.options.distractors)
        ]
        self._placement: Placement | None = None
        self._randomizer = MetaWorldRandomizer(model, self._distractor_bodies)
        self._draw: RandomizationDraw | None = None
        self._keepout: KeepOut | None = None
        self._rng: np.random.Generator = np.random.default_rng(0)
        self.range_scale: float | None = None
        second_object = False
        target_body: int | None = None
        if self._ranged:
            id_radius = METAWORLD_PRESETS["id"].spawn_radius
            scale = self.options.target_radius / id_radius if range_scale is None else range_scale
            own_low, own_high = self._mw._random_reset_space.low, self._mw._random_reset_space.high
            low, high = scaled_range(own_low, own_high, scale)
            self.range_scale = float(scale)
            self._mw._random_reset_space = spaces.Box(low, high, dtype=np.float64)
            self._mw._freeze_rand_vec = False
            self._mw.seeded_rand_vec = True
            hand_xy = tuple(float(value) for value in self._mw.hand_init_pos[:2])
            scales = (1.0,) if placement == "region" else (1.0, CROWDED_WIDENING)
            self._regions = tuple(
                placement_region(
                    placement,
                    own_low[:2],
                    own_high[:2],
                    widen * self.options.distractor_radius / id_radius,
                    hand_xy=hand_xy,
                )
                for widen in scales
            )
            self._target_bodies = task_bodies(model, set(self._distractor_bodies))
            self._mw.scene_distractor_placer = self._place_distractors
            self._mw.np_random, _ = seeding.np_random(0)
            probe, _ = self._mw.reset()  # checks that the distractors fit; finds a 2nd object
            second_object = bool(np.any(probe[NATIVE_SECOND_POSE] != 0.0))
        else:
            target_body = int(model.jnt_bodyid[model.joint(self.task.target_joint).id])
            self._target_bodies = [target_body]
        self._target_body = target_body
        self._state = PrivilegedState(
            target_body, self._distractor_bodies, self.task.target_relevant, second_object
        )
        self.state_layout: StateLayout = self._state.layout
        self.action_space = spaces.Box(-1.0, 1.0, shape=(4,), dtype=np.float32)
        self.observation_space: spaces.Box
        if self.options.obs_mode == "privileged":
            self.observation_space = self._state.space
        else:
            self.observation_space = native_space(self._mw.sawyer_observation_space)
        self._renderer = SceneRenderer(model, camera=camera, width=int(width), height=int(height))
        self.table = self.options.tables[0]
        self.set_table(self.table)

    # -- simulator access ---------------------------------------------------------------------

    @property
    def model(self) -> Any:
        """The scene's ``mujoco.MjModel``."""
        return self._mw.model

    @property
    def data(self) -> Any:
        """The scene's ``mujoco.MjData``."""
        return self._mw.data

    @property
    def metaworld_env(self) -> Any:
        """The wrapped Meta-World environment instance."""
        return self._mw

    @property
    def placement(self) -> Placement | None:
        """The positions sampled at the last reset."""
        return self._placement

    @property
    def object_geoms(self) -> dict[str, np.ndarray]:
        """Geom ids per object (``"target"``, ``"distractor_i"``, ``"table"``), for segmentation."""
        bodies = {
            "target": self._target_bodies,
            **{distractor_name(i): [body] for i, body in enumerate(self._distractor_bodies)},
            "table": [self.model.body("tablelink").id],
        }
        return {
            name: np.flatnonzero(np.isin(self.model.geom_bodyid, ids))
            for name, ids in bodies.items()
        }

    @property
    def distractor_region(self) -> DistractorRegion | None:
        """Range tasks: the rectangle the distractors are drawn in (``None``: hand-wired)."""
        return self._regions[0] if self._ranged else None

    @property
    def keepout(self) -> KeepOut | None:
        """Range tasks: the last reset's distractor keep-out (``None`` for hand-wired tasks)."""
        return self._keepout

    def visual_objects(self) -> tuple[VisualObject, ...]:
        """The objects the visual state boxes: robot, gripper, target, distractors, goal, table.

        The goal is Meta-World's ``goal`` site (a visible sphere in pick-place and push); it is
        left out where the site is hidden.
        """
        model = self.model
        robot, gripper = robot_and_gripper(model, model.body("hand").id)
        objects = [robot, gripper, visual_object(model, "target", self._target_bodies, True)]
        objects += [
            visual_object(model, distractor_name(i), [body], False)
            for i, body in enumerate(self._distractor_bodies)
        ]
        goal = _site_id(model, "goal")
        if (
            goal is not None
            and model.site_rgba[goal, 3] > 0
            and model.site_group[goal] in self.site_groups
        ):
            objects.append(
                VisualObject("goal", np.zeros(0, np.int64), True, sites=np.array([goal]))
            )
        objects.append(visual_object(model, "table", [model.body("tablelink").id], False))
        return tuple(objects)

    # -- table texture ------------------------------------------------------------------------

    def set_table(self, table: str) -> None:
        """Switches the table texture (a ``mat_texid`` write: no model rebuild, no re-upload).

        Raises:
            ValueError: For an unknown texture; the message lists the known ones.
        """
        if table not in self._table_textures:
            raise ValueError(
                f"Unknown table texture {table!r}; known textures: {list(self._table_textures)}."
            )
        self.model.mat_texid[self._table_material, _RGB_ROLE] = self._table_textures[table]
        self.table = table

    # -- gymnasium API ------------------------------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Draws a texture and positions from the env's ``np_random`` and resets Meta-World.

        Args:
            seed: Seeds the scene's generator (and Meta-World's) when given.
            options: ``{"table": name}`` forces this episode's texture.

        Returns:
            The first observation and ``info`` with ``"success"`` and ``"table"``.
        """
        super().reset(seed=seed)
        if seed is not None:
            self._mw.np_random, _ = seeding.np_random(seed)
        drawn = self.options.choose_table(self.np_random)  # drawn even when forced: same stream
        self.set_table(str((options or {}).get("table") or drawn))
        if self._plan is None:  # a range task: Meta-World draws, the hook places distractors
            if self.randomization.enabled:
                self._draw = self.randomization.draw(self.np_random, self._randomizer.n_lights)
                self._randomizer.apply(self._draw)
            self._rng = self.np_random
            native = self._reset_range_task()
            return self._observe(native), self._info({"success": False})
        placement = self._plan.sample(self.np_random)
        self._placement = placement
        target = np.array([*placement.target_xy, self.task.object_z])
        rand_vec = (
            target if placement.goal_xyz is None else np.concatenate((target, placement.goal_xyz))
        )
        self._mw._last_rand_vec = rand_vec
        distractors_xy = placement.distractors_xy
        if self.randomization.enabled:
            self._draw = self.randomization.draw(self.np_random, self._randomizer.n_lights)
            self._randomizer.apply(self._draw)
            distractors_xy = distractors_xy.copy()
            for index in set(range(len(distractors_xy))) - set(self._draw.active):
                distractors_xy[index] = parked_xy(index)
        self._mw.scene_distractor_xyz = np.column_stack(
            (distractors_xy, np.full(len(distractors_xy), self._rest_z))
        )
        native, _ = self._mw.reset()
        return self._observe(native), self._info({"success": False})

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Steps Meta-World; never terminates or truncates (gymnasium's ``TimeLimit`` does)."""
        native, reward, _terminated, _truncated, info = self._mw.step(
            np.asarray(action, dtype=np.float64)
        )
        info = dict(info)
        info["success"] = bool(info["success"])
        return self._observe(native), float(reward), False, False, self._info(info)

    def render(self) -> np.ndarray | None:
        """An RGB image (H, W, 3) of the camera when ``render_mode="rgb_array"``."""
        if self.render_mode is None:
            gymnasium.logger.warn(
                "render() was called without a render_mode; make the scene with "
                'render_mode="rgb_array".'
            )
            return None
        return self._renderer.rgb(self.data)

    def render_segmentation(self, camera: str | None = None) -> np.ndarray:
        """Per-pixel MuJoCo object ids of the camera's view.

        Returns:
            ``(H, W, 2)`` int32: channel 0 the object id (a geom id where channel 1 is
            ``mujoco.mjtObj.mjOBJ_GEOM``), channel 1 the object type; ``-1`` for background.
            Map geom ids to objects with :attr:`object_geoms`.
        """
        return self._renderer.segmentation(self.data, camera=camera)

    def close(self) -> None:
        """Frees the GL context and Meta-World's renderer."""
        self._renderer.close()
        self._mw.close()

    def _info(self, info: dict[str, Any]) -> dict[str, Any]:
        info["table"] = self.table
        if self._draw is not None:
            info["randomization"] = self._draw.to_info()
        return info

    def _place_distractors(self, native: np.ndarray) -> np.ndarray:
        """Range tasks: distractor positions (xyz) clear of this reset's keep-out."""
        second = native[NATIVE_SECOND_POSE][:3]
        objects = [native[4:6]] + ([second[:2]] if np.any(second != 0.0) else [])
        keepout = task_keepout(
            self.model,
            self.data,
            spec=self.task.keepout,
            bodies=self._target_bodies,
            hand_xy=np.asarray(self._mw.hand_init_pos)[:2],
            objects_xy=np.asarray(objects),
            goal_xy=native[36:38],
        )
        xy = self._place_in_regions(keepout)
        self._keepout = keepout
        self._placement = Placement(
            target_xy=native[4:6].copy(), goal_xyz=native[36:39].copy(), distractors_xy=xy
        )
        xy = xy.copy()
        if self._draw is not None:
            for index in set(range(len(xy))) - set(self._draw.active):
                xy[index] = parked_xy(index)
        return np.column_stack((xy, np.full(len(xy), self._rest_z)))

    def _reset_range_task(self) -> np.ndarray:
        """Resets a range task, drawing its objects again where their distractors do not fit.

        Meta-World draws the objects, then the hook places the distractors around them; a rare
        draw (objects and goal crowding the distractors' region) leaves no room for them. The
        episode's objects are then drawn again from the same generators (so the same seed gives
        the same episode), at most :data:`_RANGE_RESET_ATTEMPTS` times.
        """
        for _ in range(_RANGE_RESET_ATTEMPTS - 1):
            try:
                native, _ = self._mw.reset()
                return np.asarray(native)
            except SpawnError:
                continue
        native, _ = self._mw.reset()  # the last draw: its SpawnError reaches the caller
        return np.asarray(native)

    def _place_in_regions(self, keepout: KeepOut) -> np.ndarray:
        """Distractor xy in the placement's rectangle; widened once where the keep-out crowds it."""
        place = functools.partial(
            place_outside,
            self._rng,
            keepout=keepout,
            count=self.options.distractors,
            footprint=BLOCK_HALF_SIZE * np.sqrt(2.0),
            task=self.task.name,
        )
        for region in self._regions[:-1]:
            try:
                return place(region)
            except SpawnError:
                continue
        return place(self._regions[-1])

    def _observe(self, native: np.ndarray) -> np.ndarray:
        if self.options.obs_mode == "native":
            space = self.observation_space
            return np.clip(np.asarray(native, dtype=np.float32), space.low, space.high)
        return self._state.build(native, self.data)


def _site_id(model: Any, name: str) -> int | None:
    """The id of site ``name``, ``None`` where the model has none."""
    try:
        return int(model.site(name).id)
    except KeyError:
        return None
