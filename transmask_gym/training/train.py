"""Training of any method with any head: :func:`train_policy` asks the registries who trains.

- :func:`train_policy`: the method's own trainer where it has one, else ``config.head``'s
  trainer (``mlp``: imitation's ``bc.BC`` in :mod:`.bc_train`; ``dp``: the diffusion loop in
  :mod:`.dp_train`) on a demonstration set.
- :func:`takes_epoch_hook`: whether that trainer can call a per-epoch hook.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from transmask_gym.data.storage import DemoSet
from transmask_gym.policies import get_head
from transmask_gym.training.bc_train import EpochHook, TrainConfig, TrainedPolicy
from transmask_gym.training.methods import MethodSpec, get_method

__all__ = ["takes_epoch_hook", "train_policy"]


def takes_epoch_hook(method: MethodSpec, head: str) -> bool:
    """Whether ``method`` with ``head`` trains with a trainer that takes an ``epoch_hook``.

    Those are the trainers the validation search scores: the method's own where it says
    ``validation_search``, else the head's where it says so (the ``mlp`` head's ``train_bc``).
    """
    if not method.validation_search:
        return False
    return method.trainer is not None or get_head(head).validation_search


def train_policy(
    config: TrainConfig,
    demos: DemoSet,
    out_dir: Path | str | None = None,
    epoch_hook: EpochHook | None = None,
) -> TrainedPolicy:
    """Trains ``config.method`` with ``config.head`` on ``demos``.

    Args:
        config: How to train (``head_kwargs`` / ``method_kwargs`` carry the head's and the
            method's own options).
        demos: The demonstrations.
        out_dir: If given, the run directory (``policy.json`` + ``model.safetensors``,
            ``training.json``, the curve and checkpoints), loadable with
            :func:`~transmask_gym.training.load_trained_policy` whatever the head.
        epoch_hook: Called after each epoch (:data:`~transmask_gym.training.bc_train.EpochHook`).
            Only the trainers the validation search can score take it (a head's or a
            method's ``validation_search``); for the others it is refused.

    Raises:
        ValueError: If the method cannot use the demonstrations' state (e.g. it needs image
            features and the scene is privileged).
    """
    method = get_method(config.method)
    method.check_state(str(demos.manifest.get("keywords", {}).get("obs_mode", "privileged")))
    train: Callable[..., TrainedPolicy] = (
        method.train_function() or get_head(config.head).train_function()
    )
    if epoch_hook is None:
        return train(config, demos, out_dir)
    if not takes_epoch_hook(method, config.head):
        raise ValueError(
            f"The {config.method} method with the {config.head} head has no per-epoch hook "
            "(only trainers the validation search scores take one); train without epoch_hook."
        )
    return train(config, demos, out_dir, epoch_hook=epoch_hook)
