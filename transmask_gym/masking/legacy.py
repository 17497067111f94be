"""The one place where TransMask files of older formats are read and converted.

- :func:`read_mask_file`: a ``save_mask`` file of any format, as the current format's dict
  (one converter per older version: :func:`_mask_file_from_v0`).
- :func:`config_from_legacy_keywords`: the :class:`~transmask_gym.masking.config.TransMaskConfig`
  of a policy checkpoint written before the config existed (policy-checkpoint formats 0 and 1,
  whose extractor keywords were TransMask's plain keywords).
- :func:`rows_per_element_from_state_dict`: ``m / n`` read off a format-0 checkpoint's mask
  logits, the only place where anything is inferred from tensor shapes.
- :data:`MASK_FILE_FORMAT_VERSION`, :data:`LEGACY_KEYWORD_DEFAULTS`.

What an old file meant is written out here as data, never taken from today's defaults: the
defaults may change again, what a file was trained with does not.

Mask-file formats:

- 0 (no ``format_version``): flat keys. ``row_scale`` / ``column_scale`` absent: the file
  predates them, so it was unscaled (``"none"``), and its ``weights`` (what multiplies the
  state) are its ``mask``; ``rows`` absent: square (``m = n``); ``normalization`` /
  ``temperature`` absent: not recorded, so not checked on load.
- 1: ``format_version`` and the whole ``config`` (``TransMaskConfig.to_dict()``).

Example:
    >>> old = {"normalization": "softmax", "rows_per_element": 1, "input_mean": [0.0]}
    >>> config_from_legacy_keywords(old).column_scale
    'none'
"""

from __future__ import annotations

import pickle
import zipfile
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import torch

from transmask_gym.masking.config import TransMaskConfig

__all__ = [
    "LEGACY_KEYWORD_DEFAULTS",
    "MASK_FILE_FORMAT_VERSION",
    "config_from_legacy_keywords",
    "read_mask_file",
    "read_weights_only",
    "rows_per_element_from_state_dict",
]

MASK_FILE_FORMAT_VERSION = 1
"""The ``format_version`` that :meth:`~transmask_gym.TransMask.save_mask` writes."""

LEGACY_KEYWORD_DEFAULTS: dict[str, Any] = {
    "normalization": "sparsemax",
    "parameterization": "direct",
    "temperature": 1.0,
    "standardize": "running",
    "clip": None,
    "nonfinite": "raise",
    "mlp_hidden": (1024, 1024, 1024),
    "mlp_input_size": None,
    "init_std": 0.01,
    "logit_scale": 30.0,
    "init_diagonal": 0.0,
    "max_mask_parameters": 300_000_000,
    "row_scale": "l2",
    "column_scale": "none",
}
"""What a TransMask keyword meant in a pre-config checkpoint that does not name it.

TransMask's keyword defaults of the last release before the config, except ``column_scale``:
every checkpoint from before it was saved with the mask's keywords was unscaled. The row
count is not here: such a checkpoint's is read off its mask logits
(:func:`rows_per_element_from_state_dict`).
"""

_MASK_LOGITS = "features_extractor.mask_logits."


def read_weights_only(path: Path, what: str) -> Any:
    """``torch.load(path, weights_only=True)`` on the CPU; a bad file is a clear error.

    Raises:
        FileNotFoundError: If there is no file.
        ValueError: If the file is corrupt, not a torch file, or holds anything but tensors
            and plain data (e.g. a pickle that would run code): the message names the file.
    """
    if not path.is_file():
        raise FileNotFoundError(f"No {what} at {path}.")
    try:
        return torch.load(path, map_location="cpu", weights_only=True)
    except (
        pickle.UnpicklingError,
        RuntimeError,
        EOFError,
        zipfile.BadZipFile,
        ValueError,
    ) as error:
        first_line = (
            str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        )
        raise ValueError(
            f"Refusing to load {path}: it is not a {what} that loads without running code "
            f"(corrupt, truncated, or it holds objects other than tensors and plain data: "
            f"{first_line}). Nothing from it was executed."
        ) from error


