"""A policy's constructor data as plain JSON, and back, without running code from the file.

- :func:`encode_data`: SB3 constructor data (spaces, classes, arrays, schedules, numbers) as
  JSON-ready data; a value with no JSON form is a clear error naming its key.
- :func:`decode_data`: the inverse; classes come back only by registered name
  (:data:`~transmask_gym.registries.CLASSES`), so a crafted file cannot name a module to import.
- :func:`with_whole_config`: a TransMask extractor's keywords with its whole config in them (what
  a checkpoint saves, and what an old checkpoint is converted to).

Tagged values (a dict with one ``"$..."`` key): ``{"$class": name}``, ``{"$space": ...}``
(``Box``, ``Dict``, ``Discrete``), ``{"$array": ...}``, ``{"$tuple": [...]}``,
``{"$float": "inf" | "-inf" | "nan"}`` and ``{"$schedule": "unused"}`` (SB3's learning-rate
schedule of a policy saved alone: a loaded policy never uses it).

Example:
    >>> import numpy as np, torch
    >>> from gymnasium import spaces
    >>> data = {"space": spaces.Box(-np.inf, np.inf, (2,), np.float32), "act": torch.nn.Tanh}
    >>> encoded = encode_data(data)
    >>> encoded["act"]
    {'$class': 'Tanh'}
    >>> decode_data(encoded)["space"]
    Box(-inf, inf, (2,), float32)
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from gymnasium import spaces

from transmask_gym.masking.config import TransMaskConfig
from transmask_gym.registries import class_name, registered_class

__all__ = ["decode_data", "encode_data", "with_whole_config"]

_FLOATS = {"inf": math.inf, "-inf": -math.inf, "nan": math.nan}
_MAX_ARRAY_SIZE = 50_000_000
_DTYPES = ("float16", "float32", "float64", "int8", "int16", "int32", "int64", "uint8", "bool")


def _unused_schedule(_: float) -> float:
    """SB3's dummy learning-rate schedule of a policy loaded alone (never used)."""
    return 0.0


