"""Training of any method with any head: :func:`train_policy` asks the registries who trains.

- :func:`train_policy`: the method's own trainer where it has one, else ``config.head``'s
  trainer (``mlp``: imitation's ``bc.BC`` in :mod:`.bc_train`; ``dp``: the diffusion loop in
  :mod:`.dp_train`) on a demonstration set.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from transmask_gym.data.storage import DemoSet
from transmask_gym.policies import get_head
from transmask_gym.training.bc_train import TrainConfig, TrainedPolicy
from transmask_gym.training.methods import get_method

__all__ = ["train_policy"]


def train_policy(
    config: TrainConfig, demos: DemoSet, out_dir: Path | str | None = None
) -> TrainedPolicy:
    """Trains ``config.method`` with ``config.head`` on ``demos``.

    Args:
        config: How to train (``head_kwargs`` / ``method_kwargs`` carry the head's and the
            method's own options).
        demos: The demonstrations.
        out_dir: If given, the run directory (``policy.pt``, ``training.json``, the curve and
            checkpoints), loadable with :meth:`TrainedPolicy.load` whatever the head.

    Raises:
        ValueError: If the method cannot use the demonstrations' state (e.g. it needs image
            features and the scene is privileged).
    """
    method = get_method(config.method)
    method.check_state(str(demos.manifest.get("keywords", {}).get("obs_mode", "privileged")))
    train: Callable[..., TrainedPolicy] = (
        method.train_function() or get_head(config.head).train_function()
    )
    return train(config, demos, out_dir)
