"""The TransMask extractor and what surrounds it.

- :class:`TransMask`: the SB3 features extractor ``z = M s``; :class:`TransMaskConfig`: all of
  its mask's options in one frozen, versioned dataclass (:mod:`.config`).
- :class:`NormalizedFlattenExtractor`: the plain-BC baseline with the same standardisation;
  :class:`StandardizedStateExtractor`: its base, for the baselines' extractors.
- :class:`PixelTransMask`, :class:`PixelFlattenExtractor`: the same two over a trainable
  ResNet-18 encoder of the raw pixels (``obs_mode="pixels"``, :mod:`.pixels`).
- :func:`fit_standardization`: plain-data input statistics for either extractor.
- :class:`MSELossCalculator`: the paper's MSE loss for imitation's ``bc.BC``.
- Read-out: :func:`column_importance`, :func:`importance_by_group`, :func:`importance_auroc`
  (:func:`auroc_undefined_reason` where it does not exist), :func:`collapse_diagnostics`,
  :func:`informative_scores` (AUROC over the elements that vary in the demonstrations);
  figures: :func:`plot_mask` (in :mod:`.plotting`).
"""

from transmask_gym.masking.config import TransMaskConfig
from transmask_gym.masking.extractor import TransMask
from transmask_gym.masking.flatten import NormalizedFlattenExtractor, StandardizedStateExtractor
from transmask_gym.masking.informative import (
    CONSTANT_STD,
    InformativeScores,
    constant_elements,
    informative_scores,
)
from transmask_gym.masking.losses import (
    MSELossCalculator,
    make_loss_calculator,
    nll_loss_calculator,
)
from transmask_gym.masking.pixels import PixelFlattenExtractor, PixelTransMask
from transmask_gym.masking.readout import (
    CollapseDiagnostics,
    MaskCollapseWarning,
    UndefinedAUROCError,
    auroc_undefined_reason,
    collapse_diagnostics,
    column_importance,
    importance_auroc,
    importance_by_group,
)
from transmask_gym.masking.standardize import NonFiniteObservationError, fit_standardization

__all__ = [
    "CONSTANT_STD",
    "CollapseDiagnostics",
    "InformativeScores",
    "MSELossCalculator",
    "MaskCollapseWarning",
    "NonFiniteObservationError",
    "NormalizedFlattenExtractor",
    "PixelFlattenExtractor",
    "PixelTransMask",
    "StandardizedStateExtractor",
    "TransMask",
    "TransMaskConfig",
    "UndefinedAUROCError",
    "auroc_undefined_reason",
    "collapse_diagnostics",
    "column_importance",
    "constant_elements",
    "fit_standardization",
    "importance_auroc",
    "importance_by_group",
    "informative_scores",
    "make_loss_calculator",
    "nll_loss_calculator",
]
