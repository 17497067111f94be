"""The visual state as a gymnasium ``ObservationWrapper`` over any MuJoCo scene.

- :class:`VisualConfig`: the visual options (mode, cameras, size, boxes, image features), data.
- :class:`VisualObservation`: replaces a privileged observation by the visual state
  ``s = [image_env, image_ego, box/<object>/<camera>..., robot]`` and its
  :class:`~transmask_gym.layout.StateLayout` (attribute ``state_layout``).
- :func:`visual_layout`: that layout.
- :func:`find_visual_wrapper`: the :class:`VisualObservation` in a wrapper stack, if any.
- :data:`VISUAL_MODES`: ``("visual", "boxes", "pixels")``.

Deferred features: :meth:`VisualObservation.defer_features` makes a ``"visual"`` wrapper emit
the transport observation (the raw images in place of their features, see
:mod:`transmask_gym.observations.batched`) and returns the :class:`FeatureSpec` with which a
vectorised env fills in the features of all its environments and cameras in one encoder forward
(:class:`~transmask_gym.training.vec_env.VecBatchedFeatures`). Undeferred (the default, and every
single env such as ``gymnasium.make(..., obs_mode="visual")``) the wrapper encodes its own two
images at each step.

Modes: ``"visual"`` is the paper's ``[phi_env, phi_ego, phi_seg, x]``; ``"boxes"`` is
``[phi_seg, x]`` (no image features, no RGB render); ``"pixels"`` is ``[pixels_env, pixels_ego,
phi_seg, x]`` with the raw camera images in place of their features, for an encoder trained
through the policy loss (:class:`transmask_gym.masking.PixelTransMask`). ``x`` is the wrapped
env's groups named in ``keep`` (default: ``robot``, the proprioception), cut out of its
privileged observation.

The ``"pixels"`` observation stays one flat float32 vector (not a ``Dict`` with uint8 images):
groups ``image_env`` and ``image_ego`` each hold one camera's RGB image flattened in
``(H, W, 3)`` order, values 0..255, then the boxes and ``x``. So every stage that reads flat
states (demonstration storage, standardisation, the extractors' ``Box`` contract, BC, the
evaluator, ``check_env``) takes it unchanged; the price is 4 bytes per pixel in stored
demonstrations (24 KB per step at 32 x 32, 169 KB at 84 x 84).

Layout and ground truth: ``image_env`` and ``image_ego`` are irrelevant (they mix every object
with the table and background); ``box/<object>/<camera>`` takes the object's relevance (robot,
gripper, target and goal relevant; distractors and table not); kept groups keep theirs.

The wrapped env must offer ``model`` and ``data`` on its ``unwrapped`` env (gymnasium's MuJoCo
envs do), and the objects and cameras: either the scene's own (``visual_objects()``,
``visual_cameras``, ``geom_groups``, ``site_groups``: the TransMask scenes have them) or given
as ``objects=`` / ``cameras=``. The last privileged observation stays readable as
:attr:`VisualObservation.privileged_observation` (the scripted experts act on it).

Example:
    >>> import transmask_gym
    >>> env = transmask_gym.make_scene("TransMask/metaworld-pick-place-v0", obs_mode="boxes",
    ...                                distractors=1)
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape, env.get_wrapper_attr("state_layout").names[:2]
    ((64,), ['box/robot/env', 'box/robot/ego'])
    >>> env.close()
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass, replace
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from transmask_gym._gl import require_gl
from transmask_gym.layout import StateLayout
from transmask_gym.observations.batched import FeatureSpec
from transmask_gym.observations.boxes import BOX_SIZE, BoxProjector, segmentation_boxes
from transmask_gym.observations.cameras import (
    DEFAULT_IMAGE_SIZE,
    CameraRig,
    check_cameras,
    check_image_size,
)
from transmask_gym.observations.features import (
    DEFAULT_IMAGE_DIM,
    get_encoder,
    pin_weights,
    resolve_weights,
)
from transmask_gym.observations.objects import (
    DEFAULT_GEOM_GROUPS,
    DEFAULT_SITE_GROUPS,
    CameraRoles,
    VisualObject,
    object_lookup,
)

__all__ = [
    "BOX_SOURCES",
    "VISUAL_MODES",
    "VisualConfig",
    "VisualObservation",
    "find_visual_wrapper",
    "visual_layout",
]

VISUAL_MODES = ("visual", "boxes", "pixels")
BOX_SOURCES = ("rendered", "projected")


@dataclass(frozen=True)
class VisualConfig:
    """The visual state's options.

    Attributes:
        mode: ``"visual"`` (image features, boxes, robot), ``"boxes"`` (boxes, robot) or
            ``"pixels"`` (raw images, boxes, robot).
        image_size: Square camera image size in pixels, 32 to 512.
        box_source: ``"rendered"`` (segmentation render) or ``"projected"`` (geometry bounds
            through the camera, no render; blind to occlusion).
        image_weights: ``"auto"``, ``"imagenet"``, ``"random"`` or a state-dict path.
        image_dim: Features per camera after the fixed projection (512: none).
        feature_seed: Seed of the encoder's random init and projection.
        env_camera: Static camera name; ``None``: the scene's.
        ego_camera: Wrist camera name; ``None``: the scene's.
        keep: Groups of the wrapped observation appended as ``x``.
        shadows: Render shadows.
        reflections: Render reflections.
        antialias: Multisample the RGB renders as MuJoCo's model asks (``offsamples``, 4 in
            the TransMask scenes); off by default: 4x multisampling costs about 40 % of an RGB
            render on a CPU (OSMesa), and an 84 x 84 image differs by ~2/255 per pixel on
            average. Segmentation is never multisampled, so boxes do not depend on it.
        device: Torch device of the encoder.
        encoder_threads: Torch CPU threads of the encoder's forward pass (0: torch's setting).
    """

    mode: str = "visual"
    image_size: int = DEFAULT_IMAGE_SIZE
    box_source: str = "rendered"
    image_weights: str = "auto"
    image_dim: int = DEFAULT_IMAGE_DIM
    feature_seed: int = 0
    env_camera: str | None = None
    ego_camera: str | None = None
    keep: tuple[str, ...] = ("robot",)
    shadows: bool = False
    reflections: bool = False
    antialias: bool = False
    device: str = "cpu"
    encoder_threads: int = 1

    def __post_init__(self) -> None:
        if self.mode not in VISUAL_MODES:
            raise ValueError(f"Unknown visual mode {self.mode!r}; choose one of {VISUAL_MODES}.")
        check_image_size(self.image_size)
        if self.box_source not in BOX_SOURCES:
            raise ValueError(
                f"Unknown box_source {self.box_source!r}; choose one of {list(BOX_SOURCES)}."
            )
        object.__setattr__(self, "keep", tuple(self.keep))

    @property
    def images(self) -> bool:
        """Whether the state holds image features."""
        return self.mode == "visual"

    @property
    def pixels(self) -> bool:
        """Whether the state holds the raw images."""
        return self.mode == "pixels"

    def identity(self) -> dict[str, Any]:
        """What determines the state's numbers (for cache keys and manifests), weights resolved."""
        out = asdict(self)
        out["keep"] = list(self.keep)
        out.pop("device")
        out.pop("encoder_threads")
        if self.mode == "boxes":  # no RGB render: the boxes' cache keys stay as they were
            out.pop("antialias")
        out["image_weights"] = resolve_weights(self.image_weights) if self.images else None
        if self.pixels:  # no fixed features: the policy's extractor owns the encoder
            out["image_dim"] = out["feature_seed"] = None
        return out


