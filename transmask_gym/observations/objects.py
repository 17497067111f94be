"""What a visual state sees: the named objects of a scene, its cameras, and which geoms show.

- :class:`VisualObject`: one object of a scene (its geoms and sites) and its ground-truth relevance.
- :class:`CameraRoles`: the scene camera (``env``) and the wrist camera (``ego``), by MuJoCo name.
- :class:`VisualScene`: the protocol a scene implements to be wrapped (model, data, objects,
  cameras, visible geom and site groups).
- :func:`subtree_bodies`: a body and every body below it.
- :func:`body_elements`: the visible geoms (and sites) of some bodies.
- :func:`visual_object`: a :class:`VisualObject` from the subtrees of some bodies.
- :func:`robot_and_gripper`: the robot arm and its gripper, split at the gripper's root body.
- :func:`object_lookup`: per-geom and per-site object index arrays, for segmentation images.

Example:
    >>> import mujoco
    >>> xml = '''<mujoco><worldbody><body name="a"><geom size="0.1"/>
    ...   <body name="b"><geom size="0.1" group="3"/><geom size="0.1"/></body></body>
    ...   </worldbody></mujoco>'''
    >>> model = mujoco.MjModel.from_xml_string(xml)
    >>> subtree_bodies(model, model.body("a").id).tolist()
    [1, 2]
    >>> body_elements(model, [2], geom_groups=(0, 1, 2)).geoms.tolist()
    [2]
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

__all__ = [
    "DEFAULT_GEOM_GROUPS",
    "DEFAULT_SITE_GROUPS",
    "CameraRoles",
    "VisualObject",
    "VisualScene",
    "body_elements",
    "object_lookup",
    "robot_and_gripper",
    "subtree_bodies",
    "visual_object",
]

DEFAULT_GEOM_GROUPS: tuple[int, ...] = (0, 1, 2)
"""MuJoCo's default visible geom groups (``mjvOption.geomgroup``)."""

DEFAULT_SITE_GROUPS: tuple[int, ...] = (0, 1, 2)
"""MuJoCo's default visible site groups (``mjvOption.sitegroup``)."""


@dataclass(frozen=True)
class VisualObject:
    """One object of a scene as the cameras see it.

    Attributes:
        name: Object name, used in the layout's group names (``box/<name>/<camera>``).
        geoms: Geom ids that belong to it (visible ones only).
        relevant: Ground truth: whether the expert's action depends on the object.
        sites: Site ids that belong to it (e.g. Meta-World's goal marker is a site).
    """

    name: str
    geoms: np.ndarray
    relevant: bool
    sites: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))

    def __post_init__(self) -> None:
        if not self.name or "/" in self.name:
            raise ValueError(f"VisualObject.name must be non-empty without '/', got {self.name!r}.")
        object.__setattr__(self, "geoms", np.asarray(self.geoms, dtype=np.int64).ravel())
        object.__setattr__(self, "sites", np.asarray(self.sites, dtype=np.int64).ravel())
        if self.geoms.size == 0 and self.sites.size == 0:
            raise ValueError(f"VisualObject {self.name!r} has no geoms or sites to see.")


@dataclass(frozen=True)
class CameraRoles:
    """The two cameras of the visual state, by MuJoCo camera name.

    Attributes:
        env: A static camera that sees the workspace.
        ego: A camera on the gripper (wrist / eye-in-hand).
    """

    env: str
    ego: str

    def items(self) -> tuple[tuple[str, str], ...]:
        """``(role, camera name)`` pairs, ``env`` first."""
        return (("env", self.env), ("ego", self.ego))


@runtime_checkable
class VisualScene(Protocol):
    """What a scene offers so that :mod:`transmask_gym.observations` can wrap it."""

    @property
    def model(self) -> Any:
        """The live ``mujoco.MjModel`` (may be replaced, e.g. by a hard reset)."""
        ...

    @property
    def data(self) -> Any:
        """The live ``mujoco.MjData``."""
        ...

    visual_cameras: CameraRoles
    geom_groups: tuple[int, ...]
    site_groups: tuple[int, ...]

    def visual_objects(self) -> tuple[VisualObject, ...]:
        """The scene's objects, in layout order (robot, gripper, target, ..., table)."""
        ...


