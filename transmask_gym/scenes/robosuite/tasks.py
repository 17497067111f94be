"""robosuite tasks with distractors, switchable table textures and a spawn disc.

- :class:`SceneTaskMixin`: adds N distractor boxes, the table textures and a
  :class:`~transmask_gym.scenes.robosuite.placement.DiscSampler` to a single-arm robosuite task.
- :class:`TransMaskLift`, :class:`TransMaskStack`: robosuite's ``Lift`` and ``Stack`` with them.
- :class:`TransMaskPush`: push the cube onto a goal marker on the table (robosuite's table arena,
  ``BoxObject`` cube and a visual ``CylinderObject`` marker, placed by the same sampler).
- :data:`TASK_CLASSES`: task name to class.
- :func:`make_distractor_boxes`, :func:`declare_table_textures`: the distractor boxes and the
  table textures added to a robosuite model (shared with
  :mod:`~transmask_gym.scenes.robosuite.injection`, which adds them to any robosuite env).

Each task names its relevant objects through :meth:`SceneTaskMixin.target_body_id` and
:meth:`SceneTaskMixin.goal_position`. The table textures are declared in the model once; the
texture in use is switched on the live model (``mat_texid``), and re-applied after every reset so
that it also survives robosuite's ``hard_reset=True`` (which rebuilds the model).

robosuite is imported by this module: import it only where robosuite is used.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import numpy as np

from transmask_gym._gl import prepare_simulator

prepare_simulator("robosuite")  # the extra is there, the GL back end chosen: then robosuite

import robosuite  # noqa: E402
from robosuite.environments.manipulation.lift import Lift  # noqa: E402
from robosuite.environments.manipulation.stack import Stack  # noqa: E402
from robosuite.models.objects import BoxObject, CylinderObject  # noqa: E402
from robosuite.utils.mjcf_utils import CustomMaterial  # noqa: E402

from transmask_gym.scenes.colors import distractor_rgba  # noqa: E402
from transmask_gym.scenes.common import set_material_texture  # noqa: E402
from transmask_gym.scenes.robosuite.placement import DiscSampler  # noqa: E402
from transmask_gym.scenes.robosuite.presets import CUBE_HALF_SIZE, LIFT_HEIGHT, SPAWN_CENTER  # noqa: E402

__all__ = [
    "CUBE_YAW_SYMMETRY",
    "TABLE_MATERIAL",
    "TASK_CLASSES",
    "SceneTaskMixin",
    "TransMaskLift",
    "TransMaskPush",
    "TransMaskStack",
    "declare_table_textures",
    "make_distractor_boxes",
    "table_texture_name",
]

TABLE_MATERIAL = "table_ceramic"  # the table top's material in robosuite's TableArena
PUSH_GOAL_RADIUS = 0.03  # radius of the push goal marker; success within this xy distance
CUBE_YAW_SYMMETRY = 4  # a cube is the same cube after a quarter turn about the vertical
_TEXTURE_DIR = os.path.join(os.path.dirname(robosuite.__file__), "models", "assets", "textures")


def table_texture_name(table: str) -> str:
    """Name in the model of the texture declared for table texture ``table``."""
    return f"transmask-table-{table}"


def _redwood(name: str) -> Any:
    """The red-wood cube material of robosuite's cubes (the target's look)."""
    return CustomMaterial(
        texture="WoodRed",
        tex_name=f"{name}_redwood",
        mat_name=f"{name}_redwood_mat",
        tex_attrib={"type": "cube"},
        mat_attrib={"texrepeat": "1 1", "specular": "0.4", "shininess": "0.1"},
    )


def make_distractor_boxes(
    count: int, *, lookalike: bool = False, size: Sequence[float] | None = None
) -> list[Any]:
    """``count`` free distractor boxes named ``distractor<i>``.

    Args:
        count: Number of boxes.
        lookalike: Red-wood boxes of ``size`` (the target's look) instead of 2 cm cubes in the
            distractor palette's colours.
        size: Half sizes of a look-alike box (``None``: the 2 cm cube's).
    """
    cube = [CUBE_HALF_SIZE] * 3
    return [
        BoxObject(
            name=f"distractor{i}",
            size=list(size or cube) if lookalike else cube,
            rgba=[1, 0, 0, 1] if lookalike else list(distractor_rgba(i)),
            material=_redwood(f"distractor{i}") if lookalike else None,
        )
        for i in range(count)
    ]


def declare_table_textures(model: Any, tables: Sequence[str]) -> None:
    """Adds one cube texture per table texture (robosuite's own texture files) to ``model``."""
    import xml.etree.ElementTree as ET

    for table in tables:
        model.asset.append(
            ET.Element(
                "texture",
                attrib={
                    "name": table_texture_name(table),
                    "file": os.path.join(_TEXTURE_DIR, f"{table}.png"),
                    "type": "cube",
                },
            )
        )


class SceneTaskMixin:
    """Distractors, table textures and disc placement for a single-arm robosuite task.

    Args:
        distractors: Number of distractor boxes.
        lookalike: Distractors take the target's size, colour and material (else they are
            2 cm cubes in the distractor palette's colours).
        tables: Table textures to declare in the model (the first is shown until switched).
        spawn_radius: Radius of the spawn disc of the task's objects (target, goal), in metres.
        distractor_spawn_radius: Radius of the distractors' spawn disc; ``None``: ``spawn_radius``.
        **kwargs: robosuite's task keywords.
    """

    sim: Any
    model: Any
    rng: np.random.Generator
    table_offset: np.ndarray
    placement_initializer: Any

    def __init__(
        self,
        *,
        distractors: int = 4,
        lookalike: bool = False,
        tables: Sequence[str] = ("ceramic",),
        spawn_radius: float = 0.1,
        distractor_spawn_radius: float | None = None,
        **kwargs: Any,
    ) -> None:
        self.num_distractors = int(distractors)
        self.lookalike = bool(lookalike)
        self.tables = tuple(tables)
        self.table = self.tables[0]
        self.spawn_radius = float(spawn_radius)
        self.distractor_spawn_radius = (
            self.spawn_radius if distractor_spawn_radius is None else float(distractor_spawn_radius)
        )
        self.distractor_objects: list[Any] = []
        self.goal_marker: Any = None
        super().__init__(**kwargs)

    # --- per task -------------------------------------------------------------------------------
    def task_objects(self) -> list[Any]:
        """The task's own objects, in placement order."""
        raise NotImplementedError

    def target_body_id(self) -> int:
        """Body id of the object the robot manipulates."""
        raise NotImplementedError

    def goal_position(self) -> np.ndarray:
        """The task's goal position (world frame, xyz)."""
        raise NotImplementedError

    def _target_size(self) -> list[float]:
        """Half sizes (x, y, z) of the target cube; look-alike distractors take them."""
        return [CUBE_HALF_SIZE] * 3

    def _make_goal_marker(self) -> Any:
        """A joint-less visual object the sampler places with the others, or ``None``."""
        return None

    # --- model ----------------------------------------------------------------------------------
    def _load_model(self) -> None:
        super()._load_model()  # type: ignore[misc]
        self.distractor_objects = make_distractor_boxes(
            self.num_distractors, lookalike=self.lookalike, size=self._target_size()
        )
        self.goal_marker = self._make_goal_marker()
        markers = [] if self.goal_marker is None else [self.goal_marker]
        extras = [*markers, *self.distractor_objects]
        self.model.merge_objects(extras)
        self.model.mujoco_objects.extend(extras)
        self._declare_table_textures()
        self.placement_initializer = DiscSampler(
            "TransMaskSampler",
            [*self.task_objects(), *markers, *self.distractor_objects],
            center=SPAWN_CENTER,
            radius=self.spawn_radius,
            table_height=float(self.table_offset[2]),
            rng=self.rng,
            region_radii={
                obj.name: self.distractor_spawn_radius for obj in self.distractor_objects
            },
            # The task's cubes spawn in their fundamental yaw domain (see DiscSampler).
            yaw_symmetry={obj.name: CUBE_YAW_SYMMETRY for obj in self.task_objects()},
        )

    def _declare_table_textures(self) -> None:
        """Adds one cube texture per table texture to the model's assets; shows the first."""
        declare_table_textures(self.model, self.tables)
        for material in self.model.asset.iter("material"):
            if material.get("name") == TABLE_MATERIAL:
                material.set("texture", table_texture_name(self.table))

    def _setup_references(self) -> None:
        super()._setup_references()  # type: ignore[misc]
        model = self.sim.model
        self.distractor_body_ids = [
            model.body_name2id(obj.root_body) for obj in self.distractor_objects
        ]
        self.goal_marker_body_id = (
            None if self.goal_marker is None else model.body_name2id(self.goal_marker.root_body)
        )

    # --- reset ----------------------------------------------------------------------------------
    def set_table(self, table: str) -> None:
        """Shows table texture ``table`` (one of :attr:`tables`) from now on and after resets."""
        if table not in self.tables:
            raise ValueError(
                f"Table texture {table!r} is not declared in this scene; declared: "
                f"{list(self.tables)}."
            )
        self.table = table
        context = getattr(self.sim, "_render_context_offscreen", None)
        set_material_texture(
            self.sim.model._model,
            TABLE_MATERIAL,
            table_texture_name(table),
            contexts=() if context is None else (context.con,),
        )

    def _reset_internal(self) -> None:
        self.placement_initializer.rng = self.rng
        super()._reset_internal()  # type: ignore[misc]
        table_z = float(self.table_offset[2])
        for pos, _quat, obj in self.placement_initializer.markers.values():
            body = self.sim.model.body_name2id(obj.root_body)
            self.sim.model.body_pos[body] = [pos[0], pos[1], table_z + float(obj.top_offset[2])]
        self.set_table(self.table)


class TransMaskLift(SceneTaskMixin, Lift):
    """robosuite's ``Lift`` with distractors; goal: the cube's start raised by ``LIFT_HEIGHT``."""

    def task_objects(self) -> list[Any]:  # noqa: D102
        return [self.cube]

    def target_body_id(self) -> int:  # noqa: D102
        return int(self.cube_body_id)

    def _target_size(self) -> list[float]:
        return [float(v) for v in self.cube.size]

    def _reset_internal(self) -> None:
        super()._reset_internal()
        start = np.array(self.sim.data.get_joint_qpos(self.cube.joints[0])[:3])
        self._lift_goal = np.array([start[0], start[1], self.table_offset[2] + LIFT_HEIGHT])

    def goal_position(self) -> np.ndarray:  # noqa: D102
        return self._lift_goal.copy()


class TransMaskStack(SceneTaskMixin, Stack):
    """robosuite's ``Stack`` with distractors; goal: the base cube (cube B)."""

    def task_objects(self) -> list[Any]:  # noqa: D102
        return [self.cubeA, self.cubeB]

    def target_body_id(self) -> int:  # noqa: D102
        return int(self.cubeA_body_id)

    def goal_position(self) -> np.ndarray:  # noqa: D102
        return np.array(self.sim.data.body_xpos[self.cubeB_body_id])


class TransMaskPush(TransMaskLift):
    """Push the red cube onto a goal marker on the table (built on robosuite's ``Lift`` model).

    Success: the cube's centre lies within ``PUSH_GOAL_RADIUS`` of the marker's centre (xy) and
    the cube rests on the table. Shaped reward: reaching the cube plus approaching the goal.
    """

    def _make_goal_marker(self) -> Any:
        return CylinderObject(
            name="goal",
            size=[PUSH_GOAL_RADIUS, 0.001],
            rgba=[0.1, 0.9, 0.1, 0.6],
            obj_type="visual",
            joints=None,
        )

    def goal_position(self) -> np.ndarray:  # noqa: D102
        return np.array(self.sim.data.body_xpos[self.goal_marker_body_id])

    def _cube_to_goal(self) -> float:
        cube = self.sim.data.body_xpos[self.cube_body_id]
        return float(np.linalg.norm(cube[:2] - self.goal_position()[:2]))

    def _check_success(self) -> bool:
        cube_z = self.sim.data.body_xpos[self.cube_body_id][2]
        on_table = cube_z < self.table_offset[2] + 2.0 * float(self.cube.size[2]) + 0.01
        return bool(self._cube_to_goal() < PUSH_GOAL_RADIUS and on_table)

    def reward(self, action: Any = None) -> float:
        """1 on success, else (with shaping) reaching plus progress towards the goal, in [0, 1]."""
        if self._check_success():
            reward = 1.0
        elif self.reward_shaping:
            eef = self.sim.data.site_xpos[self.robots[0].eef_site_id["right"]]
            reach = np.linalg.norm(eef - self.sim.data.body_xpos[self.cube_body_id])
            reward = 0.3 * (1 - np.tanh(10.0 * reach)) + 0.6 * (
                1 - np.tanh(5.0 * self._cube_to_goal())
            )
        else:
            reward = 0.0
        return float(reward * (self.reward_scale if self.reward_scale is not None else 1.0))


TASK_CLASSES: dict[str, type[SceneTaskMixin]] = {
    "Lift": TransMaskLift,
    "Stack": TransMaskStack,
    "Push": TransMaskPush,
}
