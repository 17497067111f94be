"""Generated table textures: seeded colour-and-noise images, for tables never seen in training.

- :data:`GENERATED_TABLES`: the names ``gen-0`` ... ``gen-11``.
- :func:`generated_table_image`: the RGB image of a generated table (a pure function of its
  name and size).
- :func:`is_generated_table`: whether a texture name is a generated one.

A simulator ships few table textures (Meta-World four), too few to train on a mix of tables and
still test on tables no training demonstration saw. A generated table is two random colours
blended by a random pattern (smooth blotches, stripes or a checkerboard at a random scale, its
own noise seed) plus fine per-pixel noise. Texture ``gen-i`` is drawn from the seed
``(GENERATED_SEED, i)``: the same name is the same image on every machine, and the simulators
put it into their model as a cube texture (every face the same image, as MuJoCo does with a
single texture file).

Example:
    >>> GENERATED_TABLES[:3]
    ('gen-0', 'gen-1', 'gen-2')
    >>> image = generated_table_image("gen-3", size=32)
    >>> image.shape, image.dtype.name
    ((32, 32, 3), 'uint8')
    >>> bool((image == generated_table_image("gen-3", size=32)).all())
    True
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "GENERATED_SEED",
    "GENERATED_TABLES",
    "GENERATED_TEXTURE_SIZE",
    "generated_table_image",
    "is_generated_table",
]

GENERATED_SEED = 31_000
"""First entry of every generated texture's seed; the second is its index."""

GENERATED_TEXTURE_SIZE = 128
"""Edge length in pixels of a generated texture's face in the simulators' models."""

_PREFIX = "gen-"
_COUNT = 12
GENERATED_TABLES: tuple[str, ...] = tuple(f"{_PREFIX}{i}" for i in range(_COUNT))
"""Names of the generated table textures."""

_PATTERNS = ("blotches", "stripes", "checker")


def is_generated_table(name: str) -> bool:
    """Whether ``name`` is one of :data:`GENERATED_TABLES`."""
    return name in GENERATED_TABLES


def generated_table_image(name: str, size: int = GENERATED_TEXTURE_SIZE) -> np.ndarray:
    """The ``(size, size, 3)`` uint8 image of the generated table ``name``.

    Args:
        name: One of :data:`GENERATED_TABLES`.
        size: Edge length in pixels (at least 8).

    Raises:
        ValueError: For an unknown name (the message lists the known ones) or a size below 8.
    """
    if not is_generated_table(name):
        raise ValueError(
            f"Unknown generated table {name!r}; generated tables: {list(GENERATED_TABLES)}."
        )
    if int(size) < 8:
        raise ValueError(f"A generated texture needs size >= 8 pixels, got {size!r}.")
    size = int(size)
    rng = np.random.default_rng((GENERATED_SEED, GENERATED_TABLES.index(name)))
    first, second = rng.uniform(0.0, 1.0, size=(2, 3))
    pattern = _PATTERNS[int(rng.integers(len(_PATTERNS)))]
    weight = _pattern(pattern, size, rng)
    image = first * (1.0 - weight[..., None]) + second * weight[..., None]
    image = image + rng.normal(0.0, rng.uniform(0.02, 0.1), size=image.shape)
    return np.clip(np.round(image * 255.0), 0, 255).astype(np.uint8)


def _pattern(pattern: str, size: int, rng: np.random.Generator) -> np.ndarray:
    """A ``(size, size)`` blend weight in ``[0, 1]``."""
    cells = int(rng.integers(3, 13))
    if pattern == "blotches":
        coarse = rng.uniform(0.0, 1.0, size=(cells + 1, cells + 1))
        return _bilinear(coarse, size)
    grid = np.arange(size) * cells / size
    if pattern == "stripes":
        angle = rng.uniform(0.0, np.pi)
        u = np.cos(angle) * grid[None, :] + np.sin(angle) * grid[:, None]
        return 0.5 + 0.5 * np.sin(2.0 * np.pi * u)
    rows, cols = np.meshgrid(np.floor(grid), np.floor(grid), indexing="ij")
    return ((rows + cols) % 2).astype(np.float64)


def _bilinear(coarse: np.ndarray, size: int) -> np.ndarray:
    """``coarse`` upsampled to ``(size, size)`` by bilinear interpolation."""
    positions = np.linspace(0.0, coarse.shape[0] - 1.0, size)
    rows = np.stack([np.interp(positions, np.arange(coarse.shape[1]), row) for row in coarse])
    return np.stack(
        [np.interp(positions, np.arange(coarse.shape[0]), column) for column in rows.T], axis=1
    )
