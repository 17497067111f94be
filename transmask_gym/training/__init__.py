"""Training and evaluation: BC through imitation, success rates, the experiment cell.

- :data:`METHODS`, :class:`MethodSpec`, :func:`get_method` (:mod:`.methods`).
- :data:`HEADS`, :class:`TanhActorCriticPolicy`, :func:`build_policy` (:mod:`.policy`).
- :class:`TrainConfig`, :func:`train_bc` (:mod:`.bc_train`).
- :class:`TrainedPolicy`, :func:`load_trained_policy`: run directories (:mod:`.run_dir`).
- :func:`train_policy`: any head's trainer, from the heads registry (:mod:`.train`).
- :class:`EvalConfig`, :func:`evaluate_policy_success`, :func:`evaluate_splits`,
  :func:`check_policy_fits_scene`
  (:mod:`.evaluate`).
- :func:`mask_summary`, :func:`write_mask_heatmap` (:mod:`.readout`).
- :class:`ExperimentConfig`, :func:`run_experiment` (:mod:`.experiment`).
"""

from transmask_gym.training.bc_train import TrainConfig, train_bc
from transmask_gym.training.evaluate import (
    EvalConfig,
    check_policy_fits_scene,
    evaluate_policy_success,
    evaluate_splits,
)
from transmask_gym.training.experiment import RESULT_FILE, ExperimentConfig, run_experiment
from transmask_gym.training.methods import METHODS, MethodSpec, get_method
from transmask_gym.training.policy import HEADS, TanhActorCriticPolicy, build_policy
from transmask_gym.training.readout import mask_summary, write_mask_heatmap
from transmask_gym.training.run_dir import TrainedPolicy, load_trained_policy
from transmask_gym.training.train import train_policy

__all__ = [
    "HEADS",
    "METHODS",
    "RESULT_FILE",
    "EvalConfig",
    "ExperimentConfig",
    "MethodSpec",
    "TanhActorCriticPolicy",
    "TrainConfig",
    "TrainedPolicy",
    "build_policy",
    "check_policy_fits_scene",
    "evaluate_policy_success",
    "evaluate_splits",
    "get_method",
    "load_trained_policy",
    "mask_summary",
    "run_experiment",
    "train_bc",
    "train_policy",
    "write_mask_heatmap",
]
