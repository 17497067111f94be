"""VINN (Pari et al. 2021): a BYOL-pre-trained encoder and a kNN policy over the demonstrations.

- :class:`VINNConfig`: the BYOL pre-training (:class:`~.byol.BYOLConfig` fields) plus the kNN
  policy's ``k``, ``temperature`` and ``metric``.
- :func:`fit_vinn`: pre-trains the encoder on the demonstrations' observations and returns the
  :class:`~.knn.KNNPolicy` over it, with the BYOL loss of every epoch.
- :func:`uses_images`: whether VINN pre-trains on camera images for a demonstration set.

VINN's reference (jyopari/VINN): Euclidean distance on the raw embeddings, ``k = 5`` on the
robot, weights ``softmax(-d)`` (temperature 1). What BYOL sees depends on the scene's state:

- ``obs_mode="pixels"`` (the raw camera images are in the state): ``byol-pytorch`` on the
  images of both cameras with VINN's augmentations (:mod:`.byol_images`); the embedding is the
  ResNet-18 trunk's 512 numbers per camera, concatenated;
- any other state (privileged, ``visual`` features, ``boxes``): the state BYOL of
  :mod:`.byol` on the vector, with Gaussian-noise views.

Example:
    >>> VINNConfig().k, VINNConfig().temperature, VINNConfig().metric
    (5, 1.0, 'euclidean')
"""

from __future__ import annotations

from dataclasses import dataclass, field

from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

from transmask_gym.baselines.byol import BYOLConfig, train_state_byol
from transmask_gym.baselines.byol_images import (
    IMAGE_GROUPS,
    PixelEmbeddingExtractor,
    pixel_images,
    train_image_byol,
)
from transmask_gym.baselines.knn import (
    KNN_METRICS,
    KNNPolicy,
    check_k,
    knn_over_encoder,
    knn_policy,
)
from transmask_gym.data.storage import DemoSet

__all__ = ["VINNConfig", "fit_vinn", "uses_images"]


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
    """Whether ``demos`` hold raw camera images (``obs_mode="pixels"``): VINN's image BYOL."""
    visual = demos.manifest.get("visual") or {}
    return visual.get("mode") == "pixels"


def fit_vinn(demos: DemoSet, config: VINNConfig, seed: int = 0) -> tuple[KNNPolicy, list[float]]:
    """BYOL on ``demos``' observations (images or state), then the kNN policy over them.

    Raises:
        ValueError: If ``config.k`` exceeds the number of transitions (checked before the
            pre-training), or there are fewer transitions than one BYOL batch.
    """
    check_k(config.k, demos.n_transitions)
    observations = demos.observations()
    if not uses_images(demos):
        encoder, curve = train_state_byol(observations, config, seed=seed)
        policy = knn_over_encoder(encoder, demos, config.k, config.temperature, config.metric)
        return policy, curve
    layout = dict(demos.manifest["state_layout"])
    images = pixel_images(observations, layout, IMAGE_GROUPS)
    trunk, curve = train_image_byol(images, config, seed=seed)

    def load(extractor: BaseFeaturesExtractor) -> None:
        if not isinstance(extractor, PixelEmbeddingExtractor):  # pragma: no cover
            raise TypeError(f"Expected a PixelEmbeddingExtractor, got {type(extractor)}.")
        extractor.trunk.load_state_dict(trunk.state_dict())

    kwargs = {"state_layout": layout, "cameras": IMAGE_GROUPS}
    policy = knn_policy(
        demos, PixelEmbeddingExtractor, kwargs, load, config.k, config.temperature, config.metric
    )
    return policy, curve