def subtree_bodies(model: Any, root: int) -> np.ndarray:
    """Ids of body ``root`` and every body below it, sorted."""
    parents = np.asarray(model.body_parentid)
    inside = np.zeros(model.nbody, dtype=bool)
    inside[root] = True
    for body in range(root + 1, model.nbody):  # MuJoCo orders children after their parents
        inside[body] = inside[parents[body]] and body != 0
    return np.flatnonzero(inside)


@dataclass(frozen=True)
class _Elements:
    geoms: np.ndarray
    sites: np.ndarray


def body_elements(
    model: Any,
    bodies: Iterable[int],
    *,
    geom_groups: Sequence[int] = DEFAULT_GEOM_GROUPS,
    sites: bool = False,
    site_groups: Sequence[int] = DEFAULT_SITE_GROUPS,
) -> _Elements:
    """The visible geoms (and, with ``sites=True``, sites) of ``bodies``.

    A geom is visible when its group is in ``geom_groups`` and its alpha is positive.
    """
    body_set = np.zeros(model.nbody, dtype=bool)
    body_set[np.asarray(list(bodies), dtype=np.int64)] = True
    geom_ok = (
        body_set[model.geom_bodyid]
        & np.isin(model.geom_group, np.asarray(geom_groups))
        & (model.geom_rgba[:, 3] > 0)
    )
    site_ids = np.zeros(0, dtype=np.int64)
    if sites:
        site_ok = (
            body_set[model.site_bodyid]
            & np.isin(model.site_group, np.asarray(site_groups))
            & (model.site_rgba[:, 3] > 0)
        )
        site_ids = np.flatnonzero(site_ok)
    return _Elements(np.flatnonzero(geom_ok), site_ids)


def visual_object(
    model: Any,
    name: str,
    roots: Iterable[int],
    relevant: bool,
    *,
    geom_groups: Sequence[int] = DEFAULT_GEOM_GROUPS,
    exclude: Iterable[int] = (),
) -> VisualObject:
    """The object made of the visible geoms of ``roots`` and every body below them.

    Args:
        model: The ``mujoco.MjModel``.
        name: Object name.
        roots: Root body ids.
        relevant: Ground-truth relevance.
        geom_groups: Visible geom groups.
        exclude: Bodies (with their subtrees) to leave out.
    """
    bodies: set[int] = set()
    for root in roots:
        bodies.update(int(b) for b in subtree_bodies(model, int(root)))
    for root in exclude:
        bodies.difference_update(int(b) for b in subtree_bodies(model, int(root)))
    elements = body_elements(model, sorted(bodies), geom_groups=geom_groups)
    return VisualObject(name, elements.geoms, relevant)


def robot_and_gripper(
    model: Any, gripper_root: int, *, geom_groups: Sequence[int] = DEFAULT_GEOM_GROUPS
) -> tuple[VisualObject, VisualObject]:
    """``robot`` (the arm's tree without the gripper) and ``gripper`` (the gripper's subtree).

    The arm's tree is the subtree of the gripper's top-most ancestor below the world body.
    Both are relevant.
    """
    parents = np.asarray(model.body_parentid)
    base = int(gripper_root)
    while parents[base] != 0:
        base = int(parents[base])
    robot = visual_object(
        model, "robot", [base], True, geom_groups=geom_groups, exclude=[gripper_root]
    )
    gripper = visual_object(model, "gripper", [gripper_root], True, geom_groups=geom_groups)
    return robot, gripper


def object_lookup(model: Any, objects: Sequence[VisualObject]) -> tuple[np.ndarray, np.ndarray]:
    """Object index per geom and per site (``-1``: no object), for segmentation images.

    Returns:
        ``(geom_to_object, site_to_object)``, each with one trailing ``-1`` entry so that a
        background id of ``-1`` indexes it.
    """
    geom_map = np.full(model.ngeom + 1, -1, dtype=np.int64)
    site_map = np.full(model.nsite + 1, -1, dtype=np.int64)
    for index, obj in enumerate(objects):
        if obj.geoms.size and int(obj.geoms.max()) >= model.ngeom:
            raise ValueError(f"VisualObject {obj.name!r} names a geom id beyond the model's.")
        geom_map[obj.geoms] = index
        site_map[obj.sites] = index
    return geom_map, site_map
