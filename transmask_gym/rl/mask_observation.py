"""A learned mask as a gymnasium observation wrapper, for any learner (SB3 or not).

- :class:`MaskSource`: a mask as plain arrays: ``M``, the standardisation, the layout.
- :func:`load_mask_source`: a :class:`MaskSource` from an extractor, a mask file, a BC or an RL
  run directory.
- :class:`MaskObservation`: ``z = M s`` (``"soft"``, with the extractor's row scale) or only
  the important elements (``"select"``).
- :func:`select_layout`: the layout of the kept elements.

Why here, in ``rl/``: the wrapper reads run directories (BC's ``training/`` and RL's), which the
extractor's room (``masking/``) must not import (imports flow downhill), and ``observations/`` is
the room of the visual state builders; RL is its first user (domain-randomised training with a
mask that ignores the clutter).

Soft mode returns exactly the extractor's features: the standardisation of the extractor
(``s * scale + shift``, clipped if the extractor clips) followed by ``M`` (its rows at unit
L2 norm when the extractor has ``row_scale="l2"``, as it does by default). Select mode returns
the raw state elements whose column importance (the paper's read-out, in ``[0, 1]``) is at
least ``threshold``, with the reduced ``Box`` and the reduced :class:`~transmask_gym.StateLayout`
(:attr:`MaskObservation.state_layout`; the scene's ``get_wrapper_attr("state_layout")`` then
finds the reduced one). With a sparsemax mask, whose unused columns are exactly zero, a
threshold just above 0 keeps everything the masked policy reads: ``z`` is a function of the
kept elements alone (:meth:`MaskObservation.features_of_selected`).

Example:
    >>> import gymnasium, numpy as np
    >>> from transmask_gym.masking import TransMask
    >>> env = gymnasium.make("Pendulum-v1")
    >>> extractor = TransMask(env.observation_space, standardize="none")
    >>> wrapped = MaskObservation(env, extractor, mode="soft")
    >>> z, _ = wrapped.reset(seed=0)
    >>> bool(np.allclose(z, extractor.weights().detach().numpy() @ wrapped.last_state, atol=1e-6))
    True
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
import torch
from gymnasium import spaces

from transmask_gym.layout import StateLayout
from transmask_gym.masking import TransMask, column_importance
from transmask_gym.masking.legacy import read_mask_file
from transmask_gym.rl.algorithms import acting_extractor, get_algorithm
from transmask_gym.rl.train import MODEL_FILE, RL_FILE
from transmask_gym.training.bc_train import TRAINING_FILE, TrainedPolicy

__all__ = [
    "MASK_OBSERVATION_MODES",
    "MaskObservation",
    "MaskSource",
    "load_mask_source",
    "select_layout",
]

MASK_OBSERVATION_MODES = ("soft", "select")


@dataclass(frozen=True)
class MaskSource:
    """A mask as plain arrays.

    Attributes:
        mask: Row-normalised ``(m, n)`` float32 ``M`` (the read-out's matrix; ``m`` rows
            over ``n`` state elements).
        weights: The ``(m, n)`` float32 matrix that multiplies the standardised state: ``M``,
            or ``M`` with unit-L2 rows for an extractor with ``row_scale="l2"``.
        scale: ``(n,)`` standardisation scale (``1 / std``).
        shift: ``(n,)`` standardisation shift (``-mean / std``).
        clip: Clip of the standardised state, or ``None``.
        layout: The state layout, if known.
    """

    mask: np.ndarray
    weights: np.ndarray
    scale: np.ndarray
    shift: np.ndarray
    clip: float | None
    layout: StateLayout | None

    @property
    def n(self) -> int:
        """State size (the columns of ``M``)."""
        return int(self.mask.shape[1])

    @property
    def rows(self) -> int:
        """Rows of ``M``: the size of ``z``."""
        return int(self.mask.shape[0])

    def standardize(self, state: np.ndarray) -> np.ndarray:
        """``s * scale + shift``, clipped like the extractor."""
        out = state * self.scale + self.shift
        return out if self.clip is None else np.clip(out, -self.clip, self.clip)

    def importance(self) -> np.ndarray:
        """The paper's column importance of ``M``, in ``[0, 1]``."""
        return column_importance(self.mask)


