"""The state layout: named groups of a flat state vector and their ground-truth relevance.

- :class:`StateGroup`: one named, contiguous block of the state vector.
- :class:`StateLayout`: the ordered groups that cover a state vector exactly once.
- :data:`IMAGE_GROUPS`: the groups that hold a camera's image (pixels or image features).

The same layout object is shared by the scenes (which build the vector), the extractor's read-out
(importance per group), the plots and the report.

Example:
    >>> layout = StateLayout.from_sizes([("robot", 4, True), ("distractor_0", 3, False)])
    >>> layout.size
    7
    >>> layout.element_names()[4]
    'distractor_0[0]'
    >>> layout.relevant_mask().tolist()
    [True, True, True, True, False, False, False]
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["IMAGE_GROUPS", "StateGroup", "StateLayout"]

IMAGE_GROUPS = ("image_env", "image_ego")
"""The groups of a visual or pixels state that hold one camera's image each: the static camera's
and the end-effector camera's (raw pixels flattened ``(H, W, 3)`` on the pixels state, the
encoder's features on the visual state)."""


@dataclass(frozen=True)
class StateGroup:
    """One named block of a flat state vector.

    Attributes:
        name: Unique name of the group, e.g. ``"target_pose"``.
        slice: Python slice (step 1) of the group's elements in the state vector.
        relevant: Ground truth: whether the expert's action depends on this group.
    """

    name: str
    slice: slice
    relevant: bool

    def __post_init__(self) -> None:
        if not self.name:
            raise ValueError("StateGroup.name must be a non-empty string.")
        start, stop, step = self.slice.start, self.slice.stop, self.slice.step
        if start is None or stop is None or step not in (None, 1) or not 0 <= start < stop:
            raise ValueError(
                f"StateGroup {self.name!r} needs a slice(start, stop) with 0 <= start < stop and "
                f"step 1, got {self.slice!r}."
            )

    @property
    def size(self) -> int:
        """Number of elements in the group."""
        return int(self.slice.stop - self.slice.start)


@dataclass(frozen=True)
class StateLayout:
    """Ordered named groups that cover a flat state vector exactly once.

    Attributes:
        groups: The groups, in vector order, contiguous from element 0.
    """

    groups: tuple[StateGroup, ...]

    def __post_init__(self) -> None:
        if not self.groups:
            raise ValueError("StateLayout needs at least one group.")
        expected_start = 0
        seen: set[str] = set()
        for group in self.groups:
            if group.name in seen:
                raise ValueError(f"StateLayout has two groups named {group.name!r}.")
            seen.add(group.name)
            if group.slice.start != expected_start:
                raise ValueError(
                    f"StateLayout groups must be contiguous and cover every element once: group "
                    f"{group.name!r} starts at {group.slice.start}, expected {expected_start}."
                )
            expected_start = group.slice.stop

    @classmethod
    def from_sizes(cls, sizes: Iterable[tuple[str, int, bool]]) -> StateLayout:
        """Builds a layout from ``(name, size, relevant)`` triples in vector order."""
        groups = []
        start = 0
        for name, size, relevant in sizes:
            groups.append(StateGroup(name, slice(start, start + int(size)), bool(relevant)))
            start += int(size)
        return cls(tuple(groups))

    @property
    def size(self) -> int:
        """Length of the state vector the layout describes."""
        return int(self.groups[-1].slice.stop)

    @property
    def names(self) -> list[str]:
        """Group names in vector order."""
        return [group.name for group in self.groups]

    def group(self, name: str) -> StateGroup:
        """Returns the group called ``name``; a ``KeyError`` lists the known names."""
        for group in self.groups:
            if group.name == name:
                return group
        raise KeyError(f"No state group named {name!r}; known groups: {self.names}.")

    def element_names(self) -> list[str]:
        """One name per element, ``"group[i]"``."""
        return [f"{g.name}[{i}]" for g in self.groups for i in range(g.size)]

    def element_groups(self) -> list[str]:
        """The group name of every element, in vector order."""
        return [g.name for g in self.groups for _ in range(g.size)]

    def relevant_mask(self) -> np.ndarray:
        """Boolean vector: ``True`` where the element belongs to a relevant group."""
        mask = np.zeros(self.size, dtype=bool)
        for group in self.groups:
            mask[group.slice] = group.relevant
        return mask

    def aggregate(
        self, values: Sequence[float] | np.ndarray, how: str = "mean"
    ) -> dict[str, float]:
        """Aggregates a per-element vector into one value per group.

        Args:
            values: One value per element (e.g. the mask's column importance).
            how: ``"mean"``, ``"max"`` or ``"sum"``.

        Returns:
            Group name to the aggregated value, in vector order.
        """
        array = np.asarray(values, dtype=np.float64)
        if array.shape != (self.size,):
            raise ValueError(
                f"Expected {self.size} values (one per state element), got shape {array.shape}."
            )
        reducers: dict[str, Callable[[np.ndarray], Any]] = {
            "mean": np.mean,
            "max": np.max,
            "sum": np.sum,
        }
        if how not in reducers:
            raise ValueError(f"Unknown aggregation {how!r}; choose one of {sorted(reducers)}.")
        reduce = reducers[how]
        return {g.name: float(reduce(array[g.slice])) for g in self.groups}

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready description (``start``/``stop`` instead of slices)."""
        return {
            "groups": [
                {
                    "name": g.name,
                    "start": g.slice.start,
                    "stop": g.slice.stop,
                    "relevant": g.relevant,
                }
                for g in self.groups
            ]
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> StateLayout:
        """Inverse of :meth:`to_dict`."""
        try:
            groups = tuple(
                StateGroup(
                    str(g["name"]), slice(int(g["start"]), int(g["stop"])), bool(g["relevant"])
                )
                for g in data["groups"]
            )
        except (KeyError, TypeError) as error:
            raise ValueError(
                "A state layout dict needs 'groups': [{'name', 'start', 'stop', 'relevant'}, ...]; "
                f"got {data!r}."
            ) from error
        return cls(groups)
