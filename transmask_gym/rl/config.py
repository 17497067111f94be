"""What an RL run does: the :class:`RLConfig` dataclass (the ``transmask-gym rl`` options).

- :class:`RLConfig`: algorithm, representation, budget, evaluation cadence, warm start.
- :data:`EXTRACTORS`: the representations in front of the head (``flatten`` and the TransMask
  methods of :data:`~transmask_gym.training.METHODS`).
- :data:`MASK_MODES`: ``fresh``, ``frozen``, ``finetune``.

Example:
    >>> RLConfig(algorithm="ppo", total_steps=1000).extractor
    'transmask-softmax'
    >>> RLConfig(mask="frozen")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: mask='frozen' loads a BC mask: pass warm_start=<BC run directory> ...
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any

from transmask_gym.rl.algorithms import ALGORITHMS, get_algorithm
from transmask_gym.training.methods import METHODS, get_method

__all__ = ["EXTRACTORS", "MASK_MODES", "RLConfig"]

EXTRACTORS: tuple[str, ...] = ("flatten", *(name for name in METHODS if METHODS[name].masked))
MASK_MODES = ("fresh", "frozen", "finetune")


@dataclass
class RLConfig:
    """How to train with RL.

    Attributes:
        algorithm: SB3 algorithm: ``ppo``, ``sac`` or ``td3``.
        extractor: ``flatten`` (standardised state straight to the head) or a TransMask method.
        total_steps: Environment steps (over all training environments).
        train_envs: Training environments in one ``DummyVecEnv``.
        max_episode_steps: Time limit of training and evaluation episodes.
        rl_seed: Seed of the weights, the exploration and the training episodes.
        net_arch: Hidden widths of the actor and critic MLPs.
        lr: Adam learning rate.
        batch_size: Minibatch size.
        learning_starts: Off-policy: random steps before the first update.
        algo_kwargs: Extra keywords of the SB3 algorithm (JSON), e.g. ``{"gamma": 0.98}``.
        randomize: Scene keywords for the training environments only (JSON), e.g. domain
            randomisation ``{"distractor_range": [0, 4], "table": ["wood", "granite"]}``.
        standardize_steps: Random-action steps whose state statistics standardise the extractor
            input (fixed afterwards, so target networks see the same input); a warm start uses
            the BC run's statistics instead.
        eval_every: Evaluate on the splits every this many environment steps (0: start and end).
        checkpoint_every: Save the model every this many environment steps (0: final only).
        tensorboard: Log SB3's metrics and the success rates to TensorBoard.
        warm_start: A BC run directory (``transmask-gym train --out``) to take the mask from.
        mask: ``fresh`` (a new mask), ``frozen`` (the BC mask, never changed) or ``finetune``.
        warm_policy: Also copy the BC policy's actor MLP into the RL actor.
        torch_threads: ``torch.set_num_threads`` (1 is fastest for these small networks).
    """

    algorithm: str = field(
        default="sac", metadata={"help": f"SB3 algorithm: one of {', '.join(sorted(ALGORITHMS))}."}
    )
    # A fresh mask for RL starts as the paper's softmax (dense: every element reaches the head),
    # the default mask without the image penalty (SB3's algorithms do not add it). A sparsemax
    # mask with unit-L2 rows starts on a random sparse support, which SAC on
    # reach with distractors did not learn from (8000 steps, seed 0: sparsemax-l2 0.20,
    # sparsemax 0.07 ID success, softmax above the test's 0.3). A warm start keeps BC's mask.
    extractor: str = field(
        default="transmask-softmax",
        metadata={"help": f"Representation: one of {', '.join(EXTRACTORS)}."},
    )
    total_steps: int = field(default=20_000, metadata={"help": "Environment steps in total."})
    train_envs: int = field(default=1, metadata={"help": "Training environments (DummyVecEnv)."})
    max_episode_steps: int = field(
        default=150, metadata={"help": "Time limit of training and evaluation episodes."}
    )
    rl_seed: int = field(default=0, metadata={"help": "Seed of weights, exploration, episodes."})
    net_arch: tuple[int, ...] = field(
        default=(256, 256), metadata={"help": "Hidden widths of actor and critic."}
    )
    lr: float = field(default=3e-4, metadata={"help": "Adam learning rate."})
    batch_size: int = field(default=256, metadata={"help": "Minibatch size."})
    learning_starts: int = field(
        default=1000, metadata={"help": "Off-policy: random steps before the first update."}
    )
    algo_kwargs: dict[str, Any] = field(
        default_factory=dict, metadata={"help": "Extra SB3 algorithm keywords (JSON)."}
    )
    randomize: dict[str, Any] = field(
        default_factory=dict,
        metadata={"help": "Training-only scene keywords (JSON), e.g. domain randomisation."},
    )
    standardize_steps: int = field(
        default=2000, metadata={"help": "Random steps whose statistics standardise the state."}
    )
    eval_every: int = field(
        default=5000, metadata={"help": "Evaluate every this many env steps (0: start and end)."}
    )
    checkpoint_every: int = field(
        default=0, metadata={"help": "Checkpoint every this many env steps (0: final only)."}
    )
    tensorboard: bool = field(default=False, metadata={"help": "Log to TensorBoard."})
    warm_start: str | None = field(
        default=None, metadata={"help": "BC run directory to take the mask from."}
    )
    mask: str = field(
        default="fresh", metadata={"help": "fresh, frozen (BC mask kept) or finetune."}
    )
    warm_policy: bool = field(
        default=False, metadata={"help": "Also copy the BC actor MLP (needs warm_start)."}
    )
    torch_threads: int = field(default=1, metadata={"help": "torch threads (0: torch default)."})

    def __post_init__(self) -> None:
        get_algorithm(self.algorithm)
        if self.extractor not in EXTRACTORS:
            raise ValueError(f"Unknown extractor {self.extractor!r}; choose one of {EXTRACTORS}.")
        if self.extractor != "flatten":
            get_method(self.extractor)
        for name in ("total_steps", "train_envs", "max_episode_steps", "batch_size"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)!r}.")
        for name in ("learning_starts", "standardize_steps", "eval_every", "checkpoint_every"):
            if int(getattr(self, name)) < 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)!r}.")
        if not self.lr > 0:
            raise ValueError(f"lr must be positive, got {self.lr!r}.")
        if self.mask not in MASK_MODES:
            raise ValueError(f"Unknown mask mode {self.mask!r}; choose one of {MASK_MODES}.")
        if self.mask != "fresh" and self.warm_start is None:
            raise ValueError(
                f"mask={self.mask!r} loads a BC mask: pass warm_start=<BC run directory> "
                "(transmask-gym train --out DIR)."
            )
        if self.warm_policy and self.warm_start is None:
            raise ValueError("warm_policy=True needs warm_start=<BC run directory>.")
        if self.warm_start is not None and self.mask == "fresh" and not self.warm_policy:
            raise ValueError(
                "warm_start is given but mask='fresh' and warm_policy=False take nothing from it; "
                "choose mask='frozen' or 'finetune', or warm_policy=True."
            )
        for name in ("algo_kwargs", "randomize"):
            value = getattr(self, name)
            if isinstance(value, str):
                value = json.loads(value)
            if not isinstance(value, dict):
                raise ValueError(f"{name} must be a JSON object, got {value!r}.")
            setattr(self, name, dict(value))
        self.net_arch = tuple(int(width) for width in self.net_arch)
