"""Demonstration mini-batches held as tensors, for imitation's ``bc.BC``.

- :class:`TensorBatches`: shuffled, fixed-size batches of ``obs`` / ``acts`` sliced from two
  tensors, in exactly the order imitation's own loader draws them.

Why: given :class:`imitation.data.types.Transitions`, ``bc.BC`` builds a torch ``DataLoader``
that indexes the transitions one at a time and collates every batch from numpy (a dataclass
``__getitem__`` and a ``np.stack`` per sample): on these small policies that costs as much as the
optimiser step itself. :class:`TensorBatches` keeps the data as two tensors on the training
device and slices each batch with one index. It draws its permutation from torch's global
generator exactly as ``DataLoader(shuffle=True, drop_last=True)`` does (one draw for the
loader iterator's base seed, one for the sampler's seed, then ``randperm``), so a run trained
with it is bit-identical to one trained through imitation's loader with the same seed.

Example:
    >>> import numpy as np, torch
    >>> _ = torch.manual_seed(0)
    >>> batches = TensorBatches(np.arange(10.0).reshape(5, 2), np.zeros((5, 1)), batch_size=2)
    >>> [tuple(batch["obs"].shape) for batch in batches]
    [(2, 2), (2, 2)]
    >>> len(batches)
    2
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import torch
from imitation.data.types import TransitionMapping

__all__ = ["TensorBatches"]


class TensorBatches:
    """Each iteration is one epoch: shuffled batches, the last incomplete batch dropped.

    Args:
        obs: Observations, shape ``(transitions, ...)``.
        acts: Actions (already in the policy's scale), shape ``(transitions, ...)``.
        batch_size: Transitions per batch.
        device: Torch device the tensors live on.

    Raises:
        ValueError: If the two arrays differ in length or hold fewer transitions than a batch.
    """

    def __init__(
        self,
        obs: np.ndarray,
        acts: np.ndarray,
        batch_size: int,
        device: str | torch.device = "cpu",
    ) -> None:
        if len(obs) != len(acts):
            raise ValueError(f"obs has {len(obs)} rows but acts has {len(acts)}.")
        if batch_size < 1 or len(obs) < batch_size:
            raise ValueError(
                f"batch_size={batch_size} needs 1 <= batch_size <= {len(obs)} transitions."
            )
        self.obs = torch.tensor(np.asarray(obs), device=device)
        self.acts = torch.tensor(np.asarray(acts), device=device)
        self.batch_size = int(batch_size)

    def __len__(self) -> int:
        """Batches per epoch."""
        return len(self.obs) // self.batch_size

    def __iter__(self) -> Iterator[TransitionMapping]:
        # DataLoader's iterator draws its workers' base seed, then RandomSampler its own seed.
        torch.empty((), dtype=torch.int64).random_()
        seed = int(torch.empty((), dtype=torch.int64).random_().item())
        generator = torch.Generator()
        generator.manual_seed(seed)
        order = torch.randperm(len(self.obs), generator=generator).to(self.obs.device)
        for start in range(0, len(self) * self.batch_size, self.batch_size):
            rows = order[start : start + self.batch_size]
            yield TransitionMapping(obs=self.obs[rows], acts=self.acts[rows])