def read_mask_file(path: Path) -> dict[str, Any]:
    """A ``save_mask`` file of any format as the current format's dict.

    The dict holds ``n``, ``rows``, ``state_dict``, ``mask``, ``weights``, ``scale``,
    ``shift``, ``clip``, ``state_layout`` and ``mask_fields``: the :data:`MASK_FIELDS` the
    file records (every one from format 1; fewer from format 0, see the module docstring).

    Raises:
        ValueError: For a corrupt or crafted file, one of a newer format, or a dict that is
            not a mask file.
    """
    saved = read_weights_only(path, "TransMask mask file")
    if not isinstance(saved, dict) or "n" not in saved or "state_dict" not in saved:
        raise ValueError(f"{path} is not a TransMask mask file (written by TransMask.save_mask).")
    version = saved.get("format_version", 0)
    if version == 0:
        return _mask_file_from_v0(saved)
    if version == MASK_FILE_FORMAT_VERSION:
        config = TransMaskConfig.from_dict(saved["config"])
        return {**saved, "mask_fields": config.mask_dict()}
    raise ValueError(
        f"{path} is a mask file of format {version!r}; this transmask_gym reads formats 0 to "
        f"{MASK_FILE_FORMAT_VERSION}. Upgrade transmask_gym."
    )


def _mask_file_from_v0(saved: dict[str, Any]) -> dict[str, Any]:
    n = int(saved["n"])
    rows = int(saved.get("rows", n))  # before rows were saved, every mask was square
    fields: dict[str, Any] = {
        "parameterization": saved["parameterization"],
        "rows_per_element": rows // n,
        # These did not exist before they were saved: such a mask was unscaled.
        "row_scale": saved.get("row_scale", "none"),
        "column_scale": saved.get("column_scale", "none"),
    }
    for name in ("normalization", "temperature"):  # not recorded by the oldest files
        if name in saved:
            fields[name] = saved[name]
    converted = {**saved, "rows": rows, "mask_fields": fields}
    if "mask" in saved and "weights" not in saved:  # before row_scale: M multiplied the state
        converted["weights"] = saved["mask"]
    return converted


def config_from_legacy_keywords(
    keywords: Mapping[str, Any], rows_per_element: Callable[[], int] | None = None
) -> TransMaskConfig:
    """The config of a pre-config checkpoint's TransMask keywords (its other keys ignored).

    Args:
        keywords: The saved ``features_extractor_kwargs`` (TransMask's plain keywords, and
            ``input_mean`` / ``input_std`` / ``state_layout``, which are not options).
        rows_per_element: Called when ``keywords`` lack ``rows_per_element`` (format 0): the
            row count read off the saved logits (:func:`rows_per_element_from_state_dict`).
            ``None``: such keywords are an error.

    Raises:
        ValueError: For a missing row count without ``rows_per_element``, or a bad value.
    """
    options = {name: keywords[name] for name in TransMaskConfig.field_names() if name in keywords}
    filled = {**LEGACY_KEYWORD_DEFAULTS, **options}
    if "rows_per_element" not in filled:
        if rows_per_element is None:
            raise ValueError(
                "The saved TransMask keywords do not name rows_per_element, and no saved mask "
                "was given to read the row count from."
            )
        filled["rows_per_element"] = rows_per_element()
    return TransMaskConfig(**filled)


def rows_per_element_from_state_dict(state_dict: Mapping[str, torch.Tensor], n: int) -> int:
    """``m / n`` of the TransMask mask in a format-0 policy's ``state_dict`` over ``n`` elements.

    Only for checkpoints from before the row count was saved (every later file names it).
    The last tensor of the extractor's mask logits holds ``m * n`` numbers: the direct logits'
    ``(m, n)`` weight, or the bias of the paper's MLP's output layer.

    Raises:
        ValueError: If ``state_dict`` holds no mask logits, or their size is not a multiple of
            ``n * n``.

    Example:
        >>> weight = {"features_extractor.mask_logits.weight": torch.zeros(6, 2)}
        >>> rows_per_element_from_state_dict(weight, 2)
        3
    """
    sizes = [value.numel() for key, value in state_dict.items() if _MASK_LOGITS in key]
    if not sizes or sizes[-1] % (n * n):
        raise ValueError(
            f"The checkpoint holds no TransMask mask logits of a multiple of {n}^2 numbers (found "
            f"sizes {sizes}); it was not saved from a policy with a TransMask extractor over "
            f"{n} elements."
        )
    return sizes[-1] // (n * n)
