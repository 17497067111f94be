"""Where a Meta-World range task's distractors are drawn: the ``distractor_placement`` option.

- :data:`DISTRACTOR_PLACEMENTS`: the placements a range task offers.
- :data:`DEFAULT_PLACEMENT`: the placement when none is asked for (today's rectangle).
- :data:`NEAR_TARGET_MARGIN`: how far beyond the target's spawn range ``near-target`` reaches.
- :data:`CROWDED_WIDENING`: how much a crowded ``near-*`` rectangle is widened in one episode.
- :data:`PRESET`: the ``distractor_placement`` value that picks the task's preset.
- :class:`DistractorPreset` / :data:`DISTRACTOR_PRESETS`: per task, the placement (and count)
  under which plain BC was measured to be confused by the distractors.
- :func:`distractor_preset`: one task's preset (a fallback for a task not measured).
- :func:`check_placement`: validates a placement name (a clear error lists the known ones).
- :func:`resolve_placement`: a placement name with ``"preset"`` resolved for one task.
- :func:`placement_region`: the rectangle of one placement at one scale.

``"region"`` is the fixed table rectangle of
:func:`~transmask_gym.scenes.metaworld.keepout.distractor_region`, the same for every task.
``"near-target"`` is a rectangle around the target object's own spawn range (the first xyz block
of Meta-World's reset range, before any OOD widening), grown by :data:`NEAR_TARGET_MARGIN` on
every side: the distractors then start where the target does, so their coordinates overlap the
target's. ``"near-path"`` also takes in the hand's start (the smallest rectangle holding both,
grown the same way): the distractors flank the hand's way to the target, which leaves room for
them where the target is a fixture whose body fills the ``near-target`` rectangle (a button, a
drawer, a door). Every rectangle is widened about its centre by ``scale`` (1 in ID, 2 for
``ood-distractors``) and kept within the hand's reach; the episode's keep-out still applies, so
the expert's path stays clear. Where an episode's keep-out leaves a ``near-*`` rectangle too
little room for every distractor, the scene draws that episode's distractors from the rectangle
widened by :data:`CROWDED_WIDENING` (``region`` has no such fallback: it is never crowded).

``"preset"`` resolves, per task, to the placement of :data:`DISTRACTOR_PRESETS`: the one under
which plain BC (50 demonstrations) lost the most to ``ood-distractors`` while the scripted expert
kept its success, chosen from the records of ``benchmarks/distractor_confusion.py``
(``benchmarks/results/confusion/``; the choice and the numbers are in ``docs/design/scenes.md``).
The default stays ``"region"`` so that a scene built without the option, and every stored sweep
cell, means what it meant before. A preset's ``distractors`` is the count it was measured with;
the scene does not impose it (``distractors`` stays the caller's), a benchmark passes it.

Example:
    >>> placement_region("near-target", (-0.1, 0.6), (0.1, 0.7), 1.0)
    DistractorRegion(low=(-0.2, 0.5), high=(0.2, 0.8))
    >>> placement_region("near-target", (-0.1, 0.6), (0.1, 0.7), 2.0)
    DistractorRegion(low=(-0.4, 0.4), high=(0.4, 0.95))
    >>> placement_region("near-path", (-0.1, 0.8), (0.1, 0.9), 1.0, hand_xy=(0.0, 0.4))
    DistractorRegion(low=(-0.2, 0.4), high=(0.2, 0.95))
    >>> placement_region("region", (-0.1, 0.6), (0.1, 0.7), 1.0)
    DistractorRegion(low=(-0.3, 0.45), high=(0.3, 0.85))
    >>> resolve_placement("preset", "hammer-v3")
    'near-target'
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from transmask_gym.scenes.keepout import DistractorRegion
from transmask_gym.scenes.metaworld.keepout import (
    TABLE_REACH_HIGH,
    TABLE_REACH_LOW,
    distractor_region,
)

__all__ = [
    "CROWDED_WIDENING",
    "DEFAULT_PLACEMENT",
    "DISC",
    "DISTRACTOR_PLACEMENTS",
    "DISTRACTOR_PRESETS",
    "NEAR_TARGET_MARGIN",
    "PRESET",
    "DistractorPreset",
    "check_placement",
    "distractor_preset",
    "placement_region",
    "resolve_placement",
]

DISTRACTOR_PLACEMENTS = ("region", "near-target", "near-path")
DEFAULT_PLACEMENT = "region"
NEAR_TARGET_MARGIN = 0.1
"""Metres the ``near-target`` / ``near-path`` rectangle (ID) reaches beyond what it holds."""
CROWDED_WIDENING = 1.5
"""Factor on a ``near-*`` rectangle's half-widths in an episode whose keep-out crowds it."""


