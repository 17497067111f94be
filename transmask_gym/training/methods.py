"""The methods registry: a method name to the features extractor in front of the policy head.

- :class:`MethodSpec`: one method (extractor class path and its fixed keywords; plain data).
- :data:`METHODS`: ``bc``, ``transmask`` (softmax), ``transmask-sparsemax``, ``transmask-entmax15``,
  and ``transmask-l2`` / ``transmask-sparsemax-l2`` (rows of ``M`` scaled to unit L2 norm);
  ``bc-pixels``, ``transmask-pixels``, ``transmask-sparsemax-pixels``: the same over a trainable
  ResNet-18 per camera, for ``obs_mode="pixels"`` (:mod:`transmask_gym.masking.pixels`).
- :func:`get_method`: looks a name up; an unknown name lists the known ones.
- :func:`extractor_kwargs`: the method's extractor keywords plus the demonstrations' statistics.

Every method sees the same input standardisation (mean and standard deviation of the
demonstrations, saved with the policy), so BC and TransMASK differ only by the mask.

Example:
    >>> get_method("transmask-sparsemax").extractor_kwargs["normalization"]
    'sparsemax'
    >>> sorted(METHODS)[:4]
    ['bc', 'bc-pixels', 'transmask', 'transmask-entmax15']
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

__all__ = ["METHODS", "MethodSpec", "extractor_kwargs", "get_method"]


@dataclass(frozen=True)
class MethodSpec:
    """One method: which extractor, with which fixed keywords.

    Attributes:
        name: Registry name.
        extractor: ``"module:Class"`` of an SB3 ``BaseFeaturesExtractor``.
        extractor_kwargs: Fixed keywords of the extractor (plain data).
        masked: Whether the extractor is a TransMask (has a mask to read out).
        description: One line for ``--help`` and reports.
        needs_layout: The extractor needs the state layout even without a mask (the pixel
            extractors: it says where the images are).
    """

    name: str
    extractor: str
    extractor_kwargs: Mapping[str, Any] = field(default_factory=dict)
    masked: bool = False
    description: str = ""
    needs_layout: bool = False

    def extractor_class(self) -> type[BaseFeaturesExtractor]:
        """Imports and returns the extractor class."""
        module_name, _, class_name = self.extractor.partition(":")
        cls: type[BaseFeaturesExtractor] = getattr(importlib.import_module(module_name), class_name)
        return cls


def _transmask(
    name: str, normalization: str, row_scale: str = "none", pixels: bool = False
) -> MethodSpec:
    kwargs = {"normalization": normalization, "standardize": "fixed"}
    if row_scale != "none":
        kwargs["row_scale"] = row_scale
    scaled = "" if row_scale == "none" else f", rows scaled to unit {row_scale}"
    encoder = " over a trainable ResNet-18 per camera (obs_mode=pixels)" if pixels else ""
    return MethodSpec(
        name=name,
        extractor=f"transmask_gym.masking:{'PixelTransMask' if pixels else 'TransMask'}",
        extractor_kwargs=kwargs,
        masked=True,
        description=f"TransMASK: a learned static {normalization} mask z = M s before the head"
        + scaled
        + encoder,
        needs_layout=pixels,
    )


METHODS: dict[str, MethodSpec] = {
    "bc": MethodSpec(
        name="bc",
        extractor="transmask_gym.masking:NormalizedFlattenExtractor",
        description="plain BC: the standardised state goes straight to the head",
    ),
    "transmask": _transmask("transmask", "softmax"),
    "transmask-sparsemax": _transmask("transmask-sparsemax", "sparsemax"),
    "transmask-entmax15": _transmask("transmask-entmax15", "entmax15"),
    "transmask-l2": _transmask("transmask-l2", "softmax", row_scale="l2"),
    "transmask-sparsemax-l2": _transmask("transmask-sparsemax-l2", "sparsemax", row_scale="l2"),
    "bc-pixels": MethodSpec(
        name="bc-pixels",
        extractor="transmask_gym.masking:PixelFlattenExtractor",
        description="plain BC over a trainable ResNet-18 per camera (obs_mode=pixels)",
        needs_layout=True,
    ),
    "transmask-pixels": _transmask("transmask-pixels", "softmax", pixels=True),
    "transmask-sparsemax-pixels": _transmask(
        "transmask-sparsemax-pixels", "sparsemax", pixels=True
    ),
}


def get_method(name: str) -> MethodSpec:
    """The method called ``name``.

    Raises:
        ValueError: For an unknown name; the message lists the known ones.
    """
    if name not in METHODS:
        raise ValueError(f"Unknown method {name!r}; known methods: {sorted(METHODS)}.")
    return METHODS[name]


def extractor_kwargs(
    method: MethodSpec,
    standardization: Mapping[str, Any],
    state_layout: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """The full ``features_extractor_kwargs`` of ``method`` (plain data, saved with the policy).

    Args:
        method: The method.
        standardization: ``fit_standardization(...)`` of the demonstrations.
        state_layout: ``StateLayout.to_dict()``; given to masked extractors for their read-out.
    """
    kwargs = {**method.extractor_kwargs, **standardization}
    if (method.masked or method.needs_layout) and state_layout is not None:
        kwargs["state_layout"] = dict(state_layout)
    return kwargs
