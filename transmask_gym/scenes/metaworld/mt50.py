"""The 50 Meta-World v3 tasks of MT50, their families and keep-out settings (data only).

- :data:`MT50_TASKS`: the task names, in Meta-World's own order (``metaworld.env_dict``).
- :class:`KeepOutSpec`: how far distractors keep from a task's objects, goal and hand path.
- :data:`DEFAULT_KEEPOUT`, :data:`KEEPOUT_OVERRIDES`: the default and the per-task settings.
- :data:`IRRELEVANT_TARGET`: tasks whose Meta-World object plays no part in the task.
- :func:`keepout_spec`: the keep-out settings of one task.
- :func:`task_family`: the family of a task (its first word, with ``pick``/``peg``/... kept).

Example:
    >>> len(MT50_TASKS), task_family("button-press-topdown-wall-v3"), task_family("bin-picking-v3")
    (50, 'button', 'bin')
    >>> keepout_spec("push-v3") == DEFAULT_KEEPOUT
    True
"""

from __future__ import annotations

from dataclasses import dataclass, replace

__all__ = [
    "DEFAULT_KEEPOUT",
    "IRRELEVANT_TARGET",
    "KEEPOUT_OVERRIDES",
    "MT50_TASKS",
    "KeepOutSpec",
    "keepout_spec",
    "task_family",
]

MT50_TASKS: tuple[str, ...] = (
    "assembly-v3",
    "basketball-v3",
    "bin-picking-v3",
    "box-close-v3",
    "button-press-topdown-v3",
    "button-press-topdown-wall-v3",
    "button-press-v3",
    "button-press-wall-v3",
    "coffee-button-v3",
    "coffee-pull-v3",
    "coffee-push-v3",
    "dial-turn-v3",
    "disassemble-v3",
    "door-close-v3",
    "door-lock-v3",
    "door-open-v3",
    "door-unlock-v3",
    "hand-insert-v3",
    "drawer-close-v3",
    "drawer-open-v3",
    "faucet-open-v3",
    "faucet-close-v3",
    "hammer-v3",
    "handle-press-side-v3",
    "handle-press-v3",
    "handle-pull-side-v3",
    "handle-pull-v3",
    "lever-pull-v3",
    "pick-place-wall-v3",
    "pick-out-of-hole-v3",
    "pick-place-v3",
    "plate-slide-v3",
    "plate-slide-side-v3",
    "plate-slide-back-v3",
    "plate-slide-back-side-v3",
    "peg-insert-side-v3",
    "peg-unplug-side-v3",
    "soccer-v3",
    "stick-push-v3",
    "stick-pull-v3",
    "push-v3",
    "push-wall-v3",
    "push-back-v3",
    "reach-v3",
    "reach-wall-v3",
    "shelf-place-v3",
    "sweep-into-v3",
    "sweep-v3",
    "window-open-v3",
    "window-close-v3",
)
"""Every MT50 task, as ``metaworld.env_dict.ALL_V3_ENVIRONMENTS`` lists them."""


@dataclass(frozen=True)
class KeepOutSpec:
    """How far (metres, in the table plane) distractors keep from what the task needs.

    The keep-out of one episode (:mod:`~transmask_gym.scenes.metaworld.keepout`) is the union of:
    the xy bounding box of every geom of the task's own bodies that reaches down to the table,
    grown by ``geometry_margin``; a disc of ``object_radius`` around each object position and of
    ``goal_radius`` around the goal; and a corridor of half-width ``path_width`` along the hand's
    path in the plane (hand start -> object(s) -> goal). A distractor's footprint must clear
    all of it.

    Attributes:
        object_radius: Disc radius around every task object position.
        goal_radius: Disc radius around the goal.
        path_width: Half-width of the hand-path corridor.
        geometry_margin: Growth of the task geometry's bounding boxes.
        geometry_height: Geoms whose lowest point is above this height (m) are left out (they
            hover over the table, e.g. a shelf board, and cannot touch a resting distractor).
        surface_extent: Geoms wider than this (xy half-extent, m) are surfaces the objects
            stand on (pick-out-of-hole's table top with its hole), not obstacles: left out.
    """

    object_radius: float = 0.08
    goal_radius: float = 0.06
    path_width: float = 0.05
    geometry_margin: float = 0.02
    geometry_height: float = 0.08
    surface_extent: float = 0.3


DEFAULT_KEEPOUT = KeepOutSpec()
"""The keep-out settings of every task without an override."""

KEEPOUT_OVERRIDES: dict[str, dict[str, float]] = {
    # Sweeping and side pushes move the object along the table beyond the goal disc.
    "sweep-v3": {"path_width": 0.08},
    "sweep-into-v3": {"path_width": 0.08},
    # The hammer's head swings beside the hand: widen the corridor to the nail.
    "hammer-v3": {"path_width": 0.08},
    # The handle swings shut along an arc that bulges up to ~0.11 m off the straight corridor.
    "door-close-v3": {"path_width": 0.15},
    # The kicked ball rolls on along the line to the goal and beyond it into the net.
    "soccer-v3": {"path_width": 0.1, "goal_radius": 0.15},
    # Long sticks are carried sideways to a thermos.
    "stick-push-v3": {"path_width": 0.08, "object_radius": 0.12},
    "stick-pull-v3": {"path_width": 0.08, "object_radius": 0.12},
}
"""Per-task changes to :data:`DEFAULT_KEEPOUT` (field name -> value)."""

IRRELEVANT_TARGET: frozenset[str] = frozenset({"reach-v3", "reach-wall-v3"})
"""Tasks whose Meta-World object (the puck) is never touched: its pose is marked irrelevant."""


def keepout_spec(task: str) -> KeepOutSpec:
    """The keep-out settings of ``task`` (the default with the task's override applied)."""
    return replace(DEFAULT_KEEPOUT, **KEEPOUT_OVERRIDES.get(task, {}))


def task_family(task: str) -> str:
    """The family of ``task``: its first word (``"door-open-v3"`` -> ``"door"``)."""
    return task.removesuffix("-v3").split("-")[0]
