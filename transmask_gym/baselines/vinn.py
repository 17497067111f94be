"""VINN (Pari et al. 2021): a BYOL-pre-trained encoder and a kNN policy over the demonstrations.

- :class:`VINNConfig`: the BYOL pre-training (:class:`~.byol.BYOLConfig` fields) plus the kNN
  policy's ``k``, ``temperature`` and ``metric``.
- :func:`fit_vinn`: pre-trains the encoder on the demonstrations' observations and returns the
  :class:`~.knn.KNNPolicy` over it, with the BYOL loss of every epoch.

VINN's reference (jyopari/VINN): Euclidean distance on the raw embeddings, ``k = 5`` on the
robot, weights ``softmax(-d)`` (temperature 1). Here the observation is the scene's state
vector (privileged, or the visual state's features), augmented with Gaussian noise; VINN
itself pre-trains on images (see :mod:`.byol_images`).

Example:
    >>> VINNConfig().k, VINNConfig().temperature, VINNConfig().metric
    (5, 1.0, 'euclidean')
"""

from __future__ import annotations

from dataclasses import dataclass, field

from transmask_gym.baselines.byol import BYOLConfig, train_state_byol
from transmask_gym.baselines.knn import KNN_METRICS, KNNPolicy, check_k, knn_over_encoder
from transmask_gym.data.storage import DemoSet

__all__ = ["VINNConfig", "fit_vinn"]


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


def fit_vinn(demos: DemoSet, config: VINNConfig, seed: int = 0) -> tuple[KNNPolicy, list[float]]:
    """BYOL on ``demos``' observations, then the kNN policy over every transition.

    Raises:
        ValueError: If ``config.k`` exceeds the number of transitions (checked before the
            pre-training), or there are fewer transitions than one BYOL batch.
    """
    check_k(config.k, demos.n_transitions)
    encoder, curve = train_state_byol(demos.observations(), config, seed=seed)
    policy = knn_over_encoder(encoder, demos, config.k, config.temperature, config.metric)
    return policy, curve
