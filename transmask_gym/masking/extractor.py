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
    >>> extractor = TransMask(space, normalization="sparsemax")
    >>> extractor.mask().shape, extractor.features_dim  # 3 rows per element by default
    (torch.Size([15, 5]), 15)
    >>> extractor(torch.zeros(2, 5)).shape
    torch.Size([2, 15])
    >>> bool(torch.allclose(extractor.mask().sum(dim=1), torch.ones(15)))
    True
    >>> TransMask(space, rows_per_element=1).features_dim  # the paper's square mask
    5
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
from transmask_gym.baselines.common import check_positive_int
from transmask_gym.layout import StateLayout
from transmask_gym.masking.normalizers import ROW_NORMALIZERS, row_normalize
from transmask_gym.masking.parameterization import MAX_MASK_PARAMETERS, build_mask_logits
from transmask_gym.masking.readout import (
    CollapseDiagnostics,
    MaskCollapseWarning,
    collapse_diagnostics,
    column_importance,
)
from transmask_gym.masking.scaled_product import column_factors, row_factors, scaled_product
from transmask_gym.masking.spaces import flat_layout_of_space, flatten_observation
from transmask_gym.masking.sparsemax import sparsemax_with_threshold
from transmask_gym.masking.standardize import Standardizer

__all__ = ["COLUMN_SCALES", "DEFAULT_ROWS_PER_ELEMENT", "ROW_SCALES", "TransMask"]

ROW_SCALES = ("none", "l2")
COLUMN_SCALES = ("none", "count", "phased-count")
DEFAULT_ROWS_PER_ELEMENT = 3
"""Rows of ``M`` per state element in the default mask (1 is the paper's square mask)."""
_SCALES_BEFORE_THEY_WERE_SAVED = {"row_scale": "none", "column_scale": "none"}
"""What a ``save_mask`` file without these keys was trained with: they did not exist yet."""


