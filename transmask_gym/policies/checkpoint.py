"""Policy checkpoints that load without running code: safetensors weights plus JSON.

- :class:`HeadCheckpointMixin`: ``save(path)`` / ``load(path)`` for the heads' SB3 policies;
  ``load`` refuses another head's checkpoint.
- :func:`load_policy_checkpoint`: any registered policy from a checkpoint (its class is read
  from ``policy.json``).
- :func:`read_checkpoint`: a checkpoint's ``policy.json`` as data, checked to be of a head.
- :data:`WEIGHTS_FILE`, :data:`POLICY_JSON`, :data:`CHECKPOINT_FORMAT_VERSION`.

A checkpoint (format 2) is a directory, LeRobot's pattern:

- ``model.safetensors``: the ``state_dict`` (safetensors holds only tensors);
- ``policy.json``: ``{"format_version": 2, "head", "policy_class", "data"}``, where ``data`` is
  the constructor data in the JSON form of :mod:`transmask_gym.policies.serialization`
  (classes by registered name). A TransMask extractor's keywords hold its whole
  :class:`~transmask_gym.masking.config.TransMaskConfig` as ``"config"``.

Loading reads JSON and tensors only. Files of the pickled formats 0 and 1 (``policy.pt``) are
read and converted by :mod:`transmask_gym.policies.legacy`, nowhere else. A corrupt or crafted
file, an unknown class or an unexpected key is a ``ValueError`` naming the file.

Example:
    >>> import tempfile, numpy as np
    >>> from gymnasium import spaces
    >>> from transmask_gym.masking import TransMask
    >>> from transmask_gym.policies.mlp import build_mlp_policy
    >>> box = spaces.Box(-1.0, 1.0, (3,), np.float32)
    >>> policy = build_mlp_policy(TransMask, {"rows_per_element": 1}, box, box, {})
    >>> path = tempfile.mkdtemp() + "/policy"
    >>> policy.save(path)
    >>> type(load_policy_checkpoint(path).features_extractor).__name__
    'TransMask'
"""

from __future__ import annotations

import inspect
import json
from pathlib import Path
from typing import Any, ClassVar, TypeVar

import safetensors
import safetensors.torch
import torch
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.utils import get_device

from transmask_gym.atomic import atomic_path, atomic_write_json
from transmask_gym.masking import TransMask
from transmask_gym.policies.legacy import read_legacy_checkpoint
from transmask_gym.policies.serialization import decode_data, encode_data, with_whole_config
from transmask_gym.registries import class_name, registered_class

__all__ = [
    "CHECKPOINT_FORMAT_VERSION",
    "POLICY_JSON",
    "WEIGHTS_FILE",
    "HeadCheckpointMixin",
    "load_policy_checkpoint",
    "read_checkpoint",
]

CHECKPOINT_FORMAT_VERSION = 2
"""The ``format_version`` of ``policy.json`` (0 and 1 were pickled ``policy.pt`` files)."""
WEIGHTS_FILE = "model.safetensors"
POLICY_JSON = "policy.json"
_KEYS = ("format_version", "head", "policy_class", "data")

_Model = TypeVar("_Model", bound="HeadCheckpointMixin")


