"""The TransMask features extractor for Stable-Baselines3: ``z = M s``.

- :class:`TransMask`: a ``BaseFeaturesExtractor`` with a learned, static, row-normalised mask.
- :data:`ROW_SCALES`: how the mask's rows are scaled before they multiply the state.
- :data:`COLUMN_SCALES`: how its columns are then scaled (by how many rows read them).

The mask ``M = rownorm(logits / temperature)`` does not depend on the observation; it is trained
only by the policy's loss (imitation or RL). Because the expert ignores irrelevant elements, the
gradient reaching their columns is small and those columns fade; sparsemax makes them exactly zero.

Example:
    >>> import gymnasium as gym, numpy as np, torch
    >>> space = gym.spaces.Box(-1.0, 1.0, shape=(5,), dtype=np.float32)
    >>> extractor = TransMask(space)  # the paper's square softmax mask by default
    >>> extractor.mask().shape, extractor.features_dim
    (torch.Size([5, 5]), 5)
    >>> extractor(torch.zeros(2, 5)).shape
    torch.Size([2, 5])
    >>> bool(torch.allclose(extractor.mask().sum(dim=1), torch.ones(5)))
    True
    >>> TransMask(space, normalization="sparsemax", rows_per_element=3).features_dim
    15
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

from transmask_gym.atomic import atomic_path
from transmask_gym.layout import IMAGE_GROUPS, StateLayout
from transmask_gym.masking.config import (
    COLUMN_SCALES,
    DEFAULT_ROWS_PER_ELEMENT,
    ROW_SCALES,
    TransMaskConfig,
)
from transmask_gym.masking.legacy import MASK_FILE_FORMAT_VERSION, read_mask_file
from transmask_gym.masking.normalizers import row_normalize
from transmask_gym.masking.parameterization import build_mask_logits
from transmask_gym.masking.readout import (
    CollapseDiagnostics,
    MaskCollapseWarning,
    collapse_diagnostics,
    column_importance,
)
from transmask_gym.masking.scaled_product import column_factors, row_factors, scaled_product
from transmask_gym.masking.spaces import flat_layout_of_space, flatten_observation
from transmask_gym.masking.sparse_product import (
    SLACK,
    SparseSupport,
    find_support,
    sparse_scaled_product,
)
from transmask_gym.masking.sparsemax import sparsemax_with_threshold
from transmask_gym.masking.standardize import Standardizer

__all__ = ["COLUMN_SCALES", "DEFAULT_ROWS_PER_ELEMENT", "ROW_SCALES", "TransMask"]


class TransMask(BaseFeaturesExtractor):
    """A learned static mask in front of any SB3 policy head: ``z = M s``.

    An SB3 features extractor: use it as ``features_extractor_class=TransMask`` (with
    ``features_extractor_kwargs``) in an ``ActorCriticPolicy`` for imitation's ``bc.BC``, or in
    ``policy_kwargs`` of any SB3 algorithm. The observation is flattened (a ``Dict`` key by key,
    in the space's key order), standardised, and multiplied by ``M``, an ``m x n`` matrix whose
    rows are distributions over the ``n`` state elements (``m = rows_per_element * n``;
    ``features_dim`` is ``m``). ``M`` is trained by the policy's loss alone; its column sums
    (:meth:`importance`) say which elements the policy reads. Every keyword is plain data, so
    the policy saves and loads with it. The default is the paper's mask, one softmax row per
    element, unscaled, and on a visual state the image-feature columns paid for
    (``image_penalty=1``); the default before the dev-task re-check was
    ``TransMaskConfig.sparsemax_3rows()`` (3 sparsemax rows per element at unit L2 norm,
    ``column_scale="phased-count"``). How the defaults were chosen is in the docs' design
    notes (``docs/design/choosing-the-default.md``).

    The mask's options are one :class:`~transmask_gym.masking.config.TransMaskConfig` (its
    attributes say what each does and why the defaults are what they are). Pass it whole,
    ``TransMask(space, config=TransMaskConfig.paper())``, or as plain keywords,
    ``TransMask(space, normalization="softmax")``, which is what SB3's
    ``features_extractor_kwargs`` and a saved policy's constructor data hold; keywords given
    beside ``config`` replace its fields. ``config`` may also be the dict that
    :meth:`~transmask_gym.masking.config.TransMaskConfig.to_dict` wrote.

    Args:
        observation_space: A flat ``Box`` of floats, or a ``Dict`` of such ``Box`` es.
        config: The mask's options (default: :meth:`TransMaskConfig.default`).
        input_mean: Per-element means (plain floats, so the policy saves and loads); with
            ``standardize="running"`` they start the running estimate.
        input_std: Per-element standard deviations.
        state_layout: Optional ``StateLayout.to_dict()`` naming groups of the flattened state;
            used by :meth:`element_names` and :meth:`importance_by_group`.
        **options: Fields of :class:`~transmask_gym.masking.config.TransMaskConfig`
            (``normalization``, ``rows_per_element``, ``column_scale``, ...).

    Raises:
        ValueError: For an unknown option (the message lists the known ones), a bad value,
            or a ``state_layout`` of another size.

    Example:
        >>> import gymnasium, torch
        >>> space = gymnasium.spaces.Box(-1.0, 1.0, shape=(4,))
        >>> extractor = TransMask(space, standardize="none")
        >>> extractor.features_dim, tuple(extractor.mask().shape)
        (4, (4, 4))
        >>> extractor(torch.zeros(2, 4)).shape, extractor.importance().shape
        (torch.Size([2, 4]), (4,))
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        config: TransMaskConfig | Mapping[str, Any] | None = None,
        *,
        input_mean: Sequence[float] | None = None,
        input_std: Sequence[float] | None = None,
        state_layout: Mapping[str, Any] | None = None,
        **options: Any,
    ) -> None:
        if isinstance(config, Mapping):
            config = TransMaskConfig.from_dict(config)
        elif config is not None and not isinstance(config, TransMaskConfig):
            raise TypeError(
                "config must be a TransMaskConfig or its to_dict(), actual type: "
                f"{type(config).__name__}."
            )
        config = TransMaskConfig.from_keywords(config, **options)
        n, default_names = flat_layout_of_space(observation_space)
        layout = None if state_layout is None else StateLayout.from_dict(state_layout)
        if layout is not None and layout.size != n:
            raise ValueError(
                f"state_layout describes {layout.size} elements but the observation space has {n}."
            )
        super().__init__(observation_space, features_dim=n * config.rows_per_element)
        self.config = config
        self.n = n
        self.rows_per_element = config.rows_per_element
        self.normalization = config.normalization
        self.parameterization = config.parameterization
        self.temperature = config.temperature
        self.row_scale = config.row_scale
        self.column_scale = config.column_scale
        self.layout = layout
        self._default_names = default_names
        self._key_sizes: dict[str, int] = (
            {key: int(np.prod(box.shape or ())) for key, box in observation_space.spaces.items()}
            if isinstance(observation_space, spaces.Dict)
            else {}
        )
        self._keys: tuple[str, ...] = tuple(self._key_sizes)
        self.standardizer = Standardizer(
            n,
            mode=config.standardize,
            mean=input_mean,
            std=input_std,
            clip=config.clip,
            nonfinite=config.nonfinite,
        )
        self._mask_cache: tuple[tuple[tuple[int, int], ...], torch.Tensor] | None = None
        self._mask_parameters: list[torch.Tensor] = []
        self._affine_cache: tuple[tuple[int, ...], tuple[torch.Tensor, torch.Tensor]] | None = None
        # The rows' sparsemax thresholds of the last mask: Newton's start for the next one (the
        # logits move little per optimiser step); the mask does not depend on it.
        self._threshold_hint: torch.Tensor | None = None
        # The sparsemax support of the last training forward, until the parameters change.
        self._support_cache: tuple[tuple[tuple[int, int], ...], SparseSupport] | None = None
        self._threshold_shift = 0.0  # how far the thresholds moved in the last support search
        self.mask_logits = build_mask_logits(
            config.parameterization,
            n,
            mlp_hidden=config.mlp_hidden,
            mlp_input_size=config.mlp_input_size,
            init_std=config.init_std,
            logit_scale=config.logit_scale,
            init_diagonal=config.init_diagonal,
            rows=self.rows,
            max_parameters=config.max_mask_parameters,
        )
        self._mask_parameters = list(self.mask_logits.parameters())
        self.image_penalty = config.image_penalty
        image = [g in IMAGE_GROUPS for g in (layout.element_groups() if layout else [])]
        self._image_columns = torch.as_tensor(np.flatnonzero(image), dtype=torch.long)
        # The image columns' mass of the last training forward's mask, for auxiliary_loss (so
        # the penalty reuses that mask instead of computing it a second time).
        self._image_mass: tuple[tuple[tuple[int, int], ...], torch.Tensor] | None = None

    def auxiliary_loss(self) -> torch.Tensor | None:
        """``image_penalty`` times the share of ``M``'s mass in image-feature columns.

        ``None`` when there is nothing to pay for: ``image_penalty`` 0, or none of the layout's
        groups in :data:`~transmask_gym.layout.IMAGE_GROUPS` (a privileged or boxes state, or
        no ``state_layout``); the mask is then trained by the loss alone. Added to each
        training batch's loss by :func:`~transmask_gym.training.train_bc` and the diffusion
        trainer. Called after a training forward with the same parameters, it uses that
        forward's mask (its support on the sparse path); otherwise it computes ``M``.
        """
        if not self._pays_for_images():
            return None
        stashed, self._image_mass = self._image_mass, None
        if stashed is not None and stashed[0] == self._parameters_key():
            mass = stashed[1]  # the last training forward's mask, these parameters
        else:
            mass = self.mask()[:, self._image_columns].sum()
        return self.image_penalty * mass / self.rows

    def _pays_for_images(self) -> bool:
        return self.image_penalty != 0.0 and len(self._image_columns) > 0

    @property
    def rows(self) -> int:
        """``m``, the rows of ``M`` (``rows_per_element * n``): the size of ``z``."""
        return self.n * self.rows_per_element

    def mask(self) -> torch.Tensor:
        """The row-normalised ``(m, n)`` mask ``M`` (differentiable).

        Without autograd (rollouts, evaluation) ``M`` is a constant computed once and reused
        until the mask parameters change (an optimiser step or a load bumps their version
        counters) or :meth:`train` is called.
        """
        if torch.is_grad_enabled():
            return self._normalized_logits()
        key = self._parameters_key()
        if self._mask_cache is None or key != self._mask_cache[0]:
            self._mask_cache = (key, self._normalized_logits())
        return self._mask_cache[1]

    def _parameters_key(self) -> tuple[tuple[int, int], ...]:
        # Changes with every in-place update of the mask's parameters (optimiser step, load).
        return tuple((p.data_ptr(), p._version) for p in self._mask_parameters)

    def _logits(self) -> torch.Tensor:
        logits = self.mask_logits()
        return logits if self.temperature == 1.0 else logits / self.temperature

    def _normalized_logits(self) -> torch.Tensor:
        if self.normalization != "sparsemax":
            return row_normalize(self.mask_logits(), self.normalization, self.temperature)
        mask, self._threshold_hint = sparsemax_with_threshold(self._logits(), self._threshold_hint)
        return mask

    def _support(self, logits: torch.Tensor) -> SparseSupport | None:
        """The sparsemax support of ``logits`` (these parameters' logits), or ``None``.

        Found once per value of the parameters (reused by later forwards until an optimiser
        step), from the previous thresholds; ``None`` sends the caller to the dense path.
        """
        key = self._parameters_key()
        if self._support_cache is not None and self._support_cache[0] == key:
            return self._support_cache[1]
        slack = max(SLACK, 2.0 * self._threshold_shift)
        support = find_support(logits, self._threshold_hint, slack=slack)
        self._support_cache = None if support is None else (key, support)
        if support is not None:
            self._threshold_hint = support.threshold()
            self._threshold_shift = support.shift
        return support

    def train(self, mode: bool = True) -> TransMask:
        """Sets training mode (see ``nn.Module.train``) and drops the cached constant mask."""
        self._mask_cache = None
        self._affine_cache = None
        self._support_cache = None
        self._image_mass = None
        return super().train(mode)

    def forward(self, observations: torch.Tensor | Mapping[str, torch.Tensor]) -> torch.Tensor:
        """Maps a batch of observations to ``z = M s``, shape ``(batch, m)``.

        With autograd, the mask is computed once per call, for the whole batch (a diffusion
        head passes all its observation steps as one batch), and its row and column scales
        multiply ``z`` and ``s`` instead of the ``m x n`` matrix
        (:func:`~transmask_gym.masking.scaled_product.scaled_product`: the same
        :meth:`weights`, with fewer operations). Without autograd the cached constant matrix
        is used. With autograd and sparsemax rows that have become sparse, only the mask's
        support is computed, multiplied and differentiated
        (:func:`~transmask_gym.masking.sparse_product.sparse_scaled_product`: the same values
        and gradients).
        """
        state = flatten_observation(observations, self._keys)
        if self._can_fuse() and self.standardizer.check_finite(state) is None:
            weight, bias = self._fused_affine()
            return torch.nn.functional.linear(state, weight, bias)
        state = self.standardizer(state)
        row_scale = self.row_scale == "l2"
        if torch.is_grad_enabled() and self.normalization == "sparsemax":
            logits = self._logits()
            support = self._support(logits)
            if support is not None:
                if self._pays_for_images():
                    mass = support.column_mass(logits, self._image_columns)
                    self._image_mass = (self._parameters_key(), mass)
                exponent = self._column_exponent_of_row_max(support.row_max())
                return sparse_scaled_product(state, logits, support, row_scale, exponent)
        mask = self.mask()
        if torch.is_grad_enabled() and self._pays_for_images():
            mass = mask[:, self._image_columns].sum()
            self._image_mass = (self._parameters_key(), mass)
        return scaled_product(state, mask, row_scale, self._column_exponent(mask))

    def weights(self) -> torch.Tensor:
        """The ``(m, n)`` matrix that multiplies the standardised state (differentiable).

        ``M`` itself under ``row_scale="none"``; ``M`` with its rows at unit L2 norm under
        ``"l2"``; then, under ``column_scale="count"``, each column of more than one row's
        weight divided by the square root of that weight (under ``"phased-count"`` by that
        weight to the power ``0.5 * settledness``). The read-out (:meth:`importance`)
        uses :meth:`mask`; applying the mask outside this class
        (:class:`~transmask_gym.rl.MaskObservation`) uses this.
        """
        return self._scaled(self.mask())

    def _scaled(self, mask: torch.Tensor) -> torch.Tensor:
        """The matrix that multiplies ``s``: ``mask`` after ``row_scale`` and ``column_scale``."""
        scaled = mask if self.row_scale == "none" else mask * row_factors(mask).unsqueeze(1)
        exponent = self._column_exponent(mask)
        return scaled if exponent is None else scaled * column_factors(mask, exponent)

    def _column_exponent(self, mask: torch.Tensor) -> torch.Tensor | float | None:
        """The exponent of the column scale (``None``: no column scale)."""
        if self.column_scale == "none":
            return None
        return self._column_exponent_of_row_max(mask.detach().amax(dim=1))

    def _column_exponent_of_row_max(self, row_max: torch.Tensor) -> torch.Tensor | float | None:
        """The column scale's exponent from each row's largest weight (``None``: no scale)."""
        if self.column_scale == "none":
            return None
        return 0.5 if self.column_scale == "count" else 0.5 * self._settledness(row_max)

    def _settledness(self, row_max: torch.Tensor) -> torch.Tensor:
        """How far the rows have left the uniform start: 0 uniform, 1 one-hot (no gradient).

        Args:
            row_max: Each row's largest weight.

        With one element every row is one-hot from the start.
        """
        mean_row_max = row_max.detach().mean()
        if self.n == 1:
            return torch.ones_like(mean_row_max)
        return ((mean_row_max - 1.0 / self.n) / (1.0 - 1.0 / self.n)).clamp(0.0, 1.0)

    def _can_fuse(self) -> bool:
        # Without autograd, with unclipped and unchanging statistics, z = M ((s - mu) / sigma)
        # is one affine map: z = (M diag(1/sigma)) s - M (mu / sigma). Rollouts use this path.
        return (
            not torch.is_grad_enabled()
            and self.standardizer.clip is None
            and not self.standardizer.updates_statistics
        )

    def _fused_affine(self) -> tuple[torch.Tensor, torch.Tensor]:
        mask = self.mask()  # without autograd this fills self._mask_cache
        mask_key = self._mask_cache[0] if self._mask_cache is not None else ()
        key = (*(v for pair in mask_key for v in pair), *self.standardizer.statistics_key())
        if self._affine_cache is None or self._affine_cache[0] != key:
            scale, shift = self.standardizer.scale_and_shift()
            scaled = self._scaled(mask)
            self._affine_cache = (key, (scaled * scale, scaled @ shift))
        return self._affine_cache[1]

    # --- read-out -----------------------------------------------------------------------------

    def importance(self) -> np.ndarray:
        """The paper's column importance of ``M``, shape ``(n,)``, in ``[0, 1]``.

        Warns with :class:`MaskCollapseWarning` when the mask has collapsed.
        """
        with torch.no_grad():
            mask = self.mask()
        diagnostics = collapse_diagnostics(mask)
        if diagnostics.collapsed:
            warnings.warn(
                f"The TransMask mask has collapsed: {diagnostics.dominant_column_share:.0%} of its "
                f"rows pick the same column (effective rank {diagnostics.effective_rank:.2f}), so "
                "the policy sees one feature. Standardise the state (standardize='running' or "
                "'fixed') or raise the temperature.",
                MaskCollapseWarning,
                stacklevel=2,
            )
        return column_importance(mask)

    def collapse_diagnostics(self) -> CollapseDiagnostics:
        """Effective rank and distinct columns of ``M``."""
        with torch.no_grad():
            return collapse_diagnostics(self.mask())

    def element_names(self) -> list[str]:
        """One name per element: from ``state_layout``, else ``"key[i]"`` (Dict) or ``"s[i]"``."""
        return self.layout.element_names() if self.layout is not None else list(self._default_names)

    def importance_by_group(self, how: str = "mean") -> dict[str, float]:
        """Importance per named group; needs ``state_layout`` (or Dict keys, used as groups)."""
        layout = self.layout
        if layout is None and self._keys:
            layout = StateLayout.from_sizes((k, size, True) for k, size in self._key_sizes.items())
        if layout is None:
            raise ValueError(
                "importance_by_group needs groups: pass state_layout=env_layout.to_dict() in "
                "features_extractor_kwargs, or use a Dict observation space."
            )
        return layout.aggregate(self.importance(), how=how)

    @property
    def mask_frozen(self) -> bool:
        """Whether :meth:`freeze_mask` has turned the mask's parameters into buffers."""
        return not any(True for _ in self.mask_logits.parameters())

    def freeze_mask(self) -> None:
        """Makes the mask a constant: its parameters become buffers (copies of their values).

        Nothing that walks ``parameters()`` can then change the mask: no optimiser (also one
        built before the call: it keeps the old, now detached tensors), no gradient and no
        Polyak average of a target network (SB3's SAC / TD3). The ``state_dict`` keys stay
        the same, so :meth:`save_mask` / :meth:`load_mask` and policy saves still work.
        """
        for module in self.mask_logits.modules():
            for name, parameter in list(module._parameters.items()):
                if parameter is None:
                    continue
                del module._parameters[name]
                module.register_buffer(name, parameter.detach().clone())
        self._mask_parameters = list(self.mask_logits.buffers())
        self._mask_cache = None
        self._affine_cache = None

    def mask_keywords(self) -> dict[str, Any]:
        """The options that fix how ``z`` is computed from the logits (of :attr:`config`).

        Kept for older callers; saved policies and mask files store the whole
        :attr:`config` (``TransMaskConfig.to_dict()``).

        >>> import gymnasium as gym
        >>> TransMask(gym.spaces.Box(-1, 1, (4,))).mask_keywords()["rows_per_element"]
        1
        """
        return self.config.mask_dict()

    # --- persistence of the mask alone --------------------------------------------------------

    def save_mask(self, path: str | Path) -> None:
        """Saves the mask module's weights, ``n`` and the whole :attr:`config` (atomically).

        The file (format :data:`~transmask_gym.masking.legacy.MASK_FILE_FORMAT_VERSION`, read
        with ``torch.load(..., weights_only=True)``) also holds what a reader without this class
        needs to apply the mask (:class:`~transmask_gym.rl.MaskObservation`): the
        row-normalised ``mask`` itself, the ``weights`` that multiply the standardised state
        (:meth:`weights`), the standardisation as ``scale`` and ``shift`` (standardised
        ``= s * scale + shift``, then clipped to ``clip`` if set) and the ``state_layout``.
        """
        with torch.no_grad():
            mask = self.mask().detach().clone()
            weights = self._scaled(mask).clone()
            scale, shift = (t.detach().clone() for t in self.standardizer.scale_and_shift())
        standardizer = self.standardizer
        with atomic_path(path) as temporary:
            torch.save(
                {
                    "format_version": MASK_FILE_FORMAT_VERSION,
                    "config": self.config.to_dict(),
                    "n": self.n,
                    "rows": self.rows,
                    "state_dict": self.mask_logits.state_dict(),
                    "mask": mask,
                    "weights": weights,
                    "scale": scale,
                    "shift": shift,
                    "standardize": standardizer.mode,
                    "clip": standardizer.clip,
                    "state_layout": None if self.layout is None else self.layout.to_dict(),
                },
                temporary,
            )

    def load_mask(self, path: str | Path) -> None:
        """Loads weights saved by :meth:`save_mask` (of any format).

        Files of older formats are converted in :mod:`transmask_gym.masking.legacy`.

        Raises:
            ValueError: For a mask of another size, one trained with other
                :data:`~transmask_gym.masking.config.MASK_FIELDS` (the message names the
                option and the value to build with), or a corrupt or crafted file.
        """
        path = Path(path)
        saved = read_mask_file(path)
        if int(saved["n"]) != self.n:
            raise ValueError(
                f"The mask in {path} was saved for n={saved['n']} state elements, but this "
                f"extractor has n={self.n}. Use a scene with the same state layout."
            )
        this = self.config.mask_dict()
        for name in this:  # parameterization first
            if name not in saved["mask_fields"]:
                continue  # a format-0 file that did not record it
            trained_with = saved["mask_fields"][name]
            if trained_with != this[name]:
                raise ValueError(
                    f"The mask in {path} was trained with {name}={trained_with!r}, but this "
                    f"extractor has {name}={this[name]!r}; build it with {name}={trained_with!r}."
                )
        self.mask_logits.load_state_dict(saved["state_dict"])
