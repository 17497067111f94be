"""The demonstration cache: one directory per (scene, keywords, seed, N).

- :func:`default_cache_dir`: ``$TRANSMASK_GYM_CACHE`` or ``~/.cache/transmask_gym``.
- :func:`cache_key`: the directory name of a collection config.
- :func:`load_or_collect`: the cached set when it is there and intact, else collect and save.

A cached set that exists but fails its checks (missing file, size or sha256 mismatch, bad
manifest) raises :class:`~transmask_gym.data.storage.DemoFileError`; it is never silently used
nor silently replaced. ``refresh=True`` collects again and replaces it.

Example:
    >>> from transmask_gym.data.collect import CollectConfig
    >>> cache_key(CollectConfig(n_demos=5, seed=1))[:40]
    'metaworld-pick-place-v0__id__n5__seed1__'
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

from transmask_gym._gl import block_triton_without_cuda
from transmask_gym.data.collect import CollectConfig, collect_demonstrations, visual_identity
from transmask_gym.data.storage import (
    FORMAT_VERSION,
    MANIFEST_FILE,
    DemoSet,
    load_demoset,
    save_demoset,
)

__all__ = ["CACHE_ENV_VAR", "cache_key", "default_cache_dir", "load_or_collect"]

CACHE_ENV_VAR = "TRANSMASK_GYM_CACHE"


def default_cache_dir() -> Path:
    """``$TRANSMASK_GYM_CACHE`` if set, else ``~/.cache/transmask_gym``."""
    override = os.environ.get(CACHE_ENV_VAR)
    return Path(override) if override else Path.home() / ".cache" / "transmask_gym"


def cache_key(config: CollectConfig) -> str:
    """A readable, unique directory name for the set ``config`` describes.

    The name holds the scene, split, N and seed, and a hash of every keyword (and the format
    version), so changing any keyword gives another directory. For a visual observation mode
    the hash also covers the resolved visual options (cameras, image size, box source, feature
    size and the weights actually used: ``"auto"`` counts as ``"imagenet"`` or ``"random"``),
    and ``store_images=True`` gives its own key (sets without images keep theirs), and for a
    table mix the resolved tables (a set without a mix keeps its old key).
    """
    identity = {
        "scene": config.scene,
        "keywords": config.keywords(config.split),
        "seed": int(config.seed),
        "n_demos": int(config.n_demos),
        "format_version": FORMAT_VERSION,
    }
    if config.table_mix:
        identity["table_mix"] = list(config.table_mix)
    visual = visual_identity(config.keywords(config.split))
    if visual is not None:
        identity["visual"] = visual
    if config.store_images:
        identity["store_images"] = True
    digest = hashlib.sha256(json.dumps(identity, sort_keys=True).encode()).hexdigest()[:12]
    slug = config.scene.split("/")[-1]
    return f"{slug}__{config.split}__n{config.n_demos}__seed{config.seed}__{digest}"


def load_or_collect(config: CollectConfig) -> tuple[DemoSet, bool]:
    """Returns the demonstrations ``config`` describes, from the cache when possible.

    Args:
        config: What to collect; ``cache_dir`` and ``refresh`` steer the cache.

    Returns:
        The demonstrations and whether they came from the cache.

    Raises:
        DemoFileError: If the cached set exists but is damaged (and ``refresh`` is false).
    """
    # The scene is built later (evaluation) or now (collection): on a machine without CUDA, keep
    # Triton out before training can import it, as building the scene would (transmask_gym._gl).
    block_triton_without_cuda()
    root = Path(config.cache_dir) if config.cache_dir else default_cache_dir()
    directory = root / cache_key(config)
    if directory.exists() and not config.refresh:
        if not (directory / MANIFEST_FILE).exists() and not any(directory.iterdir()):
            directory.rmdir()  # an empty directory holds nothing to protect
        else:
            return load_demoset(directory), True
    demos = collect_demonstrations(config)
    save_demoset(demos, directory)
    return demos, False
