"""imitation's transition batches from plain arrays, for BC on data that is not a scene's.

- :func:`transitions_from_arrays`: paired observations and actions as ``types.Transitions``.

BC reads only ``obs`` and ``acts``; ``next_obs`` repeats ``obs`` and no transition is terminal.

Example:
    >>> import numpy as np
    >>> batch = transitions_from_arrays(np.zeros((5, 3)), np.ones((5, 2)))
    >>> len(batch), batch.obs.dtype
    (5, dtype('float32'))
"""

from __future__ import annotations

import numpy as np
from imitation.data import types

__all__ = ["transitions_from_arrays"]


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
