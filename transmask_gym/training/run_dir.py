"""Run directories: a trained policy, what it was trained on, its curve; saved and loaded.

- :class:`TrainedPolicy`: a trained policy with its metadata and training curve.
- :func:`load_trained_policy`: the one public loader of a run directory (any head, any
  method, new or legacy files).
- :func:`save_policy_checkpoint`: a policy's checkpoint directory (used for the run's final
  policy and the per-epoch ``checkpoints/epoch_XXXX``).
- :data:`POLICY_FILE`, :data:`LEGACY_POLICY_FILE`, :data:`TRAINING_FILE`, :data:`CURVE_FILE`.

A run directory holds ``model.safetensors`` and ``policy.json`` (the policy's checkpoint, see
:mod:`transmask_gym.policies.checkpoint`), ``training.json`` (config, scene, state layout, demo
manifest summary, versions), ``training_curve.csv`` (one row per epoch: ``epoch, loss,
batches, seconds``) and ``checkpoints/epoch_XXXX/`` (checkpoint directories). Runs written
before this format hold a pickled ``policy.pt`` instead; it is read with
``torch.load(..., weights_only=True)`` and converted (:mod:`transmask_gym.policies.legacy`).
Nothing in a run directory is unpickled into code.
"""

from __future__ import annotations

import csv
import io
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from stable_baselines3.common.policies import BasePolicy

from transmask_gym.atomic import atomic_write_json, atomic_write_text
from transmask_gym.layout import StateLayout
from transmask_gym.policies.checkpoint import (
    POLICY_JSON,
    WEIGHTS_FILE,
    HeadCheckpointMixin,
    load_policy_checkpoint,
)

__all__ = [
    "CURVE_FIELDS",
    "CURVE_FILE",
    "LEGACY_POLICY_FILE",
    "POLICY_FILE",
    "TRAINING_FILE",
    "WEIGHTS_FILE",
    "TrainedPolicy",
    "curve_csv",
    "load_trained_policy",
    "save_policy_checkpoint",
]

POLICY_FILE = POLICY_JSON
"""The file that makes a directory a policy checkpoint (beside :data:`WEIGHTS_FILE`)."""
LEGACY_POLICY_FILE = "policy.pt"
TRAINING_FILE = "training.json"
CURVE_FILE = "training_curve.csv"
CURVE_FIELDS = ["epoch", "loss", "batches", "seconds"]


@dataclass
class TrainedPolicy:
    """A trained policy and what it was trained on.

    Attributes:
        policy: The SB3 policy of the head (``TanhActorCriticPolicy``, ``DiffusionPolicy``).
        metadata: ``training.json``: ``config``, ``scene``, ``keywords``, ``state_layout``,
            ``demos`` (manifest summary), ``final_loss``, ``train_time_s``, ``versions``.
        curve: One dict per epoch (``epoch``, ``loss``, ``batches``, ``seconds``).
    """

    policy: BasePolicy
    metadata: dict[str, Any]
    curve: list[dict[str, float]] = field(default_factory=list)

    @property
    def layout(self) -> StateLayout:
        """The state layout of the scene the policy was trained on."""
        return StateLayout.from_dict(self.metadata["state_layout"])

    @property
    def method(self) -> str:
        """The method name."""
        return str(self.metadata["config"]["method"])

    def save(self, directory: Path | str) -> Path:
        """Writes the policy's checkpoint, ``training.json`` and the curve (each atomically)."""
        directory = Path(directory)
        save_policy_checkpoint(self.policy, directory)
        atomic_write_json(directory / TRAINING_FILE, self.metadata)
        atomic_write_text(directory / CURVE_FILE, curve_csv(self.curve))
        return directory

    @classmethod
    def load(cls, directory: Path | str) -> TrainedPolicy:
        """:func:`load_trained_policy` (kept for existing callers)."""
        return load_trained_policy(directory)


def load_trained_policy(run_dir: Path | str) -> TrainedPolicy:
    """The trained policy of a run directory that ``transmask-gym train --out DIR`` wrote.

    Reads ``policy.json`` + ``model.safetensors`` (or a legacy ``policy.pt``, converted),
    ``training.json`` and, where there is one, the curve. The policy is on the CPU.

    Raises:
        FileNotFoundError: If the directory lacks the policy or ``training.json``.
        ValueError: For a corrupt or crafted file, an unregistered class or unexpected keys;
            the message names the file.
    """
    directory = Path(run_dir)
    legacy = directory / LEGACY_POLICY_FILE
    missing = [
        name
        for name, present in (
            (
                f"{POLICY_FILE} (or a legacy {LEGACY_POLICY_FILE})",
                (directory / POLICY_FILE).is_file() or legacy.is_file(),
            ),
            (TRAINING_FILE, (directory / TRAINING_FILE).is_file()),
        )
        if not present
    ]
    if missing:
        raise FileNotFoundError(
            f"{directory} is not a trained-policy directory: {' and '.join(missing)} "
            f"{'is' if len(missing) == 1 else 'are'} missing. "
            "Pass the directory that `transmask-gym train --out DIR` wrote."
        )
    try:
        metadata = json.loads((directory / TRAINING_FILE).read_text())
    except (UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ValueError(f"{directory / TRAINING_FILE} is not a JSON file: {error}.") from error
    source = directory if (directory / POLICY_FILE).is_file() else legacy
    policy = load_policy_checkpoint(source, device="cpu")
    curve: list[dict[str, float]] = []
    if (directory / CURVE_FILE).is_file():
        rows = csv.DictReader(io.StringIO((directory / CURVE_FILE).read_text()))
        curve = [{key: float(value) for key, value in row.items()} for row in rows]
    return TrainedPolicy(policy=policy, metadata=metadata, curve=curve)


def save_policy_checkpoint(policy: BasePolicy, directory: Path) -> None:
    """Writes ``policy``'s checkpoint (``model.safetensors`` + ``policy.json``) to ``directory``.

    Raises:
        TypeError: If the policy cannot save itself as a checkpoint directory.
    """
    if not isinstance(policy, HeadCheckpointMixin):
        raise TypeError(
            f"A {type(policy).__name__} cannot be saved as a run's policy: its class needs "
            "HeadCheckpointMixin (the heads' policies have it)."
        )
    policy.save(directory)


def curve_csv(curve: list[dict[str, float]]) -> str:
    """The training curve as CSV text (:data:`CURVE_FIELDS` columns)."""
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=CURVE_FIELDS)
    writer.writeheader()
    writer.writerows(curve)
    return buffer.getvalue()
