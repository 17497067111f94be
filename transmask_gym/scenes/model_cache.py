"""Compiled MuJoCo models, cached per process: rebuilding a scene recompiles nothing unchanged.

- :func:`cached_model`: a private copy of the model compiled once per key.
- :func:`cached_xml_compiles`: a scope in which ``mujoco.MjModel.from_xml_string`` is served
  from the cache (for simulators that compile inside their own code: robosuite compiles the
  robot's model and then the whole scene's).
- :func:`clear_model_cache`, :func:`model_cache_info`; :data:`MODEL_CACHE_ENV_VAR`.

Why: compiling is most of a scene's construction (Meta-World pick-place 0.41 of 0.46 s; robosuite
Lift 2.96 of 3.1 s, two compiles), and the evaluator builds ``n_envs`` environments per split,
most with the very same model (a split changes spawn regions, which live in Python, not in the
model; only look-alike distractors or another set of declared table textures change the XML).
Every caller gets its own copy (``copy.copy`` of an ``MjModel`` copies every array), so a scene
that edits its model (a table texture, a light, a colour) never touches another's. The result is
the model the compiler would return: compiling is deterministic for the same input.

``TRANSMASK_GYM_MODEL_CACHE=0`` turns the cache off (every build compiles).

Example:
    >>> import mujoco
    >>> xml = '<mujoco><worldbody><geom size="0.1"/></worldbody></mujoco>'
    >>> a = cached_model(("doc", xml), lambda: mujoco.MjModel.from_xml_string(xml))
    >>> b = cached_model(("doc", xml), lambda: mujoco.MjModel.from_xml_string(xml))
    >>> a is b, model_cache_info()["hits"] >= 1
    (False, True)
"""

from __future__ import annotations

import contextlib
import copy
import os
import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable, Iterator
from typing import Any

__all__ = [
    "MODEL_CACHE_ENV_VAR",
    "cached_model",
    "cached_xml_compiles",
    "clear_model_cache",
    "model_cache_info",
]

MODEL_CACHE_ENV_VAR = "TRANSMASK_GYM_MODEL_CACHE"
_MAX_ENTRIES = 16
_CACHE: OrderedDict[Hashable, Any] = OrderedDict()
_LOCK = threading.RLock()
_STATS = {"hits": 0, "misses": 0}
_PATCH_DEPTH = 0
_ORIGINAL_FROM_XML: Any = None


def _enabled() -> bool:
    return os.environ.get(MODEL_CACHE_ENV_VAR, "1") != "0"


def cached_model(key: Hashable, compile_model: Callable[[], Any]) -> Any:
    """A copy of ``compile_model()``'s result, compiled only the first time ``key`` is seen.

    Args:
        key: Everything the compiled model depends on (hashable).
        compile_model: Compiles the model (called once per key while cached).
    """
    if not _enabled():
        return compile_model()
    with _LOCK:
        model = _CACHE.get(key)
        if model is not None:
            _CACHE.move_to_end(key)
            _STATS["hits"] += 1
            return copy.copy(model)
    compiled = compile_model()
    with _LOCK:
        _STATS["misses"] += 1
        _CACHE[key] = copy.copy(compiled)
        while len(_CACHE) > _MAX_ENTRIES:
            _CACHE.popitem(last=False)
    return compiled


@contextlib.contextmanager
def cached_xml_compiles() -> Iterator[None]:
    """Within this scope, ``mujoco.MjModel.from_xml_string(xml)`` goes through the cache.

    Only the exact XML string is the key (``assets`` arguments bypass the cache). The original
    function is restored when the outermost scope ends.
    """
    import mujoco

    global _PATCH_DEPTH, _ORIGINAL_FROM_XML
    if not _enabled():
        yield
        return
    with _LOCK:
        if _PATCH_DEPTH == 0:
            original = mujoco.MjModel.from_xml_string
            _ORIGINAL_FROM_XML = mujoco.MjModel.__dict__["from_xml_string"]  # restored as is

            def from_xml_string(xml: str, *args: Any, **kwargs: Any) -> Any:
                if args or kwargs:
                    return original(xml, *args, **kwargs)
                return cached_model(("xml", xml), lambda: original(xml))

            mujoco.MjModel.from_xml_string = staticmethod(from_xml_string)
        _PATCH_DEPTH += 1
    try:
        yield
    finally:
        with _LOCK:
            _PATCH_DEPTH -= 1
            if _PATCH_DEPTH == 0:
                mujoco.MjModel.from_xml_string = _ORIGINAL_FROM_XML
                _ORIGINAL_FROM_XML = None


def clear_model_cache() -> None:
    """Forgets every cached model (the next build of each compiles again)."""
    with _LOCK:
        _CACHE.clear()
        _STATS.update(hits=0, misses=0)


def model_cache_info() -> dict[str, int]:
    """``{"entries", "hits", "misses"}`` of this process's cache."""
    with _LOCK:
        return {"entries": len(_CACHE), **_STATS}