def _from_extractor(extractor: TransMask) -> MaskSource:
    with torch.no_grad():
        mask = extractor.mask().detach().cpu().numpy().astype(np.float32)
        weights = extractor.weights().detach().cpu().numpy().astype(np.float32)
        scale, shift = (t.detach().cpu().numpy() for t in extractor.standardizer.scale_and_shift())
    return MaskSource(
        mask=mask,
        weights=weights,
        scale=scale.astype(np.float32),
        shift=shift.astype(np.float32),
        clip=extractor.standardizer.clip,
        layout=extractor.layout,
    )


def _from_file(path: Path) -> MaskSource:
    saved = read_mask_file(path)  # older formats are converted there
    if "mask" not in saved:
        raise ValueError(
            f"{path} was written by an older save_mask without the mask matrix; load it into a "
            "TransMask with load_mask and pass the extractor instead."
        )
    layout = saved.get("state_layout")
    return MaskSource(
        mask=saved["mask"].numpy().astype(np.float32),
        weights=saved["weights"].numpy().astype(np.float32),
        scale=saved["scale"].numpy().astype(np.float32),
        shift=saved["shift"].numpy().astype(np.float32),
        clip=saved.get("clip"),
        layout=None if layout is None else StateLayout.from_dict(layout),
    )


def _from_run(directory: Path) -> MaskSource:

    if (directory / TRAINING_FILE).is_file():
        extractor: Any = TrainedPolicy.load(directory).policy.features_extractor
    elif (directory / RL_FILE).is_file():
        algorithm = json.loads((directory / RL_FILE).read_text())["config"]["algorithm"]
        model = (
            get_algorithm(algorithm).algorithm_class().load(directory / MODEL_FILE, device="cpu")
        )
        extractor = acting_extractor(model.policy)
    else:
        raise FileNotFoundError(
            f"{directory} is neither a BC run ({TRAINING_FILE}) nor an RL run ({RL_FILE}) "
            "directory."
        )
    if not isinstance(extractor, TransMask):
        raise ValueError(f"The run in {directory} has no TransMask extractor, so no mask.")
    return _from_extractor(extractor)


def load_mask_source(mask: TransMask | MaskSource | str | Path) -> MaskSource:
    """A :class:`MaskSource` from an extractor, a ``save_mask`` file or a run directory.

    Raises:
        FileNotFoundError: If the path does not exist or is no run directory.
        ValueError: If the run has no mask.
        TypeError: For another kind of object.
    """
    if isinstance(mask, MaskSource):
        return mask
    if isinstance(mask, TransMask):
        return _from_extractor(mask)
    if isinstance(mask, (str, Path)):
        path = Path(mask)
        if path.is_dir():
            return _from_run(path)
        if path.is_file():
            return _from_file(path)
        raise FileNotFoundError(f"No mask file or run directory at {path}.")
    raise TypeError(
        "mask must be a TransMask, a MaskSource, a save_mask file or a run directory, actual "
        f"type: {type(mask).__name__}."
    )


def select_layout(layout: StateLayout, keep: np.ndarray) -> StateLayout:
    """The layout of ``state[keep]``: each group keeps its kept elements; empty groups go."""
    sizes = [
        (group.name, int(keep[group.slice].sum()), group.relevant)
        for group in layout.groups
        if keep[group.slice].any()
    ]
    return StateLayout.from_sizes(sizes)


