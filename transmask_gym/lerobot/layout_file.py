"""A state layout from a small YAML file, for demonstrations recorded elsewhere.

- :func:`layout_from_yaml`: reads the file (``yaml.safe_load``: no code runs) into a
  :class:`~transmask_gym.layout.StateLayout` for a state of ``n`` elements.
- :func:`layout_from_mapping`: the same from already parsed data.
- :func:`named_elements_layout`: one group per element, none marked relevant (what a dataset
  without a layout file gets).

The file names groups of consecutive state elements, in order, each with ``size`` (or
``start`` / ``stop``) and, optionally, ``relevant``::

    groups:
      - {name: robot, size: 4, relevant: true}
      - {name: target, size: 7, relevant: true}
      - {name: distractors, size: 28}          # relevant: false when not given
      - {name: goal, size: 3, relevant: true}

Without any ``relevant`` entry the relevance is unknown: the read-out (importance per group)
still works and the AUROC is skipped (no group is relevant, so it is undefined).

Example:
    >>> layout = layout_from_mapping({"groups": [{"name": "arm", "size": 2, "relevant": True},
    ...                                          {"name": "cup", "start": 2, "stop": 5}]}, 5)
    >>> layout.names, layout.relevant_mask().tolist()
    (['arm', 'cup'], [True, True, False, False, False])
    >>> named_elements_layout(["x", "y"]).names
    ['x', 'y']
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from transmask_gym._optional import import_optional
from transmask_gym.layout import StateLayout

__all__ = ["layout_from_mapping", "layout_from_yaml", "named_elements_layout"]


def layout_from_mapping(data: Any, n: int, source: str = "the layout") -> StateLayout:
    """The layout ``data`` (``{"groups": [...]}``, see the module docs) describes.

    Args:
        data: Parsed YAML or JSON.
        n: Number of elements of the state the layout must cover exactly.
        source: Where ``data`` came from, for the error messages.

    Raises:
        ValueError: Naming the group and what is wrong with it, or the elements left uncovered.
    """
    groups = data.get("groups") if isinstance(data, Mapping) else None
    if not isinstance(groups, list) or not groups:
        raise ValueError(
            f"{source} needs a non-empty list 'groups: [{{name, size, relevant}}, ...]', got "
            f"{data!r}."
        )
    sizes: list[tuple[str, int, bool]] = []
    start = 0
    for number, group in enumerate(groups):
        if not isinstance(group, Mapping) or not group.get("name"):
            raise ValueError(f"{source}: group {number} needs a 'name', got {group!r}.")
        name = str(group["name"])
        unknown = sorted(set(group) - {"name", "size", "start", "stop", "relevant"})
        if unknown:
            raise ValueError(
                f"{source}: group {name!r} has unknown keys {unknown}; use name, size (or "
                "start and stop) and relevant."
            )
        if "size" in group:
            size = group["size"]
        elif "start" in group and "stop" in group:
            if int(group["start"]) != start:
                raise ValueError(
                    f"{source}: group {name!r} starts at {group['start']}, but the groups before "
                    f"it end at {start}; groups must be consecutive."
                )
            size = int(group["stop"]) - int(group["start"])
        else:
            raise ValueError(f"{source}: group {name!r} needs 'size' (or 'start' and 'stop').")
        if isinstance(size, bool) or not isinstance(size, int) or size < 1:
            raise ValueError(f"{source}: group {name!r} needs a positive int size, got {size!r}.")
        relevant = group.get("relevant", False)
        if not isinstance(relevant, bool):
            raise ValueError(f"{source}: group {name!r}: relevant must be true or false.")
        sizes.append((name, size, relevant))
        start += size
    if start != n:
        raise ValueError(
            f"{source} covers {start} state elements, but the state has {n}; the groups' sizes "
            "must add up to the state's size."
        )
    return StateLayout.from_sizes(sizes)


def layout_from_yaml(path: Path | str, n: int) -> StateLayout:
    """Reads a layout file (see the module docs) for a state of ``n`` elements.

    Raises:
        FileNotFoundError: If there is no such file.
        ValueError: If it is not YAML or does not describe a layout of ``n`` elements.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"No layout file at {path}.")
    yaml = import_optional("yaml", extra="lerobot", purpose="Reading a layout file")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as error:
        raise ValueError(f"The layout file {path} is not valid YAML: {error}") from error
    return layout_from_mapping(data, n, source=f"The layout file {path}")


def named_elements_layout(names: Sequence[str]) -> StateLayout:
    """One group per element, named ``names[i]`` (made unique), none relevant."""
    seen: dict[str, int] = {}
    unique = []
    for name in names:
        count = seen.get(name, 0)
        seen[name] = count + 1
        unique.append(name if count == 0 else f"{name}#{count}")
    return StateLayout.from_sizes((name, 1, False) for name in unique)
