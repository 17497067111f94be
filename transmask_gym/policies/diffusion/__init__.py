"""The diffusion head (Chi et al.'s Diffusion Policy with a 1-D conditional U-Net).

- :class:`DiffusionConfig`, :data:`PAPER_UNET` (:mod:`.config`).
- :class:`ConditionalUnet1D` (:mod:`.unet`): the network.
- :class:`DiffusionPolicy`, :class:`DiffusionModel`, :func:`build_diffusion_policy`
  (:mod:`.policy`): normalisation, horizons, the loss and acting.
- :func:`window_indices` (:mod:`.windows`): training windows within episodes.
"""

from transmask_gym.policies.diffusion.config import PAPER_UNET, DiffusionConfig
from transmask_gym.policies.diffusion.policy import (
    DiffusionModel,
    DiffusionPolicy,
    build_diffusion_policy,
)
from transmask_gym.policies.diffusion.unet import ConditionalUnet1D
from transmask_gym.policies.diffusion.windows import window_indices

__all__ = [
    "PAPER_UNET",
    "ConditionalUnet1D",
    "DiffusionConfig",
    "DiffusionModel",
    "DiffusionPolicy",
    "build_diffusion_policy",
    "window_indices",
]