def visual_layout(
    base: StateLayout, objects: Sequence[VisualObject], config: VisualConfig
) -> StateLayout:
    """The layout of the visual state built from ``base`` (the wrapped env's layout)."""
    sizes: list[tuple[str, int, bool]] = []
    if config.images or config.pixels:
        dim = config.image_dim if config.images else config.image_size**2 * 3
        sizes += [("image_env", dim, False), ("image_ego", dim, False)]
    for obj in objects:
        for role in ("env", "ego"):
            sizes.append((f"box/{obj.name}/{role}", BOX_SIZE, obj.relevant))
    for name in config.keep:
        group = base.group(name)
        sizes.append((group.name, group.size, group.relevant))
    return StateLayout.from_sizes(sizes)


class VisualObservation(
    gymnasium.ObservationWrapper[np.ndarray, Any, np.ndarray],
    gymnasium.utils.RecordConstructorArgs,
):
    """The visual state of a MuJoCo scene, flat float32, with its ``state_layout``.

    Args:
        env: A scene with a privileged ``state_layout`` (see the module docstring).
        config: The options; ``None``: :class:`VisualConfig` defaults.
        objects: The objects to box; ``None``: ``env.unwrapped.visual_objects()``.
        cameras: The two cameras; ``None``: the scene's, or ``config``'s names.
        **options: :class:`VisualConfig` fields, instead of ``config``.

    Raises:
        ValueError: For bad options, a camera the model lacks, or bad weights.
    """

    def __init__(
        self,
        env: gymnasium.Env[Any, Any],
        config: VisualConfig | None = None,
        *,
        objects: Sequence[VisualObject] | None = None,
        cameras: CameraRoles | None = None,
        **options: Any,
    ) -> None:
        if config is not None and options:
            raise TypeError("Pass either config= or VisualConfig fields as keywords, not both.")
        config = config or VisualConfig(**options)
        scene: Any = env.unwrapped
        for needed in ("model", "data"):
            if not hasattr(scene, needed):
                raise TypeError(
                    f"VisualObservation needs an env whose unwrapped env has `{needed}` (a MuJoCo "
                    f"env); got {type(scene).__name__}."
                )
        roles = cameras or getattr(scene, "visual_cameras", None)
        if roles is None and (config.env_camera is None or config.ego_camera is None):
            raise ValueError(
                "Name the cameras: pass cameras=CameraRoles(env=..., ego=...) or env_camera= and "
                "ego_camera= (this env declares no visual_cameras)."
            )
        roles = CameraRoles(
            env=config.env_camera or roles.env,  # type: ignore[union-attr]
            ego=config.ego_camera or roles.ego,  # type: ignore[union-attr]
        )
        check_cameras(scene.model, [roles.env, roles.ego])
        if config.images or config.pixels or config.box_source == "rendered":
            require_gl(f"The {config.mode!r} state ({config.box_source} boxes)")
        if objects is None and not hasattr(scene, "visual_objects"):
            raise ValueError("Pass objects=[VisualObject(...), ...]: this env names none itself.")
        self._given_objects = None if objects is None else tuple(objects)
        base_layout: StateLayout = env.get_wrapper_attr("state_layout")
        gymnasium.utils.RecordConstructorArgs.__init__(self, config=config)
        super().__init__(env)
        self.config = config
        self.cameras = roles
        self._scene: Any = scene
        self._base_layout = base_layout
        self._keep = [base_layout.group(name).slice for name in config.keep]
        self._rig = CameraRig(
            config.image_size,
            geom_groups=getattr(scene, "geom_groups", DEFAULT_GEOM_GROUPS),
            site_groups=getattr(scene, "site_groups", DEFAULT_SITE_GROUPS),
            shadows=config.shadows,
            reflections=config.reflections,
            multisample=config.antialias,
        )
        self.encoder = (
            get_encoder(
                config.image_weights,
                config.image_dim,
                config.feature_seed,
                config.device,
                config.encoder_threads,
            )
            if config.images
            else None
        )
        self.weights_used = None if self.encoder is None else self.encoder.weights_used
        self._model: Any = None
        self._bind()
        self.state_layout = visual_layout(base_layout, self.objects, config)
        self.observation_space = self._space(
            env.observation_space, self.state_layout, config.pixels
        )
        self.deferred: FeatureSpec | None = None
        self.privileged_observation: np.ndarray | None = None
        self.last_images: dict[str, np.ndarray] = {}

    # -- set-up ---------------------------------------------------------------------------------
    def _bind(self) -> None:
        """Reads objects, segmentation look-ups and the projector from the live model."""
        model = self._scene.model
        objects = self._given_objects or tuple(self._scene.visual_objects())
        if getattr(self, "objects", None) is not None and [o.name for o in objects] != [
            o.name for o in self.objects
        ]:
            raise RuntimeError("The scene's objects changed after a model rebuild.")
        self.objects: tuple[VisualObject, ...] = objects
        self._geom_map, self._site_map = object_lookup(model, objects)
        self._projector = (
            BoxProjector(model, objects, [c for _, c in self.cameras.items()], self._rig.size)
            if self.config.box_source == "projected"
            else None
        )
        self._model = model

    def defer_features(self) -> FeatureSpec:
        """Emits transport observations from now on; returns how to turn them into states.

        The observation space becomes the transport layout's (raw images in place of their
        features); ``state_layout`` stays the visual state's. Call it before anything reads the
        observation space (a vectorised env reads it when it is built).

        Raises:
            ValueError: When the mode is not ``"visual"`` (nothing to defer).
        """
        if self.encoder is None:
            raise ValueError(
                f"Only the 'visual' mode computes image features; this wrapper's mode is "
                f"{self.config.mode!r}, whose observation needs no deferring."
            )
        if self.deferred is None:
            transport = visual_layout(
                self._base_layout, self.objects, replace(self.config, mode="pixels")
            )
            self.deferred = FeatureSpec(
                transport=transport,
                layout=self.state_layout,
                image_size=self.config.image_size,
                weights=pin_weights(self.encoder.weights_used),
                dim=self.encoder.dim,
                seed=self.encoder.seed,
                device=self.config.device,
                threads=self.config.encoder_threads,
            )
            self.observation_space = self._space(self.env.observation_space, transport, True)
        return self.deferred

    def _space(self, base: spaces.Space[Any], layout: StateLayout, raw_images: bool) -> spaces.Box:
        low = np.full(layout.size, -np.inf, dtype=np.float32)
        high = np.full(layout.size, np.inf, dtype=np.float32)
        for group in layout.groups:
            if group.name.startswith("box/"):
                low[group.slice], high[group.slice] = 0.0, 1.0
            elif raw_images and group.name in ("image_env", "image_ego"):
                low[group.slice], high[group.slice] = 0.0, 255.0
        if isinstance(base, spaces.Box):
            start = layout.size - sum(s.stop - s.start for s in self._keep)
            for piece in self._keep:
                stop = start + piece.stop - piece.start
                low[start:stop] = base.low[piece]
                high[start:stop] = base.high[piece]
                start = stop
        return spaces.Box(low, high, dtype=np.float32)

    # -- the state ------------------------------------------------------------------------------
    def images(self) -> dict[str, np.ndarray]:
        """RGB images ``(size, size, 3)`` of both cameras now, by role (``env``, ``ego``)."""
        model, data = self._scene.model, self._scene.data
        return {role: self._rig.rgb(model, data, camera) for role, camera in self.cameras.items()}

    def camera_images(self) -> np.ndarray:
        """uint8 ``(n_cameras, size, size, 3)`` images of the current observation, role order.

        In the ``"visual"`` mode these are the frames the image features were computed from (no
        extra render); in ``"boxes"`` both cameras are rendered now.
        """
        roles = [role for role, _ in self.cameras.items()]
        rendered = self.config.images or self.config.pixels
        if rendered and all(role in self.last_images for role in roles):
            return np.stack([self.last_images[role] for role in roles])
        images = self.images()
        return np.stack([images[role] for role in roles])

    def boxes(self, *, reuse_scene: bool = False) -> np.ndarray:
        """``(2, n_objects, 5)`` boxes now: camera (``env``, ``ego``) by object."""
        model, data = self._scene.model, self._scene.data
        if model is not self._model:
            self._bind()
        if self._projector is not None:
            return self._projector.boxes(data)
        return np.stack(
            [
                segmentation_boxes(
                    self._rig.segmentation(model, data, camera, reuse=reuse_scene),
                    self._geom_map,
                    self._site_map,
                    len(self.objects),
                )
                for _, camera in self.cameras.items()
            ]
        )

    def observation(self, observation: np.ndarray) -> np.ndarray:
        """The visual state for the wrapped env's (privileged) ``observation``."""
        privileged = np.asarray(observation, dtype=np.float32)
        self.privileged_observation = privileged
        parts: list[np.ndarray] = []
        boxes: np.ndarray
        if self.config.images or self.config.pixels:
            model, data = self._scene.model, self._scene.data
            if model is not self._model:
                self._bind()
            # Render each camera's RGB and, reusing that scene, its segmentation.
            features_in = []
            seg_boxes = []
            for role, camera in self.cameras.items():
                image = self._rig.rgb(model, data, camera)
                self.last_images[role] = image
                features_in.append(image)
                if self._projector is None:
                    seg = self._rig.segmentation(model, data, camera, reuse=True)
                    seg_boxes.append(
                        segmentation_boxes(seg, self._geom_map, self._site_map, len(self.objects))
                    )
            if self.encoder is not None and self.deferred is None:
                parts.append(self.encoder(np.stack(features_in)).ravel())
            else:  # pixels or deferred: the raw images, flattened (H, W, 3) per camera
                parts.extend(image.ravel().astype(np.float32) for image in features_in)
            boxes = np.stack(seg_boxes) if seg_boxes else self.boxes()
        else:
            boxes = self.boxes()
        parts.append(boxes.transpose(1, 0, 2).ravel())  # object-major: box/<object>/<camera>
        parts.extend(privileged[piece] for piece in self._keep)
        return np.concatenate(parts).astype(np.float32, copy=False)

    def close(self) -> None:
        """Frees the rendering context and the wrapped env."""
        self._rig.close()
        super().close()


def find_visual_wrapper(env: gymnasium.Env[Any, Any]) -> VisualObservation | None:
    """The :class:`VisualObservation` in ``env``'s wrapper stack, or ``None``."""
    current: Any = env
    while current is not None:
        if isinstance(current, VisualObservation):
            return current
        current = getattr(current, "env", None)
    return None
