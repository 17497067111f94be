"""imitation's transition batches from plain arrays, for BC on data that is not a scene's.

- :func:`transitions_from_arrays`: paired observations and actions as ``types.Transitions``.
- :func:`demoset_from_arrays`: the same pairs cut into episodes, as an in-memory ``DemoSet``
  (what the training functions take), e.g. for synthetic tasks and benchmarks.

BC reads only ``obs`` and ``acts``; ``next_obs`` repeats ``obs`` and no transition is terminal.

Example:
    >>> import numpy as np
    >>> batch = transitions_from_arrays(np.zeros((5, 3)), np.ones((5, 2)))
    >>> len(batch), batch.obs.dtype
    (5, dtype('float32'))
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from imitation.data import types

from transmask_gym.data.storage import DemoSet
from transmask_gym.layout import StateLayout

__all__ = ["demoset_from_arrays", "transitions_from_arrays"]


def transitions_from_arrays(observations: np.ndarray, actions: np.ndarray) -> types.Transitions:
    """Wraps ``(samples, n)`` observations and ``(samples, d)`` actions for ``bc.BC``."""
    obs = np.asarray(observations, dtype=np.float32)
    acts = np.asarray(actions, dtype=np.float32)
    if obs.ndim != 2 or acts.ndim != 2 or len(obs) != len(acts):
        raise ValueError(
            f"Expected (samples, n) observations and (samples, d) actions of the same length, "
            f"got {obs.shape} and {acts.shape}."
        )
    return types.Transitions(
        obs=obs,
        acts=acts,
        infos=np.array([{}] * len(obs)),
        next_obs=obs,
        dones=np.zeros(len(obs), dtype=bool),
    )


def demoset_from_arrays(
    observations: np.ndarray,
    actions: np.ndarray,
    lengths: Sequence[int],
    layout: StateLayout,
    action_low: Sequence[float] | float = -1.0,
    action_high: Sequence[float] | float = 1.0,
    scene: str = "synthetic",
) -> DemoSet:
    """Concatenated ``(samples, n)`` / ``(samples, d)`` pairs as episodes of ``lengths``.

    Each episode's final observation (which has no action) repeats its last one.

    Args:
        observations: Observations of every transition, episode after episode.
        actions: The actions taken in them.
        lengths: Transitions per episode; they must add up to ``samples``.
        layout: The state layout (its size must be ``n``).
        action_low: Lower action bound(s) for the manifest's action space.
        action_high: Upper action bound(s).
        scene: The manifest's scene name.

    Example:
        >>> layout = StateLayout.from_sizes([("x", 3, True)])
        >>> demos = demoset_from_arrays(np.zeros((5, 3)), np.ones((5, 2)), [2, 3], layout)
        >>> [len(t) for t in demos.trajectories], demos.n_transitions
        ([2, 3], 5)
    """
    batch = transitions_from_arrays(observations, actions)
    all_obs, all_acts = np.asarray(batch.obs), np.asarray(batch.acts)
    counts = [int(length) for length in lengths]
    if sum(counts) != len(batch) or min(counts, default=0) < 1:
        raise ValueError(
            f"lengths must be positive and add up to the {len(batch)} samples, got {counts}."
        )
    if layout.size != all_obs.shape[1]:
        raise ValueError(
            f"The layout has {layout.size} elements, the observations {all_obs.shape[1]}."
        )
    m = all_acts.shape[1]
    low = np.broadcast_to(np.asarray(action_low, np.float32), (m,))
    high = np.broadcast_to(np.asarray(action_high, np.float32), (m,))
    trajectories, start = [], 0
    for count in counts:
        obs = all_obs[start : start + count]
        trajectories.append(
            types.Trajectory(
                obs=np.concatenate([obs, obs[-1:]]),
                acts=all_acts[start : start + count],
                infos=None,
                terminal=True,
            )
        )
        start += count
    manifest = {
        "scene": scene,
        "keywords": {},
        "state_layout": layout.to_dict(),
        "action_space": {"low": low.tolist(), "high": high.tolist()},
        "n_demos": len(counts),
        "n_transitions": len(batch),
    }
    return DemoSet(trajectories=trajectories, manifest=manifest)
