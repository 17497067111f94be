"""A non-parametric policy: the actions of the k nearest demonstration embeddings, averaged.

- :class:`KNNPolicy`: an SB3 ``BasePolicy`` (``predict`` / ``save`` / ``load``, takes SB3's
  ``episode_start``) over a features extractor (the method's pre-trained encoder) and a bank of
  demonstration embeddings with their actions.
- :data:`KNN_METRICS`: ``euclidean`` (VINN) and ``cosine`` (CLASS).
- :class:`KNNFit`: a fitted kNN method (policy, pre-training loss, evaluation scene keywords).
- :func:`check_k`: the clear error for a ``k`` larger than the demonstration set.
- :func:`knn_policy`: the policy over a pre-trained extractor whose bank is a demonstration set
  (every transition's observation and action); :func:`knn_over_encoder` for an
  :class:`~.encoders.MLPEncoder`.

Acting (VINN, Pari et al. 2021; CLASS's kNN policy): embed the observation ``e = f(s)``, take the
``k`` bank entries of smallest distance ``d_i`` to ``e``, weigh them
``w = softmax(-d / temperature)`` and return ``sum_i w_i a_i``. With ``k = 1`` on a demonstration
observation it returns that demonstration's action exactly. The policy is stateless: it
ignores ``episode_start`` (accepted for the evaluator's sake).

Example:
    >>> import gymnasium, numpy as np
    >>> from transmask_gym.baselines.encoders import EncoderExtractor, encoder_config
    >>> obs = np.eye(3, dtype=np.float32)
    >>> config = encoder_config(obs, hidden=(4,), embed_dim=2)
    >>> box = gymnasium.spaces.Box(-np.inf, np.inf, (3,), np.float32)
    >>> policy = KNNPolicy(box, gymnasium.spaces.Box(-1, 1, (1,)), EncoderExtractor,
    ...                    {"encoder": config}, n_bank=3, k=1)
    >>> policy.set_bank(obs, np.array([[-0.5], [0.0], [0.5]], np.float32))
    >>> policy.predict(obs[2])[0]
    array([0.5], dtype=float32)
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

from transmask_gym.baselines.encoders import EncoderExtractor, MLPEncoder
from transmask_gym.data.storage import DemoSet
from transmask_gym.policies.checkpoint import HeadCheckpointMixin

__all__ = ["KNN_METRICS", "KNNFit", "KNNPolicy", "check_k", "knn_over_encoder", "knn_policy"]

KNN_METRICS = ("euclidean", "cosine")


def check_k(k: int, n_bank: int) -> None:
    """Raises ``ValueError`` unless ``1 <= k <= n_bank``.

    Raises:
        ValueError: With the sizes, and what to change.
    """
    if isinstance(k, bool) or int(k) < 1:
        raise ValueError(f"The kNN policy's k must be a positive int, got {k!r}.")
    if int(k) > int(n_bank):
        raise ValueError(
            f"k={k} neighbours is larger than the demonstration set ({n_bank} transitions); "
            "lower k or collect more demonstrations."
        )


class KNNPolicy(HeadCheckpointMixin, BasePolicy):
    """Weighted k-nearest-neighbour actions over demonstration embeddings.

    Args:
        observation_space: The scene's flat ``Box``.
        action_space: The scene's ``Box`` action space.
        features_extractor_class: The embedding (e.g. a pre-trained
            :class:`~transmask_gym.baselines.encoders.EncoderExtractor`).
        features_extractor_kwargs: Its keywords (plain data).
        n_bank: Number of demonstration entries (the bank's buffers are this long).
        k: Neighbours averaged, ``1 <= k <= n_bank``.
        temperature: Softmax temperature of the weights ``softmax(-d / temperature)``.
        metric: ``"euclidean"`` or ``"cosine"`` (``1 - cos``).
        **kwargs: Other ``BasePolicy`` keywords.

    Raises:
        ValueError: For ``k`` out of range, a non-positive temperature or an unknown metric.
    """

    head_name = "knn"
    bank_embeddings: torch.Tensor
    bank_actions: torch.Tensor

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        features_extractor_class: type[BaseFeaturesExtractor],
        features_extractor_kwargs: dict[str, Any] | None = None,
        *,
        n_bank: int,
        k: int = 5,
        temperature: float = 1.0,
        metric: str = "euclidean",
        **kwargs: Any,
    ) -> None:
        check_k(k, n_bank)
        if not float(temperature) > 0:
            raise ValueError(f"The kNN temperature must be positive, got {temperature!r}.")
        if metric not in KNN_METRICS:
            raise ValueError(f"Unknown kNN metric {metric!r}; choose one of {list(KNN_METRICS)}.")
        if not isinstance(action_space, spaces.Box):
            raise TypeError(f"KNNPolicy needs a Box action space, got {action_space}.")
        super().__init__(
            observation_space,
            action_space,
            features_extractor_class=features_extractor_class,
            features_extractor_kwargs=features_extractor_kwargs,
            **kwargs,
        )
        self.features_extractor = self.make_features_extractor()
        self.n_bank, self.k = int(n_bank), int(k)
        self.temperature, self.metric = float(temperature), metric
        dim = int(self.features_extractor.features_dim)
        self.register_buffer("bank_embeddings", torch.zeros(self.n_bank, dim))
        self.register_buffer(
            "bank_actions", torch.zeros(self.n_bank, int(np.prod(action_space.shape)))
        )

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(
            features_extractor_class=self.features_extractor_class,
            features_extractor_kwargs=self.features_extractor_kwargs,
            n_bank=self.n_bank,
            k=self.k,
            temperature=self.temperature,
            metric=self.metric,
        )
        return data

    @torch.no_grad()
    def set_bank(self, observations: np.ndarray, actions: np.ndarray) -> None:
        """Embeds the demonstrations' ``(n_bank, n)`` observations; stores them with their actions.

        Raises:
            ValueError: If the arrays do not hold ``n_bank`` rows of the right sizes.
        """
        obs = torch.as_tensor(np.asarray(observations, dtype=np.float32))
        acts = torch.as_tensor(np.asarray(actions, dtype=np.float32))
        if len(obs) != self.n_bank or len(acts) != self.n_bank:
            raise ValueError(
                f"The bank holds {self.n_bank} entries, got {len(obs)} observations and "
                f"{len(acts)} actions."
            )
        if acts.shape[1:] != self.bank_actions.shape[1:]:
            raise ValueError(
                f"Actions of shape {tuple(acts.shape[1:])} do not fit the action space "
                f"{tuple(self.bank_actions.shape[1:])}."
            )
        self.set_training_mode(False)
        embeddings = torch.cat(
            [
                self.extract_features(obs[i : i + 4096], self.features_extractor)
                for i in range(0, len(obs), 4096)
            ]
        )
        self.bank_embeddings.copy_(embeddings)
        self.bank_actions.copy_(acts)

    def distances(self, embeddings: torch.Tensor) -> torch.Tensor:
        """``(batch, n_bank)`` distances of ``embeddings`` to every bank entry."""
        if self.metric == "cosine":
            unit = torch.nn.functional.normalize(embeddings, dim=-1)
            bank = torch.nn.functional.normalize(self.bank_embeddings, dim=-1)
            return 1.0 - unit @ bank.T
        return torch.cdist(
            embeddings, self.bank_embeddings, compute_mode="donot_use_mm_for_euclid_dist"
        )

    def forward(self, obs: torch.Tensor, deterministic: bool = True) -> torch.Tensor:
        """The weighted average of the ``k`` nearest entries' actions, ``(batch, m)``."""
        embeddings = self.extract_features(obs, self.features_extractor)
        nearest, index = torch.topk(self.distances(embeddings), self.k, dim=1, largest=False)
        weights = torch.softmax(-nearest / self.temperature, dim=1)
        return (weights.unsqueeze(-1) * self.bank_actions[index]).sum(dim=1)

    def _predict(self, observation: Any, deterministic: bool = False) -> torch.Tensor:
        return self(observation, deterministic)


@dataclass
class KNNFit:
    """A fitted kNN method.

    Attributes:
        policy: The kNN policy.
        curve: The pre-training loss (per BYOL epoch, or per contrastive step).
        scene_kwargs: Scene keywords the policy needs at evaluation (VINN's image mode:
            ``image_weights``), ``{}`` otherwise.
    """

    policy: KNNPolicy
    curve: list[float]
    scene_kwargs: dict[str, Any] = field(default_factory=dict)


def knn_policy(
    demos: DemoSet,
    extractor_class: type[BaseFeaturesExtractor],
    extractor_kwargs: dict[str, Any],
    load_weights: Callable[[BaseFeaturesExtractor], None],
    k: int,
    temperature: float = 1.0,
    metric: str = "euclidean",
    observations: np.ndarray | None = None,
) -> KNNPolicy:
    """A :class:`KNNPolicy` whose bank is every transition of ``demos``.

    Args:
        demos: The demonstrations (observations and actions of the bank, spaces).
        extractor_class: The embedding.
        extractor_kwargs: Its keywords (plain data).
        load_weights: Copies the pre-trained weights into the policy's new extractor.
        k: Neighbours averaged.
        temperature: Softmax temperature.
        metric: ``euclidean`` or ``cosine``.
        observations: The bank's observations, one per transition (default: the demos'
            own; VINN's image mode passes them with the re-encoded image features).

    Raises:
        ValueError: For ``k`` larger than the number of transitions, and the like.
    """
    observation_space, action_space = demos.spaces()
    check_k(k, demos.n_transitions)
    policy = KNNPolicy(
        observation_space,
        action_space,
        extractor_class,
        extractor_kwargs,
        n_bank=demos.n_transitions,
        k=k,
        temperature=temperature,
        metric=metric,
    )
    load_weights(policy.features_extractor)
    actions = np.concatenate([np.asarray(t.acts, np.float32) for t in demos.trajectories])
    policy.set_bank(demos.observations() if observations is None else observations, actions)
    return policy


def knn_over_encoder(
    encoder: MLPEncoder,
    demos: DemoSet,
    k: int,
    temperature: float = 1.0,
    metric: str = "euclidean",
) -> KNNPolicy:
    """:func:`knn_policy` over a pre-trained ``encoder`` (frozen, in an ``EncoderExtractor``)."""

    def load(extractor: BaseFeaturesExtractor) -> None:
        if not isinstance(extractor, EncoderExtractor):  # pragma: no cover - built by knn_policy
            raise TypeError(f"Expected an EncoderExtractor, got {type(extractor).__name__}.")
        extractor.load_encoder(encoder)

    kwargs = {"encoder": encoder.config(), "frozen": True}
    return knn_policy(demos, EncoderExtractor, kwargs, load, k, temperature, metric)
