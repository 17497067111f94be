"""BYOL on camera images with ``byol-pytorch`` and VINN's augmentations.

- :func:`vinn_augmentation`: VINN's views: random resized crop (scale 0.6 to 1), colour jitter
  (p 0.3), grayscale (p 0.2), Gaussian blur (p 0.2), no flip, then ImageNet normalisation.
- :func:`resnet18_trunk`: a seeded torchvision ResNet-18 whose ``fc`` is the identity (512-d
  average-pooled embeddings; no ImageNet weights can be downloaded here).
- :func:`train_image_byol`: pre-trains the trunk with ``byol_pytorch.BYOL`` on ``(N, H, W, 3)``
  uint8 images; returns it (eval mode) with the loss of every epoch.
- :class:`ImageFeatureExtractor`: an SB3 features extractor that keeps the image-feature groups
  of a ``visual`` state (what VINN's kNN compares).
- :class:`PixelEmbeddingExtractor`: an SB3 features extractor that cuts the camera images out
  of a flat ``obs_mode="pixels"`` state (groups ``image_env`` / ``image_ego``, each an
  ``(H, W, 3)`` image flattened, values 0..255) and concatenates a ResNet-18 trunk's embedding
  of each; :func:`pixel_images`: those images of a batch of flat states, uint8 ``(N, H, W, 3)``.
- :data:`ROLE_GROUPS`: camera role to image group (:data:`~transmask_gym.layout.IMAGE_GROUPS`).

VINN (jyopari/VINN) pre-trains a ResNet-50 from ImageNet weights at 224 px with batch 168 and
Adam 3e-4; on this CPU the trunk is a ResNet-18 at the scene's image size. ``byol-pytorch`` 0.9
turns simplicial embeddings on by default; VINN has none, so they are off here
(``use_simplicial_embeddings=False``). The hidden layer is the trunk's ``avgpool``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

from transmask_gym._optional import import_optional
from transmask_gym.baselines.byol import BYOLConfig
from transmask_gym.layout import IMAGE_GROUPS, StateLayout

__all__ = [
    "ROLE_GROUPS",
    "ImageFeatureExtractor",
    "PixelEmbeddingExtractor",
    "pixel_images",
    "resnet18_trunk",
    "train_image_byol",
    "vinn_augmentation",
]

ROLE_GROUPS = {"env": "image_env", "ego": "image_ego"}

_MEAN = (0.485, 0.456, 0.406)
_STD = (0.229, 0.224, 0.225)


def vinn_augmentation(image_size: int) -> nn.Module:
    """VINN's BYOL augmentation of ``(B, 3, H, W)`` float images in ``[0, 1]``."""
    T = import_optional("torchvision.transforms", extra="baselines", purpose="VINN's augmentation")

    return nn.Sequential(
        T.RandomResizedCrop((image_size, image_size), scale=(0.6, 1.0), antialias=True),
        T.RandomApply(nn.ModuleList([T.ColorJitter(0.8, 0.8, 0.8, 0.2)]), p=0.3),
        T.RandomGrayscale(p=0.2),
        T.RandomApply(nn.ModuleList([T.GaussianBlur((3, 3), (1.0, 2.0))]), p=0.2),
        T.Normalize(mean=torch.tensor(_MEAN), std=torch.tensor(_STD)),
    )


def resnet18_trunk(seed: int = 0) -> nn.Module:
    """A seeded, randomly initialised torchvision ResNet-18 with ``fc = Identity`` (512-d)."""
    resnet18 = import_optional("torchvision.models", extra="baselines").resnet18
    torch.manual_seed(seed)
    trunk = resnet18(weights=None)
    trunk.fc = nn.Identity()
    return trunk


def _to_float(images: np.ndarray) -> torch.Tensor:
    array = np.asarray(images)
    if array.ndim != 4 or array.shape[-1] != 3 or array.dtype != np.uint8:
        raise ValueError(
            f"Expected (N, H, W, 3) uint8 images, got {array.shape} {array.dtype}; pass the "
            "camera images as stored with the demonstrations."
        )
    return torch.as_tensor(array).permute(0, 3, 1, 2).float() / 255.0


def train_image_byol(
    images: np.ndarray, config: BYOLConfig, seed: int = 0
) -> tuple[nn.Module, list[float]]:
    """Pre-trains a ResNet-18 trunk on ``(N, H, W, 3)`` uint8 images with ``byol-pytorch``.

    Args:
        images: The demonstrations' camera images (square).
        config: Epochs, batch, lr, EMA decay, projection sizes (``hidden``, ``embed_dim`` and
            ``noise_std`` are the state BYOL's and unused here).
        seed: Seed of the trunk, the batches and the augmentations.

    Returns:
        The trunk (eval mode) and the mean loss of every epoch.
    """
    BYOL = import_optional("byol_pytorch", extra="baselines", purpose="VINN's BYOL").BYOL

    data = _to_float(images)
    size = int(data.shape[-1])
    if data.shape[-2] != size:
        raise ValueError(f"BYOL needs square images, got {tuple(data.shape[-2:])}.")
    if len(data) < config.batch_size:
        raise ValueError(
            f"BYOL needs at least one batch of images: got {len(data)}, batch_size="
            f"{config.batch_size}."
        )
    trunk = resnet18_trunk(seed)
    augment = vinn_augmentation(size)
    learner = BYOL(
        trunk,
        image_size=size,
        hidden_layer="avgpool",
        projection_size=config.projection_size,
        projection_hidden_size=config.projection_hidden,
        augment_fn=augment,
        moving_average_decay=config.ema_decay,
        use_simplicial_embeddings=False,
    )
    optimizer = torch.optim.Adam(learner.parameters(), lr=config.lr)
    rng = np.random.default_rng(seed)
    curve: list[float] = []
    learner.train()
    for _ in range(config.epochs):
        order = rng.permutation(len(data))
        losses = []
        for start in range(0, len(data) - config.batch_size + 1, config.batch_size):
            loss = learner(data[order[start : start + config.batch_size]])
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            learner.update_moving_average()
            losses.append(float(loss.detach()))
        curve.append(float(np.mean(losses)))
    trunk.eval()
    return trunk, curve


