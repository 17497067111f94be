"""Demonstrations: collection from the scripted experts, storage, and the cache.

- :class:`SceneConfig`, :func:`make_scene_env`, :class:`StopOnSuccess` (:mod:`.scene_config`).
- :class:`CollectConfig`, :func:`collect_demonstrations`, :class:`CollectionError`
  (:mod:`.collect`).
- :class:`DemoSet`, :func:`save_demoset`, :func:`load_demoset`, :class:`DemoFileError`
  (:mod:`.storage`, which documents the on-disk format).
- :class:`DemoImages`, :func:`load_demo_images`, :class:`ImageRecorder` (:mod:`.images`): camera
  images stored beside a visual set (``store_images=True``).
- :func:`load_or_collect`, :func:`cache_key`, :func:`default_cache_dir` (:mod:`.cache`).
- :func:`transitions_from_arrays` (:mod:`.arrays`), for BC on plain arrays.
- :func:`derive_seeds` (:mod:`.seeding`), :func:`package_versions` (:mod:`.provenance`).
"""

from transmask_gym.data.arrays import transitions_from_arrays
from transmask_gym.data.cache import cache_key, default_cache_dir, load_or_collect
from transmask_gym.data.collect import CollectConfig, CollectionError, collect_demonstrations
from transmask_gym.data.images import (
    DemoImages,
    DemoImagesMissingError,
    ImageRecorder,
    load_demo_images,
)
from transmask_gym.data.provenance import package_versions
from transmask_gym.data.scene_config import SceneConfig, StopOnSuccess, make_scene_env
from transmask_gym.data.seeding import derive_seeds
from transmask_gym.data.storage import DemoFileError, DemoSet, load_demoset, save_demoset

__all__ = [
    "CollectConfig",
    "CollectionError",
    "DemoFileError",
    "DemoImages",
    "DemoImagesMissingError",
    "DemoSet",
    "ImageRecorder",
    "SceneConfig",
    "StopOnSuccess",
    "cache_key",
    "collect_demonstrations",
    "default_cache_dir",
    "derive_seeds",
    "load_demo_images",
    "load_demoset",
    "load_or_collect",
    "make_scene_env",
    "package_versions",
    "save_demoset",
    "transitions_from_arrays",
]
