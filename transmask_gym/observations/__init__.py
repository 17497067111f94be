"""Observation builders shared across simulators: cameras, segmentation boxes, image features.

- :mod:`.objects`: :class:`VisualObject`, :class:`CameraRoles`, the :class:`VisualScene` protocol.
- :mod:`.cameras`: :class:`CameraRig`, off-screen RGB and segmentation renders.
- :mod:`.boxes`: boxes from segmentation and projected boxes; the box code.
- :mod:`.features`: :class:`ImageEncoder`, ResNet-18 features with a fixed projection.
- :mod:`.wrapper`: :class:`VisualObservation`, the visual state as a gymnasium wrapper.

Nothing heavy is imported here: torch and MuJoCo load when an encoder or a rig is made.
"""

from transmask_gym.observations.boxes import BOX_SIZE, BoxProjector, box_iou, segmentation_boxes
from transmask_gym.observations.cameras import CameraRig, check_image_size
from transmask_gym.observations.features import ImageEncoder, resolve_weights
from transmask_gym.observations.objects import CameraRoles, VisualObject, VisualScene
from transmask_gym.observations.wrapper import (
    VISUAL_MODES,
    VisualConfig,
    VisualObservation,
    find_visual_wrapper,
    visual_layout,
)

__all__ = [
    "BOX_SIZE",
    "VISUAL_MODES",
    "BoxProjector",
    "CameraRig",
    "CameraRoles",
    "ImageEncoder",
    "VisualConfig",
    "VisualObject",
    "VisualObservation",
    "VisualScene",
    "box_iou",
    "check_image_size",
    "find_visual_wrapper",
    "resolve_weights",
    "segmentation_boxes",
    "visual_layout",
]