class ImageFeatureExtractor(BaseFeaturesExtractor):
    """The image-feature groups of a visual state (``image_env``, ``image_ego``), concatenated.

    VINN's kNN compares demonstrations by their image embeddings only; in the ``visual`` state
    those are the groups the scene's image encoder fills (with the BYOL-trained trunk once the
    scene is made with ``image_weights=<trunk file>``). No weights of its own.

    Args:
        observation_space: The flat ``Box`` of a ``visual`` scene.
        state_layout: ``StateLayout.to_dict()`` of that scene.
        groups: The groups kept, in this order.

    Raises:
        ValueError: When a group is missing (the state has no image features).
    """

    index: torch.Tensor

    def __init__(
        self,
        observation_space: spaces.Space,
        state_layout: Mapping[str, Any],
        groups: Sequence[str] = IMAGE_GROUPS,
    ) -> None:
        layout = StateLayout.from_dict(state_layout)
        missing = [name for name in groups if name not in layout.names]
        if missing:
            raise ValueError(
                f"The state has no image-feature group(s) {missing}; VINN's image mode needs a "
                "scene with obs_mode='visual'."
            )
        index = np.concatenate([np.arange(layout.size)[layout.group(g).slice] for g in groups])
        super().__init__(observation_space, features_dim=len(index))
        self.register_buffer("index", torch.as_tensor(index, dtype=torch.long))

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        """``(B, n)`` visual states to their ``(B, features_dim)`` image features."""
        return observations.index_select(1, self.index)


def _image_slices(layout: StateLayout, cameras: Sequence[str]) -> tuple[list[slice], int]:
    """The slices of the camera groups in a pixels state and their (square) image size."""
    missing = [name for name in cameras if name not in layout.names]
    if missing:
        raise ValueError(
            f"The state has no camera image group(s) {missing} (groups: {layout.names[:6]}...); "
            "an image method needs a scene with obs_mode='pixels'."
        )
    slices, sizes = [], set()
    for name in cameras:
        group = layout.group(name)
        side = math.isqrt(group.size // 3)
        if side * side * 3 != group.size:
            raise ValueError(
                f"Group {name!r} holds {group.size} numbers, not an (H, H, 3) image; an image "
                "method needs obs_mode='pixels' (raw images), not image features."
            )
        slices.append(group.slice)
        sizes.add(side)
    if len(sizes) != 1:
        raise ValueError(f"The cameras' images differ in size: {sorted(sizes)}.")
    return slices, sizes.pop()


def pixel_images(
    observations: np.ndarray, state_layout: Mapping[str, Any], cameras: Sequence[str]
) -> np.ndarray:
    """The camera images of ``(N, n)`` pixels states: ``(N * len(cameras), H, W, 3)`` uint8."""
    slices, side = _image_slices(StateLayout.from_dict(state_layout), cameras)
    array = np.asarray(observations)
    images = [array[:, part].reshape(len(array), side, side, 3) for part in slices]
    return np.clip(np.concatenate(images), 0, 255).round().astype(np.uint8)


class PixelEmbeddingExtractor(BaseFeaturesExtractor):
    """A ResNet-18 trunk's embedding of each camera image of a flat pixels state, concatenated.

    The trunk's weights come from the policy's ``state_dict`` (VINN copies the BYOL-trained
    trunk in); it always runs in eval mode (its batch norms use their running statistics).

    Args:
        observation_space: The flat ``Box`` of an ``obs_mode="pixels"`` scene.
        state_layout: ``StateLayout.to_dict()`` of that scene.
        cameras: The image groups embedded (default both).
    """

    mean: torch.Tensor
    std: torch.Tensor

    def __init__(
        self,
        observation_space: spaces.Space,
        state_layout: Mapping[str, Any],
        cameras: Sequence[str] = IMAGE_GROUPS,
    ) -> None:
        layout = StateLayout.from_dict(state_layout)
        if observation_space.shape != (layout.size,):
            raise ValueError(
                f"The layout describes {layout.size} elements, the observation space "
                f"{observation_space.shape}."
            )
        self._slices, self.image_size = _image_slices(layout, cameras)
        super().__init__(observation_space, features_dim=512 * len(self._slices))
        self.trunk = resnet18_trunk(0)
        self.trunk.requires_grad_(False)
        self.register_buffer("mean", torch.tensor(_MEAN).view(1, 3, 1, 1))
        self.register_buffer("std", torch.tensor(_STD).view(1, 3, 1, 1))

    def train(self, mode: bool = True) -> PixelEmbeddingExtractor:
        """Keeps the trunk in eval mode whatever ``mode`` (a frozen, pre-trained embedding)."""
        super().train(mode)
        self.trunk.eval()
        return self

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        """``(B, n)`` pixels states to ``(B, 512 * cameras)`` embeddings."""
        side, parts = self.image_size, []
        for part in self._slices:
            images = observations[:, part].reshape(-1, side, side, 3).permute(0, 3, 1, 2)
            parts.append(self.trunk((images / 255.0 - self.mean) / self.std))
        return torch.cat(parts, dim=1)
