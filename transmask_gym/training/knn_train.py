"""The trainers of the methods that act non-parametrically: VINN and CLASS's kNN policy.

- :func:`train_vinn`: BYOL pre-training, then the kNN policy
  (:func:`transmask_gym.baselines.vinn.fit_vinn`).
- :func:`train_class_knn`: CLASS's contrastive pre-training, then the kNN policy
  (:func:`transmask_gym.baselines.class_baseline.fit_class_knn`).

Both are a method's own ``trainer`` in the methods registry: ``train(config, demos, out_dir)``
returns a :class:`~transmask_gym.training.TrainedPolicy` whose policy is a
:class:`~transmask_gym.baselines.knn.KNNPolicy` (saved as ``policy.json`` +
``model.safetensors`` and reloaded by :meth:`TrainedPolicy.load` through its ``policy.json``).
The method's options come from ``config.method_kwargs``; ``config.head``, ``epochs``, ``lr``
and ``batch_size`` (the head's training) do not apply. The training curve holds the
pre-training loss, one row per BYOL epoch (``batches`` 1) or per block of contrastive steps
(``batches``: the steps in it), ``seconds`` being the run's mean time per row.

VINN's image mode acts on image features of its own BYOL-trained trunk (saved in the run
directory, or in a temporary directory without one): ``training.json`` records it as the
``visual`` entry's ``image_weights`` (``"file:<path>"``), so the experiment
cell and ``transmask-gym evaluate`` pin the evaluation scene's encoder to it
(:func:`~transmask_gym.training.evaluate.pin_visual_weights`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import torch

from transmask_gym.baselines.class_baseline import fit_class_knn
from transmask_gym.baselines.knn import KNNFit
from transmask_gym.baselines.vinn import fit_vinn
from transmask_gym.data.storage import DemoSet
from transmask_gym.progress import phase_done
from transmask_gym.training.bc_train import TrainConfig, TrainedPolicy, training_metadata
from transmask_gym.training.methods import get_method

__all__ = ["train_class_knn", "train_vinn"]

_STEPS_PER_ROW = 50


def _train_knn(
    config: TrainConfig,
    demos: DemoSet,
    out_dir: Path | str | None,
    fit: Callable[[DemoSet, Any, int, Path | str | None], KNNFit],
    rows: Callable[[list[float]], list[tuple[float, int]]],
) -> TrainedPolicy:
    start = time.perf_counter()
    if config.torch_threads:
        torch.set_num_threads(config.torch_threads)
    options = get_method(config.method).parse_options(config.method_kwargs)
    fitted = fit(demos, options, int(config.train_seed), out_dir)
    policy, losses = fitted.policy, fitted.curve
    seconds = (time.perf_counter() - start) / max(len(losses), 1)
    curve = [
        {"epoch": i + 1, "loss": loss, "batches": count, "seconds": seconds * count}
        for i, (loss, count) in enumerate(rows(losses))
    ]
    loss_text = f"{curve[-1]['loss']:.4g}" if curve else "n/a"
    phase_done(
        config.progress,
        f"train {config.method}: pre-training final loss {loss_text}, kNN over "
        f"{policy.n_bank} transitions (k={policy.k}), {time.perf_counter() - start:.1f} s",
    )
    metadata = training_metadata(config, demos, curve, start)
    metadata["acts"] = {"k": policy.k, "temperature": policy.temperature, "metric": policy.metric}
    weights = fitted.scene_kwargs.get("image_weights")
    if weights is not None:  # the policy acts on features of its own trunk: evaluation pins it
        metadata["visual"] = {**(metadata.get("visual") or {}), "image_weights": f"file:{weights}"}
    trained = TrainedPolicy(policy=policy, metadata=metadata, curve=curve)
    if out_dir is not None:
        trained.save(out_dir)
    return trained


def _per_epoch(losses: list[float]) -> list[tuple[float, int]]:
    return [(float(loss), 1) for loss in losses]


def _per_block(losses: list[float]) -> list[tuple[float, int]]:
    blocks = [losses[i : i + _STEPS_PER_ROW] for i in range(0, len(losses), _STEPS_PER_ROW)]
    return [(float(np.mean(block)), len(block)) for block in blocks]


def train_vinn(
    config: TrainConfig, demos: DemoSet, out_dir: Path | str | None = None
) -> TrainedPolicy:
    """VINN on ``demos``: BYOL (options: ``config.method_kwargs``), then the kNN policy.

    Raises:
        ValueError: For a ``k`` larger than the demonstration set, and other bad options.
    """
    return _train_knn(config, demos, out_dir, fit_vinn, _per_epoch)


def train_class_knn(
    config: TrainConfig, demos: DemoSet, out_dir: Path | str | None = None
) -> TrainedPolicy:
    """CLASS on ``demos``: the contrastive pre-training, then the kNN policy.

    Raises:
        ValueError: For a ``k`` larger than the demonstration set, and other bad options.
    """
    return _train_knn(config, demos, out_dir, fit_class_knn, _per_block)
