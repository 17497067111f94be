"""Policy checkpoints that name their head, so loading one with another head fails clearly.

- :class:`HeadCheckpointMixin`: ``save`` / ``load`` for SB3 ``BaseModel`` subclasses that write
  and check a ``"head"`` entry beside SB3's ``state_dict`` and constructor ``data``.
- :func:`read_checkpoint`: reads a checkpoint and checks its head.

Checkpoints written before heads were named (SB3's plain ``policy.save``) count as ``mlp``;
TransMask extractors saved without their row count load with the rows their saved mask has, and
those saved before columns could be scaled load unscaled.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any, ClassVar, TypeVar

import torch
from stable_baselines3.common.utils import get_device

__all__ = ["HeadCheckpointMixin", "read_checkpoint", "saved_rows_per_element"]

_Model = TypeVar("_Model", bound="HeadCheckpointMixin")


def read_checkpoint(path: str | Path, head: str, device: str | torch.device = "cpu") -> dict:
    """The saved ``{"state_dict", "data", "head"}`` of ``path``, checked to be of ``head``.

    Raises:
        FileNotFoundError: If there is no file.
        ValueError: If the file is not a policy checkpoint, or one of another head.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"No policy checkpoint at {path}.")
    saved = torch.load(path, map_location=device, weights_only=False)
    if not isinstance(saved, dict) or "state_dict" not in saved or "data" not in saved:
        raise ValueError(f"{path} is not a policy checkpoint (written by policy.save).")
    found = saved.get("head", "mlp")
    if found != head:
        raise ValueError(
            f"{path} is a checkpoint of the {found!r} head, not of the {head!r} head. Load it with "
            f"the {found!r} head's policy class, or with TrainedPolicy.load(run_directory), which "
            "picks the head from training.json."
        )
    return saved


class HeadCheckpointMixin:
    """``save`` / ``load`` that record and check the head (put it before SB3's base class)."""

    head_name: ClassVar[str] = "mlp"

    def save(self, path: str) -> None:
        """Saves SB3's ``state_dict`` and constructor data plus ``"head"`` to ``path``.

        A TransMask extractor's mask keywords (:meth:`~transmask_gym.TransMask.mask_keywords`)
        are written into the constructor data even where the policy was built without naming
        them, so the policy loads with the mask it was trained with whatever the defaults become.
        """
        torch.save(
            {
                "state_dict": self.state_dict(),  # type: ignore[attr-defined]
                "data": _with_mask_keywords_named(self),
                "head": self.head_name,
            },
            path,
        )

    @classmethod
    def load(cls: type[_Model], path: str, device: str | torch.device = "cpu") -> _Model:
        """Loads what :meth:`save` wrote; a checkpoint of another head raises ``ValueError``."""
        device = get_device(device)
        saved = read_checkpoint(path, cls.head_name, device)
        model = cls(**_with_masks_of_old_checkpoints(saved["data"], saved["state_dict"]))
        model.load_state_dict(saved["state_dict"])  # type: ignore[attr-defined]
        model.to(device)  # type: ignore[attr-defined]
        return model


def _with_mask_keywords_named(model: Any) -> dict[str, Any]:
    from transmask_gym.masking import TransMask

    data: dict[str, Any] = model._get_constructor_parameters()
    extractor = getattr(model, "features_extractor", None)
    if isinstance(extractor, TransMask):
        kwargs = data.get("features_extractor_kwargs") or {}
        data["features_extractor_kwargs"] = {**kwargs, **extractor.mask_keywords()}
    return data


# What a TransMask keyword meant before it existed, for checkpoints that do not name it: every
# mask was unscaled before column_scale. The row count is read off the saved mask instead, since
# a mask built with TransMask's defaults (3 rows per element since rows_per_element exists) and
# saved before policy.save wrote the mask's keywords names no row count either.
_MASK_KEYWORDS_BEFORE_THEY_EXISTED: dict[str, Any] = {"column_scale": "none"}
_MASK_LOGITS = "features_extractor.mask_logits."


def saved_rows_per_element(state_dict: Mapping[str, torch.Tensor], n: int) -> int:
    """``m / n`` of the TransMask mask in a policy's ``state_dict``, for a state of ``n`` elements.

    The last tensor of the extractor's mask logits holds ``m * n`` numbers: the direct logits'
    ``(m, n)`` weight, or the bias of the paper's MLP's output layer; ``m`` is a multiple of ``n``.

    Raises:
        ValueError: If ``state_dict`` holds no mask logits, or their size is not a multiple of
            ``n * n``.

    Example:
        >>> saved_rows_per_element({"features_extractor.mask_logits.weight": torch.zeros(6, 2)}, 2)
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


def _with_masks_of_old_checkpoints(
    data: dict[str, Any], state_dict: Mapping[str, torch.Tensor]
) -> dict[str, Any]:
    from transmask_gym.masking import TransMask
    from transmask_gym.masking.spaces import flat_layout_of_space

    extractor_class = data.get("features_extractor_class")
    kwargs = data.get("features_extractor_kwargs")
    if not (isinstance(extractor_class, type) and issubclass(extractor_class, TransMask)):
        return data
    if not isinstance(kwargs, dict):
        return data
    filled = {**_MASK_KEYWORDS_BEFORE_THEY_EXISTED, **kwargs}
    if "rows_per_element" not in filled:
        n, _ = flat_layout_of_space(data["observation_space"])
        filled["rows_per_element"] = saved_rows_per_element(state_dict, n)
    return {**data, "features_extractor_kwargs": filled}
