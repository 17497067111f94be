"""Reinforcement learning on the scenes with TransMask: SB3 algorithms, warm start, mask wrapper.

- :data:`ALGORITHMS`, :class:`AlgorithmSpec`, :func:`get_algorithm`, :func:`check_action_space`,
  :func:`policy_extractors`, :func:`acting_extractor` (:mod:`.algorithms`).
- :class:`RLConfig`, :data:`EXTRACTORS`, :data:`MASK_MODES` (:mod:`.config`).
- :class:`RLRun`, :func:`train_rl` (:mod:`.train`).
- :func:`apply_warm_start`, :func:`load_bc_run` (:mod:`.warmstart`).
- :class:`MaskObservation`, :class:`MaskSource`, :func:`load_mask_source`
  (:mod:`.mask_observation`).
- :func:`plot_learning_curve`, :func:`plot_learning_curves` (:mod:`.curves`).
"""

from transmask_gym.rl.algorithms import (
    ALGORITHMS,
    AlgorithmSpec,
    acting_extractor,
    check_action_space,
    get_algorithm,
    policy_extractors,
)
from transmask_gym.rl.config import EXTRACTORS, MASK_MODES, RLConfig
from transmask_gym.rl.curves import plot_learning_curve, plot_learning_curves
from transmask_gym.rl.mask_observation import MaskObservation, MaskSource, load_mask_source
from transmask_gym.rl.train import RLRun, train_rl
from transmask_gym.rl.warmstart import apply_warm_start, load_bc_run

__all__ = [
    "ALGORITHMS",
    "EXTRACTORS",
    "MASK_MODES",
    "AlgorithmSpec",
    "MaskObservation",
    "MaskSource",
    "RLConfig",
    "RLRun",
    "acting_extractor",
    "apply_warm_start",
    "check_action_space",
    "get_algorithm",
    "load_bc_run",
    "load_mask_source",
    "plot_learning_curve",
    "plot_learning_curves",
    "policy_extractors",
    "train_rl",
]
