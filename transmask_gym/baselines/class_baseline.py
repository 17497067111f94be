"""CLASS (Lee et al. 2025): a contrastive encoder from DTW-similar action chunks, and its policies.

- :class:`CLASSConfig`: the contrastive pre-training (:class:`~.supcon.ContrastiveConfig`
  fields) plus the kNN policy's ``k``, ``temperature`` and ``metric``.
- :func:`fit_class_encoder`: the pair weights of the demonstrations' future action chunks, and
  the encoder pre-trained on them (with the loss of every step).
- :func:`fit_class_knn`: that encoder and the :class:`~.knn.KNNPolicy` over it.
- :func:`pretrain_class_extractor`: the methods registry's ``pretrain`` hook of the parametric
  variant: pre-trains a :class:`~.encoders.PretrainedEncoderExtractor` in place, before a head
  (the MLP) trains on the frozen encoder.

CLASS's reference (sean1295/CLASS): kNN over the top 64 neighbours by cosine distance with
weights ``softmax(-d / 0.01..0.02)``; it averages 16-step action chunks, this policy averages
the neighbours' next action (stateless, one step at a time).

Example:
    >>> CLASSConfig().k, CLASSConfig().metric, CLASSConfig().temperature
    (64, 'cosine', 0.02)
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from transmask_gym.baselines.encoders import MLPEncoder, PretrainedEncoderExtractor
from transmask_gym.baselines.knn import KNN_METRICS, KNNFit, check_k, knn_over_encoder
from transmask_gym.baselines.supcon import ContrastiveConfig, train_class_encoder
from transmask_gym.data.storage import DemoSet

__all__ = ["CLASSConfig", "fit_class_encoder", "fit_class_knn", "pretrain_class_extractor"]


@dataclass
class CLASSConfig(ContrastiveConfig):
    """CLASS's options.

    Attributes:
        k: Neighbours averaged by the kNN policy (CLASS: 64).
        temperature: Softmax temperature of the kNN weights (CLASS: 0.01 to 0.02).
        metric: ``cosine`` (CLASS) or ``euclidean``.
    """

    k: int = field(default=64, metadata={"help": "kNN neighbours averaged (CLASS: 64)."})
    temperature: float = field(default=0.02, metadata={"help": "kNN softmax temperature."})
    metric: str = field(default="cosine", metadata={"help": "kNN distance: cosine, euclidean."})

    def __post_init__(self) -> None:
        super().__post_init__()
        if isinstance(self.k, bool) or int(self.k) < 1:
            raise ValueError(f"CLASS's k must be a positive int, got {self.k!r}.")
        if not self.temperature > 0:
            raise ValueError(f"CLASS's kNN temperature must be positive, got {self.temperature!r}.")
        if self.metric not in KNN_METRICS:
            raise ValueError(f"Unknown kNN metric {self.metric!r}; choose one of {KNN_METRICS}.")


def fit_class_encoder(
    demos: DemoSet, config: ContrastiveConfig, seed: int = 0
) -> tuple[MLPEncoder, list[float]]:
    """CLASS's contrastive pre-training on ``demos`` (DTW over every transition's chunk)."""
    actions = [t.acts for t in demos.trajectories]
    return train_class_encoder(demos.observations(), actions, config, seed=seed)


def fit_class_knn(
    demos: DemoSet, config: CLASSConfig, seed: int = 0, weights_dir: Path | str | None = None
) -> KNNFit:
    """The pre-trained encoder and the kNN policy over every transition of ``demos``.

    ``weights_dir`` is unused (the encoder's weights travel inside the policy).

    Raises:
        ValueError: If ``config.k`` exceeds the number of transitions (checked first).
    """
    check_k(config.k, demos.n_transitions)
    encoder, curve = fit_class_encoder(demos, config, seed)
    policy = knn_over_encoder(encoder, demos, config.k, config.temperature, config.metric)
    return KNNFit(policy, curve)


def pretrain_class_extractor(extractor: Any, demos: DemoSet, config: Any) -> None:
    """Pre-trains ``extractor``'s encoder with CLASS's loss (the registry's ``pretrain`` hook).

    Args:
        extractor: A :class:`~.encoders.PretrainedEncoderExtractor`; its ``pretraining``
            keywords are :class:`~.supcon.ContrastiveConfig` fields.
        demos: The demonstrations.
        config: The ``TrainConfig`` (its ``train_seed`` seeds the pre-training).
    """
    if not isinstance(extractor, PretrainedEncoderExtractor):
        raise TypeError(
            f"CLASS pre-trains a PretrainedEncoderExtractor, got {type(extractor).__name__}."
        )
    options = ContrastiveConfig(**extractor.pretraining)
    encoder, _ = fit_class_encoder(demos, options, seed=int(getattr(config, "train_seed", 0)))
    extractor.load_encoder(encoder)
