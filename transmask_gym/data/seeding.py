"""Seeds derived from one experiment seed, one independent stream per purpose.

- :func:`derive_seeds`: ``n`` episode seeds for a named purpose (demos, ID evaluation, ...).

Seeds of different purposes, or of different experiment seeds, come from different
``numpy.random.SeedSequence`` streams, so experiment seed 1 does not reuse seed 0's second episode
and evaluation episodes never repeat the training demonstrations' spawns.

Example:
    >>> derive_seeds(0, "demos", 3) == derive_seeds(0, "demos", 3)
    True
    >>> derive_seeds(0, "demos", 3) == derive_seeds(0, "eval/id", 3)
    False
    >>> derive_seeds(0, "demos", 5)[:3] == derive_seeds(0, "demos", 3)
    True
"""

from __future__ import annotations

import zlib

import numpy as np

__all__ = ["derive_seeds"]


def derive_seeds(seed: int, purpose: str, n: int) -> list[int]:
    """Returns ``n`` episode seeds (31-bit ints) for ``purpose`` under experiment ``seed``.

    Args:
        seed: The experiment seed (a non-negative int).
        purpose: A name for the stream, e.g. ``"demos"`` or ``"eval/ood"``.
        n: How many seeds; a longer list starts with the shorter one.

    Returns:
        The seeds, usable as ``env.reset(seed=...)``.
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative int, got {seed!r}.")
    if n < 0:
        raise ValueError(f"n must be >= 0, got {n}.")
    sequence = np.random.SeedSequence([int(seed), zlib.crc32(purpose.encode())])
    words = sequence.generate_state(max(n, 1), dtype=np.uint32)[:n]
    return [int(word) >> 1 for word in words]
