"""Checks of user options, shared by the mask's options and the baselines'.

Each raises a ``ValueError`` naming the option, what is allowed and what was given.

- :func:`check_number`: a finite number within bounds.
- :func:`check_positive_int`: an integer ``>= 1`` (not a bool).

Example:
    >>> check_number("sigma", 0.5, minimum=0.0, strict=True)
    0.5
    >>> check_number("sigma", 0, minimum=0.0, strict=True)
    Traceback (most recent call last):
    ...
    ValueError: sigma must be a number > 0.0, got 0.
"""

from __future__ import annotations

import math
from typing import Any

__all__ = ["check_number", "check_positive_int"]


def check_number(
    name: str, value: Any, *, minimum: float = -math.inf, strict: bool = False
) -> float:
    """``value`` as a float when it is a finite number ``>= minimum`` (``>`` when ``strict``).

    Raises:
        ValueError: Saying which option, what is allowed and what was given.
    """
    sign = ">" if strict else ">="
    bound = "" if minimum == -math.inf else f" {sign} {minimum}"
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number{bound}, got {value!r}.") from None
    if isinstance(value, bool) or not math.isfinite(number):
        raise ValueError(f"{name} must be a number{bound}, got {value!r}.")
    if number < minimum or (strict and number == minimum):
        raise ValueError(f"{name} must be a number{bound}, got {value!r}.")
    return number


def check_positive_int(name: str, value: Any, note: str = "") -> int:
    """``value`` when it is an ``int`` ``>= 1`` (a bool is not one).

    Args:
        name: The option, for the message.
        value: What was given.
        note: Appended to "a positive integer" in the message (e.g. ``" (1: square)"``).

    Raises:
        ValueError: Saying which option, what is allowed and what was given.

    Example:
        >>> check_positive_int("rows", 3)
        3
        >>> check_positive_int("rows", True)
        Traceback (most recent call last):
        ...
        ValueError: rows must be a positive integer, got True.
    """
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ValueError(f"{name} must be a positive integer{note}, got {value!r}.")
    return value
