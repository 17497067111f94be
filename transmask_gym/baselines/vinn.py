"""VINN (Pari et al. 2021): a BYOL-pre-trained encoder and a kNN policy over the demonstrations.

- :class:`VINNConfig`: the BYOL pre-training (:class:`~.byol.BYOLConfig` fields) plus the kNN
  policy's ``k``, ``temperature`` and ``metric``.
- :func:`fit_vinn`: pre-trains on the demonstrations and returns the
  :class:`~.knn.KNNPolicy` over them.
- :func:`uses_images`: whether VINN pre-trains on camera images for a demonstration set.

VINN's reference (jyopari/VINN): Euclidean distance on the raw embeddings, ``k = 5`` on the
robot, weights ``softmax(-d)`` (temperature 1). What BYOL sees depends on the demonstrations:

- a ``visual`` state collected with ``store_images=True`` (:mod:`transmask_gym.data.images`):
  ``byol-pytorch`` on the stored images of both cameras with VINN's augmentations
  (:mod:`.byol_images`). The trained ResNet-18 trunk is saved as a ``state_dict`` file; the
  scene's own image encoder loads it (``image_weights=<file>``, with the scene's ``image_dim``
  projection and ``feature_seed``), so the bank's image features (re-encoded from the stored
  frames) and the ones the policy meets at evaluation come from the same function. The kNN
  compares the ``image_env`` / ``image_ego`` features only; :attr:`~.knn.KNNFit.scene_kwargs`
  carries ``image_weights`` to the evaluation.
- a ``pixels`` state (the raw camera images are in the state): ``byol-pytorch`` on the images
  of both cameras cut out of the demonstrations' states; the kNN embeds each observation's
  images with the trained trunk (:class:`~.byol_images.PixelEmbeddingExtractor`, 512 numbers
  per camera), whose weights travel inside the policy;
- any other state (privileged, ``boxes``, ``visual`` without stored images): the state BYOL of
  :mod:`.byol` on the vector, with Gaussian-noise views.

Example:
    >>> VINNConfig().k, VINNConfig().temperature, VINNConfig().metric
    (5, 1.0, 'euclidean')
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from transmask_gym.baselines.byol import BYOLConfig, train_state_byol
from transmask_gym.baselines.byol_images import (
    ROLE_GROUPS,
    ImageFeatureExtractor,
    PixelEmbeddingExtractor,
    pixel_images,
    train_image_byol,
)
from transmask_gym.baselines.knn import (
    KNN_METRICS,
    KNNFit,
    check_k,
    knn_over_encoder,
    knn_policy,
)
from transmask_gym.data.images import load_demo_images
from transmask_gym.data.storage import DemoSet
from transmask_gym.layout import IMAGE_GROUPS
from transmask_gym.observations.features import ImageEncoder

__all__ = ["TRUNK_FILE", "VINNConfig", "fit_vinn", "uses_images"]

TRUNK_FILE = "vinn_image_trunk.pt"


@dataclass
class VINNConfig(BYOLConfig):
    """VINN's options.

    Attributes:
        k: Neighbours averaged (VINN: 5).
        temperature: Softmax temperature of the weights ``softmax(-d / temperature)``.
        metric: ``euclidean`` (VINN) or ``cosine``.
    """

    k: int = field(default=5, metadata={"help": "kNN neighbours averaged (VINN: 5)."})
    temperature: float = field(default=1.0, metadata={"help": "kNN softmax temperature."})
    metric: str = field(default="euclidean", metadata={"help": "kNN distance: euclidean, cosine."})

    def __post_init__(self) -> None:
        super().__post_init__()
        if isinstance(self.k, bool) or int(self.k) < 1:
            raise ValueError(f"VINN's k must be a positive int, got {self.k!r}.")
        if not self.temperature > 0:
            raise ValueError(f"VINN's temperature must be positive, got {self.temperature!r}.")
        if self.metric not in KNN_METRICS:
            raise ValueError(f"Unknown kNN metric {self.metric!r}; choose one of {KNN_METRICS}.")


def uses_images(demos: DemoSet) -> bool:
    """Whether VINN's BYOL sees camera images (a ``pixels`` state, or stored ``visual`` ones)."""
    visual = demos.manifest.get("visual") or {}
    stored = visual.get("mode") == "visual" and demos.manifest.get("images") is not None
    return stored or visual.get("mode") == "pixels"


def _fit_pixels(demos: DemoSet, config: VINNConfig, seed: int) -> KNNFit:
    """VINN on a ``pixels`` state: BYOL on the images in the states, the trunk in the policy."""
    layout = dict(demos.manifest["state_layout"])
    images = pixel_images(demos.observations(), layout, IMAGE_GROUPS)
    trunk, curve = train_image_byol(images, config, seed=seed)

    def load(extractor: Any) -> None:
        extractor.trunk.load_state_dict(trunk.state_dict())

    kwargs = {"state_layout": layout, "cameras": IMAGE_GROUPS}
    policy = knn_policy(
        demos, PixelEmbeddingExtractor, kwargs, load, config.k, config.temperature, config.metric
    )
    return KNNFit(policy, curve)


def fit_vinn(
    demos: DemoSet, config: VINNConfig, seed: int = 0, weights_dir: Path | str | None = None
) -> KNNFit:
    """BYOL on ``demos`` (their images, or their states), then the kNN policy over them.

    Args:
        demos: The demonstrations (saved, for the image mode: the images live beside them).
        config: VINN's options.
        seed: Seed of the pre-training.
        weights_dir: Where the image mode saves the trunk (:data:`TRUNK_FILE`; default a new
            temporary directory).

    Raises:
        ValueError: If ``config.k`` exceeds the number of transitions (checked before the
            pre-training), or there are fewer transitions than one BYOL batch.
    """
    check_k(config.k, demos.n_transitions)
    if not uses_images(demos):
        encoder, curve = train_state_byol(demos.observations(), config, seed=seed)
        policy = knn_over_encoder(encoder, demos, config.k, config.temperature, config.metric)
        return KNNFit(policy, curve)
    if (demos.manifest.get("visual") or {}).get("mode") == "pixels":
        return _fit_pixels(demos, config, seed)
    if weights_dir is None:
        weights_dir = tempfile.mkdtemp(prefix="vinn_")

    images = load_demo_images(demos)
    frames = {role: images.stacked(role) for role in images.roles if role in ROLE_GROUPS}
    trunk, curve = train_image_byol(np.concatenate(list(frames.values())), config, seed=seed)
    path = Path(weights_dir).resolve() / TRUNK_FILE
    path.parent.mkdir(parents=True, exist_ok=True)
    torch.save(trunk.state_dict(), path)
    visual = demos.manifest["visual"]
    image_encoder = ImageEncoder(
        weights=str(path), dim=int(visual["image_dim"]), seed=int(visual["feature_seed"])
    )
    layout = demos.layout
    observations = demos.observations().copy()
    for role, stack in frames.items():
        features = np.concatenate(
            [image_encoder(stack[i : i + 64]) for i in range(0, len(stack), 64)]
        )
        observations[:, layout.group(ROLE_GROUPS[role]).slice] = features
    groups = [ROLE_GROUPS[role] for role in frames]
    policy = knn_policy(
        demos,
        ImageFeatureExtractor,
        {"state_layout": layout.to_dict(), "groups": tuple(groups or IMAGE_GROUPS)},
        lambda extractor: None,
        config.k,
        config.temperature,
        config.metric,
        observations=observations,
    )
    return KNNFit(policy, curve, {"image_weights": str(path)})
