"""The one place where pickled policy checkpoints (``policy.pt``, formats 0 and 1) are read.

- :func:`read_legacy_checkpoint`: a ``policy.pt`` read with ``torch.load(...,
  weights_only=True)`` and converted to the data of checkpoint format 2.

Formats (each converted here, with a test per format in ``tests/test_checkpoints.py``):

- 0: SB3's ``policy.save``: ``{"state_dict", "data"}`` with no head; it counts as ``mlp``.
- 1: the same plus ``"head"``; a TransMask extractor's keywords name ``normalization``,
  ``temperature``, ``row_scale``, ``rows_per_element`` and ``column_scale`` (files from before
  that name fewer).

In both, a TransMask extractor's plain keywords become its whole config through
:func:`~transmask_gym.masking.legacy.config_from_legacy_keywords` (what a keyword that is not
named meant is written out there); a file that does not name its row count has it read off its
saved mask logits, the only shape ever read for a config.

The unpickler is torch's ``weights_only`` one, allowed only the registered classes
(:data:`~transmask_gym.registries.CLASSES`), gymnasium's spaces, numpy's array
reconstruction and SB3's dummy learning-rate schedule, so a crafted file (say, one that
would call ``os.system``) is refused before anything in it runs.
"""

from __future__ import annotations

import pickle
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.policies import BaseModel, BasePolicy

from transmask_gym.layout import StateLayout
from transmask_gym.masking import TransMask
from transmask_gym.masking.legacy import (
    config_from_legacy_keywords,
    read_weights_only,
    rows_per_element_from_state_dict,
)
from transmask_gym.masking.spaces import flat_layout_of_space
from transmask_gym.policies.serialization import (
    _unused_schedule,
    decode_data,
    encode_data,
    with_whole_config,
)
from transmask_gym.registries import CLASSES, registered_class, resolve

__all__ = ["read_legacy_checkpoint"]


def read_legacy_checkpoint(path: Path) -> dict[str, Any]:
    """``{"head", "policy_class", "data", "state_dict"}`` of a pickled ``policy.pt``.

    ``data`` is what checkpoint format 2 would hold (decoded): classes by registered name,
    a TransMask extractor's whole config under ``"config"``.

    Raises:
        FileNotFoundError: If there is no file.
        ValueError: If the file is corrupt or crafted (the message names it), not a policy
            checkpoint, or names a class that is not registered.
    """
    with torch.serialization.safe_globals(_allowed_globals()):
        saved = read_weights_only(path, "policy checkpoint")
    if not isinstance(saved, dict) or "state_dict" not in saved or "data" not in saved:
        raise ValueError(f"{path} is not a policy checkpoint (written by policy.save).")
    head = str(saved.get("head", "mlp"))  # format 0: SB3's own save, the mlp head
    data = dict(saved["data"])
    extractor_class = data.get("features_extractor_class")
    kwargs = data.get("features_extractor_kwargs")
    if isinstance(extractor_class, type) and issubclass(extractor_class, TransMask):
        kwargs = dict(kwargs or {})

        def rows() -> int:
            n, _ = flat_layout_of_space(_observation_space_of_mask(extractor_class, data))
            return rows_per_element_from_state_dict(saved["state_dict"], n)

        config = config_from_legacy_keywords(kwargs, rows)
        data["features_extractor_kwargs"] = with_whole_config(extractor_class, kwargs, config)
    try:
        converted = decode_data(encode_data(data))
    except ValueError as error:
        raise ValueError(f"Refusing to load {path}: {error}") from error
    return {
        "head": head,
        "policy_class": _policy_class_of(head, path),
        "data": converted,
        "state_dict": saved["state_dict"],
    }


def _observation_space_of_mask(extractor_class: type, data: dict[str, Any]) -> spaces.Space:
    # A PixelTransMask's mask reads the encoded state, whose size the layout gives.
    if extractor_class is TransMask:
        space: spaces.Space = data["observation_space"]
        return space

    layout = data["features_extractor_kwargs"].get("state_layout")
    if layout is None:
        raise ValueError("A legacy pixel TransMask checkpoint without its state_layout.")
    return spaces.Box(-np.inf, np.inf, (StateLayout.from_dict(layout).size,), np.float32)


_HEAD_POLICIES = {
    "mlp": "TanhActorCriticPolicy",
    "dp": "DiffusionPolicy",
    "knn": "KNNPolicy",
}


def _policy_class_of(head: str, path: Path) -> type:
    if head not in _HEAD_POLICIES:
        raise ValueError(
            f"{path} names the head {head!r}; legacy checkpoints of {sorted(_HEAD_POLICIES)} "
            "are converted."
        )
    return registered_class(_HEAD_POLICIES[head], BasePolicy)


def _sb3_getattr(owner: Any, name: str) -> Any:
    """The only attribute an SB3 pickle reads: a policy class's ``_dummy_schedule``."""
    if isinstance(owner, type) and issubclass(owner, BaseModel) and name == "_dummy_schedule":
        return _unused_schedule
    raise pickle.UnpicklingError(f"getattr({owner!r}, {name!r}) is not allowed in a checkpoint.")


def _allowed_globals() -> list[Any]:
    allowed: list[Any] = [
        spaces.Box,
        spaces.Dict,
        spaces.Discrete,
        np.ndarray,
        np.dtype,
        np.core.multiarray._reconstruct,  # type: ignore[attr-defined]
        np.core.multiarray.scalar,  # type: ignore[attr-defined]
        BasePolicy,
        BaseModel,
        (_sb3_getattr, "builtins.getattr"),
    ]
    allowed += [type(np.dtype(name)) for name in ("float32", "float64", "int64", "uint8", "bool")]
    for path in CLASSES.values():
        try:
            cls: Callable[..., Any] = resolve(path)
        except ImportError:  # an optional dependency is missing: its classes are not needed
            continue
        allowed.append(cls)
    return allowed
