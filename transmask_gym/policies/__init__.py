"""Policy heads behind any features extractor, and their registry.

- :data:`HEADS`, :class:`HeadSpec`, :func:`get_head`, :func:`check_head` (:mod:`.registry`).
- :class:`HeadCheckpointMixin`, :func:`load_policy_checkpoint`, :func:`read_checkpoint`
  (:mod:`.checkpoint`: safetensors weights and JSON, no pickle).
- :class:`TanhActorCriticPolicy`, :func:`build_mlp_policy`, :data:`DEFAULT_NET_ARCH`
  (:mod:`.mlp`).
- The diffusion head lives in :mod:`transmask_gym.policies.diffusion` (imported when used:
  it needs ``diffusers``).
"""

from transmask_gym.policies.checkpoint import (
    HeadCheckpointMixin,
    load_policy_checkpoint,
    read_checkpoint,
)
from transmask_gym.policies.mlp import DEFAULT_NET_ARCH, TanhActorCriticPolicy, build_mlp_policy
from transmask_gym.policies.registry import HEADS, HeadSpec, check_head, get_head

__all__ = [
    "DEFAULT_NET_ARCH",
    "HEADS",
    "HeadCheckpointMixin",
    "HeadSpec",
    "TanhActorCriticPolicy",
    "build_mlp_policy",
    "check_head",
    "get_head",
    "load_policy_checkpoint",
    "read_checkpoint",
]
