"""Every option of the TransMask mask in one frozen, validated, versioned dataclass.

- :class:`TransMaskConfig`: the mask's options (normaliser, size, start, speed, scales,
  standardisation), checked once in ``__post_init__``; presets :meth:`~TransMaskConfig.default`
  (the paper's square softmax mask with the image-feature penalty), :meth:`~TransMaskConfig.paper`
  (the same without it) and :meth:`~TransMaskConfig.sparsemax_3rows` (the previous default);
  :meth:`~TransMaskConfig.to_dict` / :meth:`~TransMaskConfig.from_dict` with a format version.
- :data:`CONFIG_FORMAT_VERSION`: the version :meth:`~TransMaskConfig.to_dict` writes.
- :data:`MASK_FIELDS`: the fields that fix how ``z`` is computed from the saved logits (a saved
  mask loads only into an extractor that agrees on all of them).
- :data:`ROW_SCALES`, :data:`COLUMN_SCALES`, :data:`DEFAULT_ROWS_PER_ELEMENT`.

The config holds options only; the per-scene data (``input_mean``, ``input_std``,
``state_layout``) stay keywords of :class:`~transmask_gym.TransMask`. Files written before this
config existed are converted in :mod:`transmask_gym.masking.legacy`, nowhere else.

Example:
    >>> config = TransMaskConfig.paper()
    >>> config.normalization, config.rows_per_element, config.row_scale, config.column_scale
    ('softmax', 1, 'none', 'none')
    >>> TransMaskConfig.from_dict(config.to_dict()) == config
    True
    >>> TransMaskConfig(temperature=0.0)
    Traceback (most recent call last):
    ...
    ValueError: temperature must be a positive number, got 0.0 (TransMaskConfig.temperature).
    >>> TransMaskConfig.from_dict({"format_version": 2, "normalisation": "softmax"})
    ... # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: Unknown TransMaskConfig keys ['normalisation']; known: ['normalization', ...].
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from transmask_gym.masking.normalizers import ROW_NORMALIZERS
from transmask_gym.masking.parameterization import MAX_MASK_PARAMETERS, PARAMETERIZATIONS
from transmask_gym.masking.standardize import NONFINITE_POLICIES, STANDARDIZE_MODES

__all__ = [
    "COLUMN_SCALES",
    "CONFIG_FORMAT_VERSION",
    "DEFAULT_ROWS_PER_ELEMENT",
    "MASK_FIELDS",
    "ROW_SCALES",
    "TransMaskConfig",
]

CONFIG_FORMAT_VERSION = 2
"""The ``format_version`` that :meth:`TransMaskConfig.to_dict` writes."""
_ADDED_IN_FORMAT = {2: {"image_penalty": 0.0}}
"""Per format version, the fields it added and the value a config of an earlier format meant."""
ROW_SCALES = ("none", "l2")
COLUMN_SCALES = ("none", "count", "phased-count")
DEFAULT_ROWS_PER_ELEMENT = 1
"""Rows of ``M`` per state element in the default mask: 1, the paper's square mask (the default
before the dev-task re-check had 3; ``docs/design/choosing-the-default.md``)."""
MASK_FIELDS = (
    "parameterization",
    "normalization",
    "temperature",
    "rows_per_element",
    "row_scale",
    "column_scale",
    "logit_scale",
    "mlp_hidden",
    "mlp_input_size",
)
"""The fields that fix ``z`` given the saved logits: a saved mask needs the same values
(of those its parameterization uses: :meth:`TransMaskConfig.mask_dict`)."""
_UNUSED_BY = {"direct": ("mlp_hidden", "mlp_input_size"), "mlp": ("logit_scale",)}


@dataclass(frozen=True)
class TransMaskConfig:
    """The options of a TransMask mask ``z = M s`` (see :class:`~transmask_gym.TransMask`).

    Build one with a preset and :func:`dataclasses.replace`, e.g.
    ``dataclasses.replace(TransMaskConfig.paper(), parameterization="mlp")`` for the paper's
    MLP; pass it as ``TransMask(space, config=...)``. Every value is checked here, once.

    Attributes:
        normalization: Row normaliser: ``"softmax"`` (default, the paper's), ``"sparsemax"``
            or ``"entmax15"``. The default is the paper's square softmax mask: on the dev tasks
            of the held-out protocol it scored above the previous default (3 sparsemax rows per
            element, ``"transmask-sparsemax-3rows"``) within the noise of the paired test, at a
            third of the rows (``docs/design/choosing-the-default.md``). Sparsemax rows make
            irrelevant columns exactly zero, and with unit-L2 rows keep ``z`` at the state's
            scale.
        parameterization: ``"direct"`` (an ``m x n`` parameter, the default: cheap at any
            ``n``) or ``"mlp"`` (the paper's MLP from a ones-vector of size ``k``).
        temperature: Divides the logits before normalisation.
        standardize: ``"running"`` (default; statistics from the batches seen in training),
            ``"fixed"`` (``input_mean`` / ``input_std``, e.g. from the demonstrations) or
            ``"none"``. Passing ``input_mean`` and ``input_std`` with ``"running"`` starts the
            running estimate there.
        clip: If given, standardised values are clipped to ``[-clip, clip]`` (default: no clip).
        nonfinite: ``"raise"`` on NaN / inf observations (default) or ``"zero"`` to replace them.
        mlp_hidden: Hidden widths of the ``"mlp"`` parameterization (paper: 1024 x 3).
        mlp_input_size: ``k`` for ``"mlp"``; ``None`` means ``k = n`` as in the paper's code.
        init_std: Initial logit noise of the ``"direct"`` parameterization.
        logit_scale: Learning-rate multiplier of the ``"direct"`` logits under Adam (see
            :class:`~transmask_gym.masking.parameterization.DirectMaskLogits`).
        init_diagonal: Initial logit of each row's own element in the ``"direct"``
            parameterization (0: near-uniform rows).
        max_mask_parameters: Configurations with more mask parameters are refused.
        row_scale: ``"none"`` (default, ``z = M s``) or ``"l2"``: with ``"l2"`` each row of
            ``M`` is divided by its L2 norm before it multiplies ``s``,
            ``z_i = M_i s / ||M_i||``. A dense softmax row averages many unit-variance elements
            into one of variance ``||M_i||^2`` (about ``1/n`` at the uniform start), so the head
            must read tiny input variations with large weights, which then blow up under
            extrapolation; ``"l2"`` keeps ``z`` at the scale of ``s`` (a one-hot row is
            unchanged). The read-out uses ``M`` itself.
        rows_per_element: ``m / n``, the rows of ``M`` per state element (default 1, the
            paper's square mask). Each row is a distribution over the elements, so with
            ``m = n`` the rows compete: an element the head needs only weakly in the training
            region (the hand's x where the reach starts at one place) loses every row to
            stronger ones, and the policy then fails where that element matters (the target's
            region widens). More rows than elements leave room for every relevant element;
            irrelevant ones still lose every row. 3 rows were the default until the dev-task
            re-check (``docs/design/choosing-the-default.md``).
        column_scale: ``"none"`` (default), ``"count"`` or ``"phased-count"``: with ``"count"``
            each column of the (row-scaled) matrix whose weight in ``M`` (its column sum, the
            rows it takes) is above one is divided by the square root of that weight, so an
            element read by ``k`` one-hot rows reaches the head with the weight of one
            (``k`` rows of ``s_j / sqrt(k)``); a column with less than one row's weight is
            left as it is, so a fading column is not amplified. Without it the rows pile onto
            a few elements (the hand's height and a block's tilt took 9-15 of 42 rows on
            Meta-World pick-place), and the head then leans on them where they extrapolate
            (``docs/design/choosing-the-default.md``). ``"phased-count"`` brings the same scale in
            as the rows settle: the exponent is ``0.5 * settledness``, where settledness is how
            far the mean row maximum of ``M`` has moved from ``1/n`` (uniform rows) to 1
            (one-hot rows), read without gradient. Phased, the distractors fade at the unscaled
            speed and the heavy columns are scaled once the rows have chosen.
        image_penalty: Weight of a training penalty on the share of ``M``'s mass in the columns
            of image-feature groups (layout groups named ``image_*``: the visual state's ResNet
            features), ``image_penalty * sum(M[:, image]) / m``, added to each batch's loss by
            the library's BC and diffusion trainers (SB3's RL algorithms do not call it). On a
            state without such groups (privileged, boxes) it does nothing. The image features
            carry the target's position, so the loss alone keeps them, and a table never seen
            in training moves them far outside their range; the boxes carry the same
            information, so a mask that pays for the image columns moves its rows onto the
            boxes and survives the new table (chosen on the dev tasks' texture pilots,
            ``docs/design/texture.md``). 0 leaves the mask to the loss alone (the paper).
    """

    normalization: str = "softmax"
    parameterization: str = "direct"
    temperature: float = 1.0
    standardize: str = "running"
    clip: float | None = None
    nonfinite: str = "raise"
    mlp_hidden: tuple[int, ...] = (1024, 1024, 1024)
    mlp_input_size: int | None = None
    init_std: float = 0.01
    logit_scale: float = 30.0
    init_diagonal: float = 0.0
    max_mask_parameters: int = MAX_MASK_PARAMETERS
    row_scale: str = "none"
    rows_per_element: int = DEFAULT_ROWS_PER_ELEMENT
    column_scale: str = "none"
    image_penalty: float = 1.0

    def __post_init__(self) -> None:
        _choice("normalization", self.normalization, tuple(sorted(ROW_NORMALIZERS)))
        _choice("parameterization", self.parameterization, PARAMETERIZATIONS)
        _choice("standardize", self.standardize, STANDARDIZE_MODES)
        _choice("nonfinite", self.nonfinite, NONFINITE_POLICIES)
        _choice("row_scale", self.row_scale, ROW_SCALES)
        _choice("column_scale", self.column_scale, COLUMN_SCALES)
        for name in ("temperature", "logit_scale"):
            _number(name, getattr(self, name), minimum=0.0, strict=True)
        if self.clip is not None:
            _number("clip", self.clip, minimum=0.0, strict=True)
        _number("init_std", self.init_std, minimum=0.0)
        _number("init_diagonal", self.init_diagonal)
        _number("image_penalty", self.image_penalty, minimum=0.0)
        _positive_int("rows_per_element", self.rows_per_element, " (1: the paper's square mask)")
        _positive_int("max_mask_parameters", self.max_mask_parameters)
        if self.mlp_input_size is not None:
            _positive_int("mlp_input_size", self.mlp_input_size)
        if isinstance(self.mlp_hidden, str | bytes) or not hasattr(self.mlp_hidden, "__iter__"):
            raise ValueError(
                f"mlp_hidden must be a sequence of positive ints, got {self.mlp_hidden!r} "
                "(TransMaskConfig.mlp_hidden)."
            )
        hidden = tuple(self.mlp_hidden)
        for width in hidden:
            _positive_int("mlp_hidden", width)
        object.__setattr__(self, "mlp_hidden", hidden)
        for name in ("temperature", "logit_scale", "init_std", "init_diagonal", "image_penalty"):
            object.__setattr__(self, name, float(getattr(self, name)))
        if self.clip is not None:
            object.__setattr__(self, "clip", float(self.clip))

    @classmethod
    def paper(cls) -> TransMaskConfig:
        """The paper's mask: square (one row per element), softmax rows, unscaled, no penalty.

        The default without the image penalty. The paper's code builds the logits with an MLP;
        this preset keeps the ``"direct"`` parameter (the same function class, far cheaper at
        large ``n``): replace ``parameterization="mlp"`` for the MLP itself.
        """
        return cls(image_penalty=0.0)

    @classmethod
    def sparsemax_3rows(cls) -> TransMaskConfig:
        """The default before the dev-task re-check (method ``transmask-sparsemax-3rows``).

        3 sparsemax rows per element at unit L2 norm, ``"phased-count"`` columns, image-feature
        columns paid for (``docs/design/choosing-the-default.md`` says how it was chosen and
        what replaced it).
        """
        return cls(
            normalization="sparsemax",
            rows_per_element=3,
            row_scale="l2",
            column_scale="phased-count",
        )

    @classmethod
    def default(cls) -> TransMaskConfig:
        """The package's default mask (``docs/design/choosing-the-default.md``).

        The paper's square softmax mask, unscaled, with the image-feature columns paid for
        (``image_penalty=1``; a no-op on a state without image features).
        """
        return cls()

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """The option names, in declaration order (the keywords ``TransMask`` accepts)."""
        return tuple(f.name for f in dataclasses.fields(cls))

    @classmethod
    def from_keywords(cls, base: TransMaskConfig | None = None, **options: Any) -> TransMaskConfig:
        """``base`` (default: :meth:`default`) with ``options`` replacing its fields.

        Raises:
            ValueError: For an option that is not a field (the message lists the fields) or
                a bad value.
        """
        _check_keys(options, "TransMask options")
        return dataclasses.replace(base if base is not None else cls(), **options)

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON data: ``format_version`` and every field (tuples as lists)."""
        data: dict[str, Any] = {"format_version": CONFIG_FORMAT_VERSION}
        for name in self.field_names():
            value = getattr(self, name)
            data[name] = list(value) if isinstance(value, tuple) else value
        return data

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> TransMaskConfig:
        """The config that :meth:`to_dict` wrote (:data:`CONFIG_FORMAT_VERSION` or an earlier one).

        Every field must be there: a saved config is read back exactly as it was written,
        never filled in with today's defaults. A config of an earlier format gets the fields
        added since at the value it meant then (format 1 has no ``image_penalty``: 0).

        Raises:
            ValueError: For a missing or unknown ``format_version``, unknown keys, missing
                keys or bad values.
        """
        if not isinstance(data, Mapping):
            raise ValueError(
                f"A TransMaskConfig dict must be a mapping, actual type: {type(data).__name__}."
            )
        version = data.get("format_version")
        if (
            not isinstance(version, int)
            or isinstance(version, bool)
            or not 1 <= version <= CONFIG_FORMAT_VERSION
        ):
            raise ValueError(
                f"TransMaskConfig format_version {version!r} is not one this transmask_gym "
                f"reads (1 to {CONFIG_FORMAT_VERSION}): a dict without one predates the config "
                "(convert it with transmask_gym.masking.legacy), a larger one was written by a "
                "newer transmask_gym (upgrade it)."
            )
        data = dict(data)
        for later in range(version + 1, CONFIG_FORMAT_VERSION + 1):
            # A field a later format added did not exist when the config was written: it meant
            # the value that leaves the mask as it was (not today's default).
            for name, value in _ADDED_IN_FORMAT.get(later, {}).items():
                data.setdefault(name, value)
        options = {key: value for key, value in data.items() if key != "format_version"}
        _check_keys(options, "TransMaskConfig keys")
        missing = [name for name in cls.field_names() if name not in options]
        if missing:
            raise ValueError(
                f"The TransMaskConfig dict lacks {missing}; a saved config names every field."
            )
        return cls(**options)

    def mask_dict(self) -> dict[str, Any]:
        """The :data:`MASK_FIELDS` of :meth:`to_dict` that its parameterization uses.

        What a saved mask must agree on: ``logit_scale`` only for ``"direct"`` logits,
        ``mlp_hidden`` and ``mlp_input_size`` only for the ``"mlp"``.
        """
        data = self.to_dict()
        unused = _UNUSED_BY[self.parameterization]
        return {name: data[name] for name in MASK_FIELDS if name not in unused}


def _check_keys(options: Mapping[str, Any], what: str) -> None:
    known = TransMaskConfig.field_names()
    unknown = sorted(set(options) - set(known))
    if unknown:
        raise ValueError(f"Unknown {what} {unknown}; known: {list(known)}.")


def _choice(name: str, value: Any, choices: tuple[str, ...]) -> None:
    if value not in choices:
        raise ValueError(f"Unknown {name} {value!r}; choose one of {list(choices)}.")


def _number(name: str, value: Any, *, minimum: float = -math.inf, strict: bool = False) -> None:
    is_number = isinstance(value, int | float) and not isinstance(value, bool)
    if (
        is_number
        and math.isfinite(value)
        and (value > minimum or (not strict and value == minimum))
    ):
        return
    if strict:
        kind = "a positive number" if minimum == 0.0 else f"a finite number > {minimum:g}"
    else:
        kind = "a finite number" if minimum == -math.inf else f"a finite number >= {minimum:g}"
    raise ValueError(f"{name} must be {kind}, got {value!r} (TransMaskConfig.{name}).")


def _positive_int(name: str, value: Any, hint: str = "") -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ValueError(
            f"{name} must be a positive integer{hint}, got {value!r} (TransMaskConfig.{name})."
        )