PRESET = "preset"
"""The ``distractor_placement`` value that resolves to the task's :func:`distractor_preset`."""
DISC = "disc"
"""The preset placement of a hand-wired task: its own spawn disc (it takes no placement)."""


@dataclass(frozen=True)
class DistractorPreset:
    """Where (and how many) distractors go for one task in the confusing benchmark setting.

    Attributes:
        placement: One of :data:`DISTRACTOR_PLACEMENTS`, or :data:`DISC` for a hand-wired task.
        distractors: The distractor count it was measured with.
        confuses: Whether plain BC was measured to lose at least 0.2 under ``ood-distractors``
            with it while the expert kept at least 0.9 (``False``: measured, and no setting
            tried confused BC; ``None``: not measured, the fallback).
    """

    placement: str
    distractors: int = 4
    confuses: bool | None = True


DISTRACTOR_PRESETS: Mapping[str, DistractorPreset] = {
    "pick-place-v3": DistractorPreset(DISC),
    "push-v3": DistractorPreset(DISC),
    "basketball-v3": DistractorPreset("near-target"),
    "bin-picking-v3": DistractorPreset("near-target"),
    "coffee-pull-v3": DistractorPreset("near-target"),
    "coffee-push-v3": DistractorPreset("near-target"),
    "disassemble-v3": DistractorPreset("near-target"),
    "hammer-v3": DistractorPreset("near-target"),
    "pick-place-wall-v3": DistractorPreset("near-target"),
    "push-back-v3": DistractorPreset("near-target"),
    "peg-insert-side-v3": DistractorPreset("near-target"),
    "plate-slide-back-v3": DistractorPreset("near-path"),
    "plate-slide-back-side-v3": DistractorPreset("near-path"),
    "push-wall-v3": DistractorPreset("near-target"),
    "shelf-place-v3": DistractorPreset("near-target"),
    "stick-push-v3": DistractorPreset("near-target"),
    "sweep-v3": DistractorPreset("near-target"),
    "assembly-v3": DistractorPreset("region"),
    "door-close-v3": DistractorPreset("near-path"),
    "drawer-open-v3": DistractorPreset("region"),
    "faucet-close-v3": DistractorPreset("near-target"),
    "handle-pull-side-v3": DistractorPreset("near-target"),
    "lever-pull-v3": DistractorPreset("region"),
    "peg-unplug-side-v3": DistractorPreset("near-target"),
    "box-close-v3": DistractorPreset("near-path", confuses=False),
    "button-press-topdown-v3": DistractorPreset("near-target", confuses=False),
    "dial-turn-v3": DistractorPreset(DISC, confuses=False),
    "door-open-v3": DistractorPreset("near-path", confuses=False),
    "drawer-close-v3": DistractorPreset("near-target", confuses=False),
    "faucet-open-v3": DistractorPreset("near-target", confuses=False),
    "hand-insert-v3": DistractorPreset("near-target", confuses=False),
    "handle-press-v3": DistractorPreset("near-target", confuses=False),
    "pick-out-of-hole-v3": DistractorPreset("near-target", confuses=False),
    "plate-slide-v3": DistractorPreset("near-target", confuses=False),
    "plate-slide-side-v3": DistractorPreset("near-target", confuses=False),
    "reach-v3": DistractorPreset(DISC, confuses=False),
    "sweep-into-v3": DistractorPreset("near-target", confuses=False),
    "button-press-v3": DistractorPreset("near-target", confuses=False),
    "button-press-topdown-wall-v3": DistractorPreset("near-target", confuses=False),
    "button-press-wall-v3": DistractorPreset("near-target", confuses=False),
    "coffee-button-v3": DistractorPreset("near-target", confuses=False),
    "door-lock-v3": DistractorPreset("near-target", confuses=False),
    "door-unlock-v3": DistractorPreset("near-target", confuses=False),
    "handle-press-side-v3": DistractorPreset("near-target", confuses=False),
    "handle-pull-v3": DistractorPreset("near-target", confuses=False),
    "reach-wall-v3": DistractorPreset("near-target", confuses=False),
    "window-close-v3": DistractorPreset("near-target", confuses=False),
    "window-open-v3": DistractorPreset("near-target", confuses=False),
}
"""Per range task, its preset, chosen from ``benchmarks/results/confusion/`` (one seed)."""