def encode_data(value: Any, key: str = "data") -> Any:
    """``value`` as JSON-ready data (see the module docstring for the tags).

    Raises:
        ValueError: For a value with no JSON form (an unregistered class, a function other than
            ``lr_schedule``, an unsupported space); the message names its key.
    """
    if value is None or isinstance(value, bool | str | int):
        return value
    if isinstance(value, float | np.floating):
        number = float(value)
        return number if math.isfinite(number) else {"$float": str(number)}
    if isinstance(value, np.integer | np.bool_):
        return value.item()
    if isinstance(value, tuple):
        return {"$tuple": [encode_data(v, f"{key}[{i}]") for i, v in enumerate(value)]}
    if isinstance(value, list):
        return [encode_data(v, f"{key}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, Mapping):
        return _encode_mapping(value, key)
    if isinstance(value, type):
        return {"$class": class_name(value)}
    if isinstance(value, spaces.Space):
        return {"$space": _encode_space(value, key)}
    if isinstance(value, np.ndarray):
        return {"$array": _encode_array(value, key)}
    if callable(value) and key.endswith("lr_schedule"):
        return {"$schedule": "unused"}
    raise ValueError(
        f"{key} ({type(value).__name__}) has no JSON form: constructor data must be plain data, "
        "registered classes, gymnasium spaces or arrays."
    )


def _encode_mapping(value: Mapping[Any, Any], key: str) -> dict[str, Any]:
    encoded: dict[str, Any] = {}
    for name, item in value.items():
        if not isinstance(name, str) or name.startswith("$"):
            raise ValueError(f"{key} has the key {name!r}: keys must be strings not starting '$'.")
        encoded[name] = encode_data(item, f"{key}.{name}")
    return encoded


def _encode_space(space: spaces.Space, key: str) -> dict[str, Any]:
    if isinstance(space, spaces.Box):
        return {
            "type": "Box",
            "low": _encode_array(space.low, key),
            "high": _encode_array(space.high, key),
            "dtype": str(space.dtype),
        }
    if isinstance(space, spaces.Dict):
        return {"type": "Dict", "spaces": {k: _encode_space(v, key) for k, v in space.items()}}
    if isinstance(space, spaces.Discrete):
        return {"type": "Discrete", "n": int(space.n), "start": int(space.start)}
    raise ValueError(f"{key} is a {type(space).__name__} space; Box, Dict and Discrete are saved.")


def _encode_array(array: np.ndarray, key: str) -> dict[str, Any]:
    if str(array.dtype) not in _DTYPES:
        raise ValueError(f"{key} holds an array of dtype {array.dtype}; one of {_DTYPES} is saved.")
    flat = array.reshape(-1)
    encoded: dict[str, Any] = {"dtype": str(array.dtype), "shape": list(array.shape)}
    if flat.size and bool(np.all(flat == flat[0])):
        encoded["fill"] = encode_data(flat[0].item(), key)
    else:
        encoded["data"] = [encode_data(v, key) for v in flat.tolist()]
    return encoded


def decode_data(value: Any, key: str = "data") -> Any:
    """The constructor data that :func:`encode_data` wrote.

    Raises:
        ValueError: For an unknown tag, an unregistered class name, or a malformed value; the
            message names its key.
    """
    if isinstance(value, list):
        return [decode_data(v, f"{key}[{i}]") for i, v in enumerate(value)]
    if not isinstance(value, dict):
        if value is None or isinstance(value, bool | str | int | float):
            return value
        raise ValueError(f"{key} is a {type(value).__name__}, which JSON does not hold.")
    tags = [name for name in value if name.startswith("$")]
    if not tags:
        return {name: decode_data(item, f"{key}.{name}") for name, item in value.items()}
    if len(value) != 1:
        raise ValueError(f"{key} mixes the tag {tags[0]!r} with other keys: {sorted(value)}.")
    tag, body = tags[0], value[tags[0]]
    try:
        return _decode_tagged(tag, body, key)
    except (TypeError, KeyError, AttributeError) as error:
        raise ValueError(f"{key} is a malformed {tag} value: {error!r}.") from error


def _decode_tagged(tag: str, body: Any, key: str) -> Any:
    if tag == "$float" and body in _FLOATS:
        return _FLOATS[body]
    if tag == "$tuple" and isinstance(body, list):
        return tuple(decode_data(v, f"{key}[{i}]") for i, v in enumerate(body))
    if tag == "$class":
        return registered_class(body)
    if tag == "$space":
        return _decode_space(body, key)
    if tag == "$array":
        return _decode_array(body, key)
    if tag == "$schedule" and body == "unused":
        return _unused_schedule
    raise ValueError(f"{key} has the unknown tag {tag!r} (value {body!r}).")


def _decode_space(body: Mapping[str, Any], key: str) -> spaces.Space:
    kind = body["type"]
    if kind == "Box":
        low, high = _decode_array(body["low"], key), _decode_array(body["high"], key)
        return spaces.Box(low, high, dtype=np.dtype(body["dtype"]))
    if kind == "Dict":
        return spaces.Dict({k: _decode_space(v, key) for k, v in body["spaces"].items()})
    if kind == "Discrete":
        return spaces.Discrete(int(body["n"]), start=int(body["start"]))
    raise ValueError(f"{key} is a space of unknown type {kind!r}.")


def _decode_array(body: Mapping[str, Any], key: str) -> np.ndarray:
    dtype = body["dtype"]
    if dtype not in _DTYPES:
        raise ValueError(f"{key} holds an array of dtype {dtype!r}; known: {list(_DTYPES)}.")
    shape = tuple(int(size) for size in body["shape"])
    if any(size < 0 for size in shape) or math.prod(shape) > _MAX_ARRAY_SIZE:
        raise ValueError(f"{key} has an array of shape {shape}: negative or over-large.")
    if "fill" in body:
        return np.full(shape, decode_data(body["fill"], key), dtype=dtype)
    values = [decode_data(v, key) for v in body["data"]]
    return np.asarray(values, dtype=dtype).reshape(shape)


def with_whole_config(
    extractor_class: type, kwargs: Mapping[str, Any], config: TransMaskConfig
) -> dict[str, Any]:
    """A TransMask extractor's keywords with its options replaced by ``config.to_dict()``.

    Keywords that the extractor class takes itself (a subclass's own ``standardize``, say)
    stay; the mask's options go into ``"config"``, so the saved config is whole.
    """
    own = set(inspect.signature(extractor_class).parameters) - {"config"}
    options = (set(TransMaskConfig.field_names()) | {"config"}) - own
    kept = {key: value for key, value in kwargs.items() if key not in options}
    return {**kept, "config": config.to_dict()}