def read_checkpoint(path: str | Path, head: str | None = None) -> dict[str, Any]:
    """The ``policy.json`` of the checkpoint directory ``path``, checked (``data`` decoded).

    Args:
        path: A directory written by :meth:`HeadCheckpointMixin.save`.
        head: If given, the head the checkpoint must be of.

    Raises:
        FileNotFoundError: If ``path`` holds no ``policy.json``.
        ValueError: For a file that is not JSON, of another format, with unexpected keys, an
            unregistered class or of another head.
    """
    file = Path(path) / POLICY_JSON
    if not file.is_file():
        raise FileNotFoundError(f"No policy checkpoint at {path}: {POLICY_JSON} is missing.")
    try:
        saved = json.loads(file.read_text())
    except (UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ValueError(f"{file} is not a JSON file (corrupt?): {error}.") from error
    if not isinstance(saved, dict):
        raise ValueError(f"{file} is not a policy checkpoint: expected a JSON object.")
    if saved.get("format_version") != CHECKPOINT_FORMAT_VERSION:
        raise ValueError(
            f"{file} is of checkpoint format {saved.get('format_version')!r}; this transmask_gym "
            f"writes {CHECKPOINT_FORMAT_VERSION} (older pickled policy.pt files are read by "
            "transmask_gym.policies.legacy). Upgrade transmask_gym for a newer one."
        )
    unexpected = sorted(set(saved) - set(_KEYS))
    missing = [key for key in _KEYS if key not in saved]
    if unexpected or missing:
        raise ValueError(
            f"{file} has unexpected keys {unexpected} / lacks {missing}; a policy checkpoint "
            f"holds exactly {list(_KEYS)}."
        )
    try:
        data = decode_data(saved["data"])
        policy_class = registered_class(saved["policy_class"], BasePolicy)
    except ValueError as error:
        raise ValueError(f"Refusing to load {file}: {error}") from error
    if not isinstance(data, dict):
        raise ValueError(f"{file}: 'data' must be a JSON object of constructor keywords.")
    _check_head(file, str(saved["head"]), head)
    return {"head": saved["head"], "policy_class": policy_class, "data": data}


def _check_head(file: Path, found: str, head: str | None) -> None:
    if head is not None and found != head:
        raise ValueError(
            f"{file} is a checkpoint of the {found!r} head, not of the {head!r} head. Load it with "
            f"the {found!r} head's policy class, or with load_trained_policy(run_directory), "
            "which picks the head from the run's files."
        )


def load_policy_checkpoint(
    path: str | Path, head: str | None = None, device: str | torch.device = "cpu"
) -> BasePolicy:
    """The policy saved at ``path``, built from its JSON and filled from its safetensors.

    Args:
        path: A checkpoint directory (:meth:`HeadCheckpointMixin.save`), or a legacy pickled
            ``policy.pt`` file (read with ``weights_only=True`` and converted).
        head: If given, the head the checkpoint must be of.
        device: Where the policy goes.

    Raises:
        FileNotFoundError: If there is no checkpoint at ``path``.
        ValueError: For a corrupt or crafted file, an unregistered class, unexpected keys,
            weights that do not fit, or another head; the message names the file.
    """
    path = Path(path)
    if path.is_file():
        saved = read_legacy_checkpoint(path)
        _check_head(path, saved["head"], head)
        policy = build_from_data(saved["policy_class"], saved["data"], path)
        _load_state_dict(policy, saved["state_dict"], path)
    else:
        saved = read_checkpoint(path, head)
        policy = build_from_data(saved["policy_class"], saved["data"], path / POLICY_JSON)
        weights = path / WEIGHTS_FILE
        _load_state_dict(policy, read_weights(weights), weights)
    policy.to(get_device(device))
    return policy


def build_from_data(policy_class: type, data: dict[str, Any], file: Path) -> Any:
    """``policy_class(**data)``; an unexpected keyword is a ``ValueError`` naming ``file``."""
    parameters = inspect.signature(policy_class).parameters
    if not any(p.kind is inspect.Parameter.VAR_KEYWORD for p in parameters.values()):
        unexpected = sorted(set(data) - set(parameters))
        if unexpected:
            raise ValueError(
                f"{file} has unexpected constructor keys {unexpected} for "
                f"{policy_class.__name__}; known: {sorted(parameters)}."
            )
    try:
        return policy_class(**data)
    except (TypeError, ValueError) as error:
        raise ValueError(
            f"{file} does not build a {policy_class.__name__}: {error}. Its constructor data "
            "do not fit this transmask_gym's classes."
        ) from error


def _load_state_dict(policy: Any, state_dict: Any, file: Path) -> None:
    try:
        policy.load_state_dict(state_dict)
    except (RuntimeError, TypeError, AttributeError) as error:
        raise ValueError(f"The weights in {file} do not fit its policy: {error}") from error


def write_weights(module: torch.nn.Module, path: Path) -> None:
    """``module.state_dict()`` as safetensors at ``path``, each shared tensor stored once.

    SB3 policies hold one extractor under several names (``features_extractor`` and
    ``pi_features_extractor``); the file keeps the first name and lists the others in its
    metadata as ``aliases`` (``{"other name": "kept name"}``).
    """
    tensors: dict[str, torch.Tensor] = {}
    aliases: dict[str, str] = {}
    seen: dict[tuple[Any, ...], str] = {}
    for name, tensor in module.state_dict().items():
        key = (tensor.data_ptr(), tensor.dtype, tuple(tensor.shape), tensor.stride())
        if tensor.numel() and key in seen:
            aliases[name] = seen[key]
            continue
        seen[key] = name
        tensors[name] = tensor.detach().cpu().contiguous()
    safetensors.torch.save_file(tensors, str(path), metadata={"aliases": json.dumps(aliases)})


def read_weights(path: Path) -> dict[str, torch.Tensor]:
    """The ``state_dict`` that :func:`write_weights` wrote (aliases filled in).

    Raises:
        FileNotFoundError: If there is no file.
        ValueError: If the file is not safetensors (corrupt, truncated) or its aliases are
            malformed; the message names the file.
    """
    if not path.is_file():
        raise FileNotFoundError(f"No weights at {path} beside {POLICY_JSON}.")
    try:
        with safetensors.safe_open(str(path), "pt") as handle:
            metadata = handle.metadata() or {}
            tensors = {name: handle.get_tensor(name) for name in handle.keys()}
        aliases = json.loads(metadata.get("aliases", "{}"))
    except (safetensors.SafetensorError, OSError, RuntimeError, json.JSONDecodeError) as error:
        raise ValueError(f"Refusing to load {path}: not a safetensors file ({error}).") from error
    if not isinstance(aliases, dict) or not all(
        isinstance(name, str) and isinstance(kept, str) and kept in tensors
        for name, kept in aliases.items()
    ):
        raise ValueError(f"Refusing to load {path}: its 'aliases' metadata is malformed.")
    return {**tensors, **{name: tensors[kept] for name, kept in aliases.items()}}


class HeadCheckpointMixin:
    """``save`` / ``load`` that record and check the head (put it before SB3's base class)."""

    head_name: ClassVar[str] = "mlp"

    def save(self, path: str | Path) -> None:
        """Writes the checkpoint directory ``path``: ``model.safetensors`` and ``policy.json``.

        Each file is written atomically, the weights first. A TransMask extractor's keywords
        are saved as its whole config (``"config"``), so the policy loads with the mask it was
        trained with whatever the defaults become.

        Raises:
            ValueError: If a class of the policy is not registered
                (:func:`~transmask_gym.registries.register_class`).
        """
        directory = Path(path)
        document = {
            "format_version": CHECKPOINT_FORMAT_VERSION,
            "head": self.head_name,
            "policy_class": class_name(type(self)),
            "data": encode_data(_constructor_data(self)),
        }
        directory.mkdir(parents=True, exist_ok=True)
        with atomic_path(directory / WEIGHTS_FILE) as temporary:
            write_weights(self, temporary)  # type: ignore[arg-type]
        atomic_write_json(directory / POLICY_JSON, document)

    @classmethod
    def load(cls: type[_Model], path: str | Path, device: str | torch.device = "cpu") -> _Model:
        """Loads what :meth:`save` wrote; a checkpoint of another head raises ``ValueError``."""
        policy = load_policy_checkpoint(path, cls.head_name, device)
        if not isinstance(policy, cls):
            raise ValueError(f"{path} holds a {type(policy).__name__}, not a {cls.__name__}.")
        return policy


def _constructor_data(model: Any) -> dict[str, Any]:
    data: dict[str, Any] = model._get_constructor_parameters()
    extractor = getattr(model, "features_extractor", None)
    if isinstance(extractor, TransMask):
        kwargs = data.get("features_extractor_kwargs") or {}
        data["features_extractor_kwargs"] = with_whole_config(
            type(extractor), kwargs, extractor.config
        )
    return data