class TransMask(BaseFeaturesExtractor):
    """A learned static mask in front of any SB3 policy head.

    Use it as ``policy_kwargs=dict(features_extractor_class=TransMask)`` with imitation's
    ``bc.BC`` or any SB3 algorithm. ``M`` has ``m = rows_per_element * n`` rows for the
    flattened state's ``n`` elements, and ``features_dim`` is ``m``.

    The observation is flattened (a ``Dict`` in its key order), standardised (see
    :class:`~transmask_gym.masking.standardize.Standardizer`; the default running z-score keeps a
    softmax mask from collapsing onto the element of largest scale), and multiplied by ``M``.

    Args:
        observation_space: A flat ``Box`` of floats, or a ``Dict`` of such ``Box`` es.
        normalization: Row normaliser: ``"sparsemax"`` (default), ``"softmax"`` (the paper's)
            or ``"entmax15"``. The defaults (sparsemax, ``row_scale="l2"``) were chosen from
            factor-wise splits over seeds: the paper's softmax mask cost success when the
            target's region widens (dense rows shrink the head's input), sparsemax with unit-L2
            rows matched plain BC there and kept the gain when distractors move (README,
            "Choosing the default mask").
        parameterization: ``"direct"`` (an ``n x n`` parameter, the default: cheap at any ``n``)
            or ``"mlp"`` (the paper's MLP from a ones-vector of size ``k``).
        temperature: Divides the logits before normalisation.
        standardize: ``"running"`` (default; statistics from the batches seen in training),
            ``"fixed"`` (``input_mean`` / ``input_std``, e.g. from the demonstrations) or
            ``"none"``. Passing ``input_mean`` and ``input_std`` with ``"running"`` starts the
            running estimate there.
        input_mean: Per-element means (plain floats, so the policy saves and loads).
        input_std: Per-element standard deviations.
        clip: If given, standardised values are clipped to ``[-clip, clip]`` (default: no clip).
        nonfinite: ``"raise"`` on NaN / inf observations (default) or ``"zero"`` to replace them.
        mlp_hidden: Hidden widths of the ``"mlp"`` parameterization (paper: 1024 x 3).
        mlp_input_size: ``k`` for ``"mlp"``; ``None`` means ``k = n`` as in the paper's code.
        init_std: Initial logit noise of the ``"direct"`` parameterization.
        init_diagonal: Initial logit of each row's own element in the ``"direct"``
            parameterization (0: near-uniform rows; see
            :class:`~transmask_gym.masking.parameterization.DirectMaskLogits`).
        logit_scale: Learning-rate multiplier of the ``"direct"`` logits under Adam (see
            :class:`~transmask_gym.masking.parameterization.DirectMaskLogits`).
        max_mask_parameters: Configurations with more mask parameters are refused.
        state_layout: Optional ``StateLayout.to_dict()`` naming groups of the flattened state;
            used by :meth:`element_names` and :meth:`importance_by_group`.
        rows_per_element: ``m / n``, the rows of ``M`` per state element (default 3; 1 is the
            paper's square mask). Each row is a distribution over the elements, so with
            ``m = n`` the rows compete: an element the head needs only weakly in the training
            region (the hand's x where the reach starts at one place) loses every row to
            stronger ones, and the policy then fails where that element matters (the target's
            region widens). More rows than elements leave room for every relevant element;
            irrelevant ones still lose every row. Chosen on factor-wise splits over seeds
            (README, "Choosing the default mask").
        row_scale: ``"l2"`` (default) or ``"none"`` (``z = M s``): with ``"l2"`` each row of
            ``M`` is divided by its L2 norm before it multiplies ``s``,
            ``z_i = M_i s / ||M_i||``. A dense softmax row
            averages many unit-variance elements into one of variance ``||M_i||^2`` (about
            ``1/n`` at the uniform start), so the head must read tiny input variations with
            large weights, which then blow up under extrapolation; ``"l2"`` keeps ``z`` at the
            scale of ``s`` (a one-hot row is unchanged). The read-out uses ``M`` itself.
        column_scale: ``"phased-count"`` (default), ``"count"`` or ``"none"``: with ``"count"``
            each column of the (row-scaled) matrix whose weight in ``M`` (its column sum, the
            rows it takes) is above one is divided by the square root of that weight, so an
            element read by ``k`` one-hot rows reaches the head with the weight of one
            (``k`` rows of ``s_j / sqrt(k)``); a column with less than one row's weight is
            left as it is, so a fading column is not amplified. Without it the rows pile onto
            a few elements (the hand's height and a block's tilt took 9-15 of 42 rows on
            Meta-World pick-place), and the head then leans on them where they extrapolate (README,
            "Choosing the default mask"). ``"phased-count"`` brings the same scale in as the
            rows settle: the exponent is ``0.5 * settledness``, where settledness is how far
            the mean row maximum of ``M`` has moved from ``1/n`` (uniform rows) to 1 (one-hot
            rows), read without gradient. The scale slows the first moves of the mask (a column
            gains weight as ``sqrt`` of its rows); phased, the distractors fade at the
            unscaled speed and the heavy columns are scaled once the rows have chosen.
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        normalization: str = "sparsemax",
        parameterization: str = "direct",
        temperature: float = 1.0,
        standardize: str = "running",
        input_mean: Sequence[float] | None = None,
        input_std: Sequence[float] | None = None,
        clip: float | None = None,
        nonfinite: str = "raise",
        mlp_hidden: Sequence[int] = (1024, 1024, 1024),
        mlp_input_size: int | None = None,
        init_std: float = 0.01,
        logit_scale: float = 30.0,
        init_diagonal: float = 0.0,
        max_mask_parameters: int = MAX_MASK_PARAMETERS,
        state_layout: Mapping[str, Any] | None = None,
        row_scale: str = "l2",
        rows_per_element: int = DEFAULT_ROWS_PER_ELEMENT,
        column_scale: str = "phased-count",
    ) -> None:
        n, default_names = flat_layout_of_space(observation_space)
        check_positive_int("rows_per_element", rows_per_element, " (1: the paper's square mask)")
        if row_scale not in ROW_SCALES:
            raise ValueError(f"Unknown row_scale {row_scale!r}; choose one of {list(ROW_SCALES)}.")
        if column_scale not in COLUMN_SCALES:
            raise ValueError(
                f"Unknown column_scale {column_scale!r}; choose one of {list(COLUMN_SCALES)}."
            )
        if normalization not in ROW_NORMALIZERS:
            raise ValueError(
                f"Unknown normalization {normalization!r}; choose one of {sorted(ROW_NORMALIZERS)}."
            )
        if not np.isfinite(temperature) or temperature <= 0:
            raise ValueError(f"temperature must be a positive number, got {temperature!r}.")
        layout = None if state_layout is None else StateLayout.from_dict(state_layout)
        if layout is not None and layout.size != n:
            raise ValueError(
                f"state_layout describes {layout.size} elements but the observation space has {n}."
            )
        super().__init__(observation_space, features_dim=n * rows_per_element)
        self.n = n
        self.rows_per_element = rows_per_element
        self.normalization = normalization
        self.parameterization = parameterization
        self.temperature = float(temperature)
        self.row_scale = row_scale
        self.column_scale = column_scale
        self.layout = layout
        self._default_names = default_names
        self._key_sizes: dict[str, int] = (
            {key: int(np.prod(box.shape or ())) for key, box in observation_space.spaces.items()}
            if isinstance(observation_space, spaces.Dict)
            else {}
        )
        self._keys: tuple[str, ...] = tuple(self._key_sizes)
        self.standardizer = Standardizer(
            n, mode=standardize, mean=input_mean, std=input_std, clip=clip, nonfinite=nonfinite
        )
        self._mask_cache: tuple[tuple[tuple[int, int], ...], torch.Tensor] | None = None
        self._mask_parameters: list[torch.Tensor] = []
        self._affine_cache: tuple[tuple[int, ...], tuple[torch.Tensor, torch.Tensor]] | None = None
        # The rows' sparsemax thresholds of the last mask: Newton's start for the next one (the
        # logits move little per optimiser step); the mask does not depend on it.
        self._threshold_hint: torch.Tensor | None = None
        self.mask_logits = build_mask_logits(
            parameterization,
            n,
            mlp_hidden=mlp_hidden,
            mlp_input_size=mlp_input_size,
            init_std=init_std,
            logit_scale=logit_scale,
            init_diagonal=init_diagonal,
            rows=self.rows,
            max_parameters=max_mask_parameters,
        )
        self._mask_parameters = list(self.mask_logits.parameters())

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
        key = tuple((p.data_ptr(), p._version) for p in self._mask_parameters)
        if self._mask_cache is None or key != self._mask_cache[0]:
            self._mask_cache = (key, self._normalized_logits())
        return self._mask_cache[1]

    def _normalized_logits(self) -> torch.Tensor:
        logits = self.mask_logits()
        if self.normalization != "sparsemax":
            return row_normalize(logits, self.normalization, self.temperature)
        if self.temperature != 1.0:
            logits = logits / self.temperature
        mask, self._threshold_hint = sparsemax_with_threshold(logits, self._threshold_hint)
        return mask

    def train(self, mode: bool = True) -> TransMask:
        """Sets training mode (see ``nn.Module.train``) and drops the cached constant mask."""
        self._mask_cache = None
        self._affine_cache = None
        return super().train(mode)

    def forward(self, observations: torch.Tensor | Mapping[str, torch.Tensor]) -> torch.Tensor:
        """Maps a batch of observations to ``z = M s``, shape ``(batch, m)``.

        With autograd, the mask is computed once per call, for the whole batch (a diffusion
        head passes all its observation steps as one batch), and its row and column scales
        multiply ``z`` and ``s`` instead of the ``m x n`` matrix
        (:func:`~transmask_gym.masking.scaled_product.scaled_product`: the same
        :meth:`weights`, with fewer operations). Without autograd the cached constant matrix
        is used.
        """
        state = flatten_observation(observations, self._keys)
        if self._can_fuse() and self.standardizer.check_finite(state) is None:
            weight, bias = self._fused_affine()
            return torch.nn.functional.linear(state, weight, bias)
        state = self.standardizer(state)
        mask = self.mask()
        return scaled_product(state, mask, self.row_scale == "l2", self._column_exponent(mask))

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
        return 0.5 if self.column_scale == "count" else 0.5 * self._settledness(mask)

    def _settledness(self, mask: torch.Tensor) -> torch.Tensor:
        """How far the rows have left the uniform start: 0 uniform, 1 one-hot (no gradient).

        With one element every row is one-hot from the start.
        """
        mean_row_max = mask.detach().amax(dim=1).mean()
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
        """The constructor keywords that fix how ``z`` is computed from the logits.

        Saved policies name them (:class:`~transmask_gym.policies.checkpoint.HeadCheckpointMixin`),
        so a policy trained under one default loads the same under another.

        >>> import gymnasium as gym
        >>> TransMask(gym.spaces.Box(-1, 1, (4,))).mask_keywords()["rows_per_element"]
        3
        """
        return {
            "normalization": self.normalization,
            "temperature": self.temperature,
            "row_scale": self.row_scale,
            "rows_per_element": self.rows_per_element,
            "column_scale": self.column_scale,
        }

    # --- persistence of the mask alone --------------------------------------------------------

    def save_mask(self, path: str | Path) -> None:
        """Saves the mask module's weights and ``n`` to ``path`` (atomically).

        The file also holds what a reader without this class needs to apply the mask
        (:class:`~transmask_gym.rl.MaskObservation`): the row-normalised ``mask`` itself, the
        ``weights`` that multiply the standardised state (:meth:`weights`: ``M`` with the
        ``row_scale`` applied), the standardisation as ``scale`` and ``shift`` (standardised
        ``= s * scale + shift``, then clipped to ``clip`` if set) and the ``state_layout``,
        and the :meth:`mask_keywords` that :meth:`load_mask` checks.
        """
        with torch.no_grad():
            mask = self.mask().detach().clone()
            weights = self._scaled(mask).clone()
            scale, shift = (t.detach().clone() for t in self.standardizer.scale_and_shift())
        standardizer = self.standardizer
        with atomic_path(path) as temporary:
            torch.save(
                {
                    "n": self.n,
                    "rows": self.rows,
                    "parameterization": self.parameterization,
                    "state_dict": self.mask_logits.state_dict(),
                    "mask": mask,
                    "weights": weights,
                    **self.mask_keywords(),
                    "scale": scale,
                    "shift": shift,
                    "standardize": standardizer.mode,
                    "clip": standardizer.clip,
                    "state_layout": None if self.layout is None else self.layout.to_dict(),
                },
                temporary,
            )

    def load_mask(self, path: str | Path) -> None:
        """Loads weights saved by :meth:`save_mask`; a mask of another size names both sizes."""
        saved = torch.load(Path(path), map_location="cpu", weights_only=True)
        if int(saved["n"]) != self.n:
            raise ValueError(
                f"The mask in {path} was saved for n={saved['n']} state elements, but this "
                f"extractor has n={self.n}. Use a scene with the same state layout."
            )
        rows = int(saved.get("rows", saved["n"]))  # files from before rows were square
        if rows != self.rows:
            raise ValueError(
                f"The mask in {path} has {rows} rows ({rows // self.n} per element), but this "
                f"extractor has {self.rows}; build it with rows_per_element={rows // self.n}."
            )
        if saved["parameterization"] != self.parameterization:
            raise ValueError(
                f"The mask in {path} uses parameterization={saved['parameterization']!r}, this "
                f"extractor {self.parameterization!r}."
            )
        for name, this in self.mask_keywords().items():
            if name in saved:
                trained_with = saved[name]
            elif name in _SCALES_BEFORE_THEY_WERE_SAVED:
                trained_with = _SCALES_BEFORE_THEY_WERE_SAVED[name]
            else:  # normalization and temperature: files from before them did not say
                continue
            if trained_with != this:
                raise ValueError(
                    f"The mask in {path} was trained with {name}={trained_with!r}, but this "
                    f"extractor has {name}={this!r}; build it with {name}={trained_with!r}."
                )
        self.mask_logits.load_state_dict(saved["state_dict"])
