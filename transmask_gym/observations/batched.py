"""Image features of many observations in one encoder forward ("deferred" features).

- :class:`FeatureSpec`: what turns a transport observation into the visual state (picklable data:
  both layouts and the encoder's options), as :meth:`VisualObservation.defer_features
  <transmask_gym.observations.wrapper.VisualObservation.defer_features>` returns it.
- :class:`BatchedFeatures`: fills the image-feature groups of a batch of transport observations
  with one ResNet-18 forward over every row and camera.

A :class:`~transmask_gym.observations.wrapper.VisualObservation` in the ``"visual"`` mode runs the
encoder on its own two images at every step. Deferred, it emits the *transport* observation
instead: the layout of the ``"pixels"`` mode (each camera's raw RGB image, flattened ``(H, W, 3)``,
values 0..255, in the ``image_env`` / ``image_ego`` groups; then the boxes and ``x`` as in the
visual state). :class:`BatchedFeatures` maps a ``(B, n_transport)`` batch of those to the
``(B, n)`` visual states: every group but the images is copied, and the ``2 B`` images go through
the encoder together (in chunks of ``max_images``). The encoder and its input are the ones the
inline wrapper uses, so the numbers agree with the inline state to float rounding (a batch's
summation order differs). Both layouts come from
:func:`~transmask_gym.observations.wrapper.visual_layout`; the visual one stays the state's
``state_layout``.

Example:
    >>> import numpy as np
    >>> from transmask_gym.layout import StateLayout
    >>> pixels = 32 * 32 * 3
    >>> transport = StateLayout.from_sizes(
    ...     [("image_env", pixels, False), ("image_ego", pixels, False), ("robot", 4, True)]
    ... )
    >>> layout = StateLayout.from_sizes(
    ...     [("image_env", 8, False), ("image_ego", 8, False), ("robot", 4, True)]
    ... )
    >>> spec = FeatureSpec(transport, layout, image_size=32, weights="random", dim=8)
    >>> BatchedFeatures(spec)(np.zeros((3, transport.size), np.float32)).shape
    (3, 20)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from gymnasium import spaces

from transmask_gym.layout import IMAGE_GROUPS, StateLayout
from transmask_gym.observations.features import get_encoder

__all__ = ["BatchedFeatures", "FeatureSpec"]


@dataclass(frozen=True)
class FeatureSpec:
    """How transport observations become visual states.

    Attributes:
        transport: The transport layout (raw images in the image groups).
        layout: The visual state's layout (image features in the image groups).
        image_size: Square image size in pixels.
        weights: The encoder's ``weights`` option (pinned: it loads the weights the inline
            encoder used).
        dim: Features per camera.
        seed: The encoder's seed.
        device: Torch device of the encoder.
        threads: Torch CPU threads of the encoder's forward pass.
    """

    transport: StateLayout
    layout: StateLayout
    image_size: int
    weights: str
    dim: int
    seed: int = 0
    device: str = "cpu"
    threads: int = 1

    def __post_init__(self) -> None:
        if self.transport.names != self.layout.names:
            raise ValueError(
                "The transport and visual layouts must name the same groups in the same order; "
                f"got {self.transport.names[:3]}... and {self.layout.names[:3]}..."
            )
        for name in IMAGE_GROUPS:
            if self.transport.group(name).size != self.image_size**2 * 3:
                raise ValueError(
                    f"Transport group {name!r} holds {self.transport.group(name).size} numbers, "
                    f"not one {self.image_size}x{self.image_size} RGB image."
                )
            if self.layout.group(name).size != self.dim:
                raise ValueError(
                    f"Visual group {name!r} holds {self.layout.group(name).size} features, not "
                    f"dim={self.dim}."
                )


class BatchedFeatures:
    """Visual states of a batch of transport observations, one encoder forward per chunk.

    Args:
        spec: The layouts and the encoder's options.
        max_images: Most images per forward pass (bounds the activations' memory).

    Raises:
        ValueError: For ``max_images < 1`` or an observation of the wrong size.
    """

    def __init__(self, spec: FeatureSpec, *, max_images: int = 64) -> None:
        if isinstance(max_images, bool) or int(max_images) < 1:
            raise ValueError(f"max_images must be an int >= 1, got {max_images!r}.")
        self.spec = spec
        self.max_images = int(max_images)
        self.encoder = get_encoder(spec.weights, spec.dim, spec.seed, spec.device, spec.threads)
        self._copies = [
            (spec.layout.group(name).slice, spec.transport.group(name).slice)
            for name in spec.layout.names
            if name not in IMAGE_GROUPS
        ]
        self._images = [
            (spec.layout.group(name).slice, spec.transport.group(name).slice)
            for name in IMAGE_GROUPS
        ]

    def observation_space(self, transport: spaces.Box) -> spaces.Box:
        """The visual states' space: ``transport``'s bounds, unbounded image features."""
        low = np.full(self.spec.layout.size, -np.inf, dtype=np.float32)
        high = np.full(self.spec.layout.size, np.inf, dtype=np.float32)
        for dst, src in self._copies:
            low[dst], high[dst] = transport.low[src], transport.high[src]
        return spaces.Box(low, high, dtype=np.float32)

    def __call__(self, observations: np.ndarray) -> np.ndarray:
        """``(B, n)`` visual states of ``(B, n_transport)`` transport observations (or one row)."""
        array = np.asarray(observations, dtype=np.float32)
        single = array.ndim == 1
        batch = array.reshape(1, -1) if single else array
        if batch.ndim != 2 or batch.shape[1] != self.spec.transport.size:
            raise ValueError(
                f"Expected transport observations of {self.spec.transport.size} numbers per row, "
                f"actual shape: {array.shape}."
            )
        rows = len(batch)
        out = np.empty((rows, self.spec.layout.size), dtype=np.float32)
        for dst, src in self._copies:
            out[:, dst] = batch[:, src]
        if rows == 0:
            return out
        size = self.spec.image_size
        images = np.stack([batch[:, src] for _, src in self._images], axis=1)
        images = images.reshape(rows * len(self._images), size, size, 3).astype(np.uint8)
        features = np.concatenate(
            [
                self.encoder(images[start : start + self.max_images])
                for start in range(0, len(images), self.max_images)
            ]
        ).reshape(rows, len(self._images), -1)
        for k, (dst, _) in enumerate(self._images):
            out[:, dst] = features[:, k]
        return out[0] if single else out
