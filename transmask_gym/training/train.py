"""Training of any head: :func:`train_policy` asks the heads registry for the head's trainer.

- :func:`train_policy`: ``config.head``'s trainer (``mlp``: imitation's ``bc.BC`` in
  :mod:`.bc_train`; ``dp``: the diffusion loop in :mod:`.dp_train`) on a demonstration set.
"""

from __future__ import annotations

from pathlib import Path

from transmask_gym.data.storage import DemoSet
from transmask_gym.policies import get_head
from transmask_gym.training.bc_train import TrainConfig, TrainedPolicy

__all__ = ["train_policy"]


def train_policy(
    config: TrainConfig, demos: DemoSet, out_dir: Path | str | None = None
) -> TrainedPolicy:
    """Trains ``config.method`` with ``config.head`` on ``demos``.

    Args:
        config: How to train (``head_kwargs`` carries the head's own options).
        demos: The demonstrations.
        out_dir: If given, the run directory (``policy.pt``, ``training.json``, the curve and
            checkpoints), loadable with :meth:`TrainedPolicy.load` whatever the head.
    """
    trained: TrainedPolicy = get_head(config.head).train_function()(config, demos, out_dir)
    return trained
