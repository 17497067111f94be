"""What every registry of the package shares: lazy ``"module:attribute"`` paths and options.

- :func:`resolve`: imports ``"module:attribute"`` and returns the attribute (registries name
  classes and functions by path, so nothing is imported before it is used).
- :func:`parse_options`: ``kwargs`` as an instance of an options dataclass; unknown keys and a
  registry entry that takes no options are clear errors naming the entry.

The heads (``head_kwargs``) and the methods (``method_kwargs``) both go through it, so a typo in
either names the known keys the same way.

Example:
    >>> from dataclasses import dataclass
    >>> @dataclass
    ... class Options:
    ...     strength: float = 1.0
    >>> parse_options(Options, {"strength": 0.5}, what="the stg method", keyword="method_kwargs")
    Options(strength=0.5)
    >>> parse_options(Options, {"strenght": 0.5}, what="the stg method", keyword="method_kwargs")
    Traceback (most recent call last):
    ...
    ValueError: Unknown method_kwargs ['strenght'] for the stg method; known: ['strength'].
"""

from __future__ import annotations

import dataclasses
import importlib
from collections.abc import Mapping
from typing import Any

__all__ = ["parse_options", "resolve"]


def resolve(path: str) -> Any:
    """The attribute that ``"module:attribute"`` names (the module is imported now).

    Raises:
        ValueError: If ``path`` has no ``":"``.

    Example:
        >>> resolve("math:pi")
        3.141592653589793
    """
    module_name, sep, attribute = path.partition(":")
    if not sep or not module_name or not attribute:
        raise ValueError(f"Expected a 'module:attribute' path, got {path!r}.")
    return getattr(importlib.import_module(module_name), attribute)


def parse_options(
    options_class: type | None,
    kwargs: Mapping[str, Any],
    *,
    what: str,
    keyword: str,
    none_hint: str = "",
) -> Any:
    """``kwargs`` as ``options_class`` (``None`` for an entry without options).

    Args:
        options_class: A dataclass whose ``__post_init__`` checks its values, or ``None``.
        kwargs: The keywords (plain data, e.g. parsed from JSON or a sweep file).
        what: The entry, for messages (``"the dp head"``).
        keyword: The config field the keywords came from (``"head_kwargs"``).
        none_hint: Appended to the message when an entry without options gets some.

    Raises:
        ValueError: For keys the options class does not know (the message lists the known
            ones), keywords given to an entry that takes none, or a value the class rejects.
    """
    if options_class is None:
        if kwargs:
            ending = f"; {none_hint}" if none_hint else "."
            raise ValueError(
                f"{what[:1].upper()}{what[1:]} takes no {keyword} (got {sorted(kwargs)}){ending}"
            )
        return None
    known = [f.name for f in dataclasses.fields(options_class) if f.init]
    unknown = sorted(set(kwargs) - set(known))
    if unknown:
        raise ValueError(f"Unknown {keyword} {unknown} for {what}; known: {known}.")
    try:
        return options_class(**kwargs)
    except TypeError as error:
        raise ValueError(f"Bad {keyword} for {what}: {error}") from error