class MaskObservation(gymnasium.ObservationWrapper, gymnasium.utils.RecordConstructorArgs):
    """Applies a learned TransMask to the observations of any flat-``Box`` environment.

    ``mode="soft"`` returns ``z = M standardize(s)``, the extractor's features (float32,
    unbounded ``Box`` with one element per row of ``M``). ``mode="select"`` returns
    ``s[keep]``, the raw elements whose importance is ``>= threshold``, in the matching slice of
    the original ``Box``; the reduced layout is :attr:`state_layout`. See the module docstring
    for the example.

    Args:
        env: An environment with a flat ``Box`` observation space of size ``n``.
        mask: A :class:`~transmask_gym.TransMask`, a ``save_mask`` file, a BC or RL run
            directory, or a :class:`MaskSource`.
        mode: ``"soft"`` or ``"select"``.
        threshold: Select mode: the least importance an element needs to be kept.

    Raises:
        ValueError: For an unknown mode, a threshold outside ``[0, 1]``, a mask of another
            size than the observation, or a threshold that keeps nothing.
        TypeError: For a non-``Box`` observation space.
    """

    def __init__(
        self,
        env: gymnasium.Env,
        mask: TransMask | MaskSource | str | Path,
        mode: str = "soft",
        threshold: float = 0.5,
    ) -> None:
        if mode not in MASK_OBSERVATION_MODES:
            raise ValueError(f"Unknown mode {mode!r}; choose one of {MASK_OBSERVATION_MODES}.")
        if not 0.0 <= float(threshold) <= 1.0:
            raise ValueError(f"threshold must lie in [0, 1] (importance), got {threshold!r}.")
        space = env.observation_space
        if not isinstance(space, spaces.Box) or len(space.shape) != 1:
            raise TypeError(
                f"MaskObservation needs a flat Box observation space, actual: {space!r}."
            )
        source = load_mask_source(mask)
        if source.n != space.shape[0]:
            raise ValueError(
                f"The mask is for n={source.n} state elements but the environment observes "
                f"{space.shape[0]}; use the scene and distractor count the mask was learnt on."
            )
        gymnasium.utils.RecordConstructorArgs.__init__(
            self, mask=mask, mode=mode, threshold=threshold
        )
        gymnasium.ObservationWrapper.__init__(self, env)
        self.source = source
        self.mode = mode
        self.threshold = float(threshold)
        self.importance = source.importance()
        self.keep = self.importance >= self.threshold
        self.last_state: np.ndarray = np.zeros(source.n, dtype=np.float32)
        try:
            base_layout: StateLayout | None = env.get_wrapper_attr("state_layout")
        except AttributeError:
            base_layout = source.layout
        if mode == "soft":
            self.observation_space = spaces.Box(
                -np.inf, np.inf, shape=(source.rows,), dtype=np.float32
            )
            # z has a row per row of M: the state's layout describes it only for a square M.
            self.state_layout = base_layout if source.rows == source.n else None
            return
        if not self.keep.any():
            raise ValueError(
                f"threshold={threshold} keeps no element (largest importance "
                f"{self.importance.max():.3f}); lower it."
            )
        self.observation_space = spaces.Box(
            space.low[self.keep], space.high[self.keep], dtype=np.float32
        )
        self.state_layout = None if base_layout is None else select_layout(base_layout, self.keep)

    def observation(self, observation: np.ndarray) -> np.ndarray:
        """``z = M standardize(s)`` (soft) or ``s[keep]`` (select), float32."""
        state = np.asarray(observation, dtype=np.float32)
        self.last_state = state
        if self.mode == "select":
            return state[self.keep].astype(np.float32, copy=True)
        return (self.source.weights @ self.source.standardize(state)).astype(np.float32)

    def features_of_selected(self, selected: np.ndarray) -> np.ndarray:
        """``z`` from select-mode observations ``(..., k)``, ignoring the dropped columns.

        Equal to the extractor's features whenever the dropped columns of ``M`` are zero
        (sparsemax masks), since ``z`` then does not depend on the dropped elements.
        """
        batch = np.asarray(selected, dtype=np.float32)
        full = np.zeros((*batch.shape[:-1], self.source.n), dtype=np.float32)
        full[..., self.keep] = batch * self.source.scale[self.keep] + self.source.shift[self.keep]
        if self.source.clip is not None:
            full = np.clip(full, -self.source.clip, self.source.clip)
        return (full @ self.source.weights.T).astype(np.float32)
