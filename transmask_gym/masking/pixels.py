"""A trainable image encoder before the mask: pixels -> visual state -> ``z = M s``, end to end.

- :class:`PixelStateEncoder`: a ``torch.nn.Module`` that turns the ``obs_mode="pixels"``
  observation into the visual state ``[image_env, image_ego, box/..., robot]``: a trainable
  ResNet-18 trunk and projection per camera (the fixed encoder's pieces,
  :mod:`transmask_gym.observations.features`), each camera's features batch-normalised, the other
  groups standardised.
- :class:`PixelTransMask`: :class:`~transmask_gym.TransMask` over that state (a subclass, so
  the mask read-out, AUROC and heat-maps name ``image_env`` / ``image_ego`` / ``box/...`` /
  ``robot`` as for the fixed features).
- :class:`PixelFlattenExtractor`: the same encoder without a mask (the BC baseline).
- :func:`encoded_layout`: the layout of the encoded state.

The policy loss trains everything: encoder weights, projection and mask. Both extractors are
SB3 ``BaseFeaturesExtractor`` s and take plain-data keywords, so one line plugs them in (with
SB3 algorithms or imitation's BC through an ``ActorCriticPolicy``)::

    layout = env.get_wrapper_attr("state_layout").to_dict()   # an obs_mode="pixels" scene
    policy_kwargs = dict(features_extractor_class=PixelTransMask,
                         features_extractor_kwargs=dict(state_layout=layout))

They are device-agnostic (``policy.to("cuda")`` moves the trunks, statistics and mask). The
ResNet's batch norms follow the policy's training mode; in training a batch needs more than one
observation. On a CPU this is slow (ResNet-18 forward and backward per camera per sample); it is
meant for a GPU, and the tests run it at 32 x 32 for a few steps.

Example:
    >>> from transmask_gym.layout import StateLayout
    >>> image = 32 * 32 * 3
    >>> layout = StateLayout.from_sizes(
    ...     [("image_env", image, False), ("image_ego", image, False), ("robot", 4, True)])
    >>> encoded_layout(layout, image_dim=8).names, encoded_layout(layout, image_dim=8).size
    (['image_env', 'image_ego', 'robot'], 20)
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

from transmask_gym.layout import IMAGE_GROUPS, StateLayout
from transmask_gym.masking.extractor import TransMask
from transmask_gym.masking.spaces import flat_layout_of_space
from transmask_gym.masking.standardize import Standardizer
from transmask_gym.observations.features import (
    RESNET_DIM,
    build_trunk,
    image_normalizer,
    projection_matrix,
)

__all__ = [
    "PixelFlattenExtractor",
    "PixelStateEncoder",
    "PixelTransMask",
    "encoded_layout",
]


def _image_side(layout: StateLayout, name: str) -> int:
    size = layout.group(name).size
    side = math.isqrt(size // 3)
    if size % 3 or side * side * 3 != size:
        raise ValueError(
            f"Group {name!r} holds {size} numbers, not a square RGB image (H * H * 3): the "
            "state_layout must come from an obs_mode='pixels' scene (the raw images), not "
            "'visual' (their fixed features)."
        )
    return side


def encoded_layout(layout: StateLayout, image_dim: int) -> StateLayout:
    """``layout`` (of the pixels observation) with each image group ``image_dim`` numbers long."""
    missing = [name for name in IMAGE_GROUPS if name not in layout.names]
    if missing:
        raise ValueError(
            f"The state_layout has no {missing}: the pixel extractors need an obs_mode='pixels' "
            f"scene's layout (its groups: {layout.names[:6]}...)."
        )
    return StateLayout.from_sizes(
        (g.name, image_dim if g.name in IMAGE_GROUPS else g.size, g.relevant) for g in layout.groups
    )


class PixelStateEncoder(torch.nn.Module):
    """The pixels observation -> the visual state, with a trainable encoder per camera.

    Args:
        state_layout: ``StateLayout.to_dict()`` of the ``obs_mode="pixels"`` observation.
        image_dim: Features per camera after the (trainable) projection.
        weights: Initial trunk weights: ``"random"`` (default), ``"auto"``, ``"imagenet"`` or a
            state-dict path, as for :class:`~transmask_gym.observations.ImageEncoder`.
        encoder_seed: Seed of the trunks' random initialisation and of the projection's start
            (the fixed encoder's projection matrix).
        share_trunk: One trunk for both cameras (default: one each).
        standardize: Of the non-image groups: ``"fixed"`` (``input_mean`` / ``input_std``),
            ``"running"`` or ``"none"``; default ``"fixed"`` when the statistics are given.
        input_mean: Per-element means of the whole observation (the image entries are unused:
            images get ImageNet's normalisation).
        input_std: Per-element standard deviations, likewise.

    Raises:
        ValueError: For a layout without square image groups or a bad ``image_dim``.
    """

    rest_index: torch.Tensor

    def __init__(
        self,
        state_layout: Mapping[str, Any],
        *,
        image_dim: int = 64,
        weights: str = "random",
        encoder_seed: int = 0,
        share_trunk: bool = False,
        standardize: str | None = None,
        input_mean: Sequence[float] | None = None,
        input_std: Sequence[float] | None = None,
    ) -> None:
        super().__init__()
        layout = StateLayout.from_dict(state_layout)
        if isinstance(image_dim, bool) or not 1 <= int(image_dim) <= RESNET_DIM:
            raise ValueError(f"image_dim must be an int in 1..{RESNET_DIM}, got {image_dim!r}.")
        self.image_dim = int(image_dim)
        self.input_layout = layout
        self.layout = encoded_layout(layout, self.image_dim)
        self.sides = {name: _image_side(layout, name) for name in IMAGE_GROUPS}
        self._image_slices = {name: layout.group(name).slice for name in IMAGE_GROUPS}
        rest = [g for g in layout.groups if g.name not in IMAGE_GROUPS]
        rest_index = np.concatenate(
            [np.arange(g.slice.start, g.slice.stop) for g in rest] or [np.zeros(0, np.int64)]
        )
        self.register_buffer("rest_index", torch.as_tensor(rest_index, dtype=torch.long))
        # Output order: the layout's group order, image groups replaced by their features.
        self._order = [g.name if g.name in IMAGE_GROUPS else None for g in layout.groups]
        self._rest_sizes = [g.size for g in rest]
        mode = standardize or (
            "fixed" if input_mean is not None and input_std is not None else "running"
        )
        pick = rest_index.tolist()
        self.standardizer = Standardizer(
            len(pick),
            mode=mode,
            mean=None if input_mean is None else [float(input_mean[i]) for i in pick],
            std=None if input_std is None else [float(input_std[i]) for i in pick],
        )
        self.normalize = image_normalizer()
        cameras = ("shared",) if share_trunk else IMAGE_GROUPS
        self.trunks = torch.nn.ModuleDict(
            {camera: build_trunk(weights, encoder_seed) for camera in cameras}
        )
        self.share_trunk = bool(share_trunk)
        matrix = projection_matrix(self.image_dim, encoder_seed)
        self.projections = torch.nn.ModuleDict()
        self.feature_norms = torch.nn.ModuleDict()
        for name in IMAGE_GROUPS:
            projection: torch.nn.Module = torch.nn.Identity()
            if matrix is not None:
                linear = torch.nn.Linear(RESNET_DIM, self.image_dim, bias=False)
                with torch.no_grad():
                    linear.weight.copy_(torch.as_tensor(matrix.T, dtype=torch.float32))
                projection = linear
            self.projections[name] = projection
            self.feature_norms[name] = torch.nn.BatchNorm1d(self.image_dim, affine=False)

    def trunk(self, name: str) -> torch.nn.Module:
        """The trunk of image group ``name``."""
        return self.trunks["shared" if self.share_trunk else name]

    def image_features(self, name: str, observations: torch.Tensor) -> torch.Tensor:
        """``(B, image_dim)`` features of image group ``name`` of flat ``observations``."""
        side = self.sides[name]
        pixels = observations[:, self._image_slices[name]].reshape(-1, side, side, 3)
        features = self.projections[name](self.trunk(name)(self.normalize(pixels)))
        normed: torch.Tensor = self.feature_norms[name](features)
        return normed

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        """``(B, n_pixels_obs)`` -> ``(B, layout.size)``: the encoded visual state."""
        flat = observations.reshape(observations.shape[0], -1).float()
        rest = self.standardizer(flat.index_select(1, self.rest_index))
        rest_parts = iter(torch.split(rest, self._rest_sizes, dim=1) if self._rest_sizes else ())
        parts = [
            next(rest_parts) if name is None else self.image_features(name, flat)
            for name in self._order
        ]
        return torch.cat(parts, dim=1)


def _check_space(observation_space: spaces.Space, layout: Mapping[str, Any]) -> None:
    n, _ = flat_layout_of_space(observation_space)
    size = StateLayout.from_dict(layout).size
    if n != size:
        raise ValueError(
            f"state_layout describes {size} elements but the observation space has {n}: pass the "
            "layout of the same obs_mode='pixels' scene."
        )


class PixelTransMask(TransMask):
    """TransMask over the visual state that a trainable encoder makes from the raw pixels.

    ``features_dim`` is the encoded state's size (``2 * image_dim`` + boxes + robot). The mask,
    its read-out (:meth:`importance_by_group`, ``layout``) and its saving work as for
    :class:`~transmask_gym.TransMask` on the encoded state.

    Args:
        observation_space: The flat ``Box`` of an ``obs_mode="pixels"`` scene.
        state_layout: That scene's ``StateLayout.to_dict()`` (required: it says where the
            images are).
        image_dim: Features per camera.
        weights: Initial trunk weights (see :class:`PixelStateEncoder`).
        encoder_seed: Seed of the encoder's initialisation.
        share_trunk: One trunk for both cameras.
        standardize: Of the non-image groups (see :class:`PixelStateEncoder`); the mask itself
            sees the already standardised state.
        input_mean: Per-element means of the whole observation.
        input_std: Per-element standard deviations of the whole observation.
        **mask_kwargs: :class:`~transmask_gym.TransMask` options (``normalization``,
            ``temperature``, ``logit_scale``, ``row_scale``, ``rows_per_element``, ...).
            ``image_penalty`` defaults to 0 here: the encoder is trained to make the image
            features worth reading, and a mask that paid for them would starve it.

    Example:
        >>> import gymnasium as gym
        >>> layout = StateLayout.from_sizes(
        ...     [("image_env", 3072, False), ("image_ego", 3072, False), ("robot", 4, True)])
        >>> space = gym.spaces.Box(0.0, 255.0, shape=(layout.size,), dtype=np.float32)
        >>> extractor = PixelTransMask(
        ...     space, state_layout=layout.to_dict(), image_dim=8, rows_per_element=1)
        >>> extractor(torch.zeros(2, layout.size)).shape
        torch.Size([2, 20])
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        state_layout: Mapping[str, Any],
        *,
        image_dim: int = 64,
        weights: str = "random",
        encoder_seed: int = 0,
        share_trunk: bool = False,
        standardize: str | None = None,
        input_mean: Sequence[float] | None = None,
        input_std: Sequence[float] | None = None,
        **mask_kwargs: Any,
    ) -> None:
        _check_space(observation_space, state_layout)
        encoder = PixelStateEncoder(
            state_layout,
            image_dim=image_dim,
            weights=weights,
            encoder_seed=encoder_seed,
            share_trunk=share_trunk,
            standardize=standardize,
            input_mean=input_mean,
            input_std=input_std,
        )
        encoded = spaces.Box(-np.inf, np.inf, shape=(encoder.layout.size,), dtype=np.float32)
        if "config" not in mask_kwargs:
            mask_kwargs.setdefault("image_penalty", 0.0)
        super().__init__(
            encoded, standardize="none", state_layout=encoder.layout.to_dict(), **mask_kwargs
        )
        self._observation_space = observation_space
        self.encoder = encoder

    def forward(self, observations: torch.Tensor | Mapping[str, torch.Tensor]) -> torch.Tensor:
        """``z = M s`` with ``s`` the encoded state of the pixel ``observations``."""
        if isinstance(observations, Mapping):
            raise TypeError("PixelTransMask takes the flat obs_mode='pixels' observation.")
        return super().forward(self.encoder(observations))


class PixelFlattenExtractor(BaseFeaturesExtractor):
    """The trainable encoder without a mask: the policy head reads the encoded state.

    Args:
        observation_space: The flat ``Box`` of an ``obs_mode="pixels"`` scene.
        state_layout: That scene's ``StateLayout.to_dict()``.
        **encoder_kwargs: :class:`PixelStateEncoder` options.
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        state_layout: Mapping[str, Any],
        **encoder_kwargs: Any,
    ) -> None:
        _check_space(observation_space, state_layout)
        encoder = PixelStateEncoder(state_layout, **encoder_kwargs)
        super().__init__(observation_space, features_dim=encoder.layout.size)
        self.encoder = encoder
        self.layout = encoder.layout

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        """The encoded visual state, ``(B, features_dim)``."""
        encoded: torch.Tensor = self.encoder(observations)
        return encoded