FALLBACK_PRESET = DistractorPreset("near-target", confuses=None)
"""The preset of a range task with no record: the placement that confused BC most often."""


def distractor_preset(task: str) -> DistractorPreset:
    """The preset of a Meta-World range task (``"pick-place-v3"``-style name).

    A task of :data:`DISTRACTOR_PRESETS` gets its measured preset; any other gets
    :data:`FALLBACK_PRESET` (``confuses=None``: not measured).
    """
    return DISTRACTOR_PRESETS.get(task, FALLBACK_PRESET)


def check_placement(placement: str) -> str:
    """``placement`` if it names a placement of :data:`DISTRACTOR_PLACEMENTS`.

    Raises:
        ValueError: For anything else; the message lists the placements.
    """
    if not isinstance(placement, str) or placement not in DISTRACTOR_PLACEMENTS:
        raise ValueError(
            f"Unknown distractor_placement {placement!r}; choose one of "
            f"{[*DISTRACTOR_PLACEMENTS, PRESET]} ('region': a fixed table rectangle, "
            "'near-target': around the target's spawn range, 'near-path': around it and the "
            "hand's start, 'preset': the task's measured confusing placement)."
        )
    return placement


def resolve_placement(placement: str, task: str) -> str:
    """``placement``, or the preset's placement of ``task`` where it is :data:`PRESET`.

    Raises:
        ValueError: For a name that is neither a placement nor :data:`PRESET`.
    """
    if placement == PRESET:
        return distractor_preset(task).placement
    return check_placement(placement)


def placement_region(
    placement: str,
    target_low: Sequence[float],
    target_high: Sequence[float],
    scale: float,
    *,
    hand_xy: Sequence[float] | None = None,
) -> DistractorRegion:
    """The rectangle the distractors of ``placement`` are drawn in.

    Args:
        placement: One of :data:`DISTRACTOR_PLACEMENTS`.
        target_low: Low xy corner of the target's ID spawn range.
        target_high: High xy corner of it.
        scale: Factor on the rectangle's half-widths (1: ID).
        hand_xy: The hand's start in the plane (``near-path`` only).

    Returns:
        The rectangle, clipped to the table area within the hand's reach.

    Raises:
        ValueError: For an unknown placement, or ``near-path`` without ``hand_xy``.
    """
    if check_placement(placement) == "region":
        return distractor_region(scale)
    inner_low = [float(value) for value in target_low[:2]]
    inner_high = [float(value) for value in target_high[:2]]
    if placement == "near-path":
        if hand_xy is None:
            raise ValueError("distractor_placement='near-path' needs the hand's start (hand_xy).")
        inner_low = [
            min(value, float(hand)) for value, hand in zip(inner_low, hand_xy[:2], strict=True)
        ]
        inner_high = [
            max(value, float(hand)) for value, hand in zip(inner_high, hand_xy[:2], strict=True)
        ]
    centre = [(lo + hi) / 2.0 for lo, hi in zip(inner_low, inner_high, strict=True)]
    half = [
        scale * ((hi - lo) / 2.0 + NEAR_TARGET_MARGIN)
        for lo, hi in zip(inner_low, inner_high, strict=True)
    ]
    low = [max(c - h, bound) for c, h, bound in zip(centre, half, TABLE_REACH_LOW, strict=True)]
    high = [min(c + h, bound) for c, h, bound in zip(centre, half, TABLE_REACH_HIGH, strict=True)]
    return DistractorRegion(
        low=(round(low[0], 6), round(low[1], 6)), high=(round(high[0], 6), round(high[1], 6))
    )
