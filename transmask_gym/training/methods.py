"""The methods registry: a method is a representation, how it is trained, and how it acts.

- :class:`MethodSpec`: one method (plain data: ``"module:attribute"`` paths, imported lazily,
  fixed keywords, an options dataclass and capability flags).
- :data:`METHODS`: ``bc``, the TransMask variants (``transmask``: the default,
  :meth:`~transmask_gym.masking.config.TransMaskConfig.default`, the paper's square softmax
  mask with the image-feature penalty; ``transmask-softmax``: the paper's mask without it;
  ``transmask-sparsemax-3rows``: the default before the dev-task re-check, 3 sparsemax rows
  per element at unit L2 norm; ``transmask-sparsemax-l2``: sparsemax rows at unit L2 norm in
  the square mask; ``transmask-sparsemax``, ``transmask-entmax15``, ``transmask-l2``; all but
  ``transmask-sparsemax-3rows`` are square)
  and the baselines of :mod:`transmask_gym.baselines` (``oracle``, ``group-lasso``, ``stg``,
  ``vae``, ``vinn``, ``class`` and ``class-mlp``); ``bc-pixels``, ``transmask-pixels``,
  ``transmask-sparsemax-pixels``: BC and TransMASK over a trainable ResNet-18 per camera, for
  ``obs_mode="pixels"`` (:mod:`transmask_gym.masking.pixels`).
- :func:`get_method`: looks a name up; an unknown name lists the known ones.
- :func:`register_method`: adds a method from any package (no edit of this one needed); its
  classes become loadable from saved policies (:func:`~transmask_gym.registries.register_class`).
- :func:`extractor_kwargs`: a method's extractor keywords: fixed ones, its options
  (``method_kwargs``), the demonstrations' statistics and, where it uses one, the state layout.
- :func:`methods_help`: one line per method, for ``--help``.

The contract (the pipeline asks this registry and never branches on a method's name):

- **Representation**: an SB3 ``BaseFeaturesExtractor`` (``extractor``), built from plain-data
  keywords that are saved with the policy. Every method sees the same input standardisation
  (the demonstrations' mean and standard deviation, or the dp head's min-max), so methods differ
  only by what they do to the standardised state. It may offer the optional methods of
  :class:`~transmask_gym.baselines.protocol.MethodExtractor`: ``auxiliary_loss()``, which
  every head's trainer adds to its imitation loss (imitation's ``bc.BC`` for ``mlp``, the
  diffusion loop for ``dp``), and ``importance()``, which the read-out (AUROC, the heat-map,
  the report) uses for any method.
- **How it is trained**: by the head's trainer (the default), after an optional
  ``pretrain(extractor, demos, config)`` of the representation (``frozen``: the head's training
  then leaves it unchanged); or by the method's own ``trainer(config, demos, out_dir)``, which
  returns a :class:`~transmask_gym.training.TrainedPolicy` (e.g. a method that pre-trains an
  encoder and then acts non-parametrically).
- **How it acts**: through the head (``config.head``; ``heads`` limits which), or, with its own
  ``policy`` class, by itself. Such a policy is an SB3 ``BasePolicy`` with ``predict`` (taking
  the evaluator's ``episode_start``), ``save(path)`` and a ``load(path, device=...)`` class
  method, so evaluation, the experiment cell and the sweep take it unchanged.
- **Capabilities**: ``uses_layout`` / ``needs_layout`` (the extractor gets the scene's
  ``state_layout``; the oracle cannot work without it), ``needs_images`` (refused, with a clear
  error, on a state without image features), ``validation_search`` (the held-out search of
  :mod:`~transmask_gym.training.tune` applies), ``masked`` (a TransMask: the heat-map of ``M``,
  collapse diagnostics, RL warm starts).
- **Options**: ``options`` names a dataclass whose fields become extractor keywords;
  ``method_kwargs`` (``--method-kwargs JSON`` on the command line, ``settings.method_kwargs.
  <method>`` in a sweep file) must fit it, and its ``__post_init__`` rejects bad values.

Adding a method is one module and one :func:`register_method` call (from your own package,
or an entry here). For example, a method that scales each standardised element by a learned
weight with an L1 penalty::

    # transmask_gym/baselines/scaled.py
    @dataclass(frozen=True)
    class ScaledOptions:
        strength: float = 1e-3
        def __post_init__(self) -> None:
            if not self.strength >= 0:
                raise ValueError(f"strength must be >= 0, got {self.strength!r}.")

    class ScaledExtractor(StandardizedStateExtractor):
        def __init__(self, observation_space, strength=1e-3, **standardization):
            self.options = ScaledOptions(strength)          # checks the values
            n, _ = flat_layout_of_space(observation_space)
            super().__init__(observation_space, features_dim=n, **standardization)
            self.weight = nn.Parameter(torch.ones(n))
        def forward(self, observations):
            return self.standardized(observations) * self.weight
        def auxiliary_loss(self):
            return self.options.strength * self.weight.abs().sum()
        def importance(self):
            w = self.weight.detach().abs().numpy()
            return w / max(w.max(), 1e-12)

    # in your package (imported before training or loading), or an entry in METHODS here
    register_method(
        "scaled",
        extractor="my_package.scaled:ScaledExtractor",
        options="my_package.scaled:ScaledOptions",
        description="a learned per-element scale with an L1 penalty",
    )

Example:
    >>> get_method("transmask-sparsemax").extractor_kwargs["normalization"]
    'sparsemax'
    >>> sorted(METHODS)[:4]
    ['bc', 'bc-pixels', 'class', 'class-mlp']
    >>> get_method("stg").parse_options({"sigma": 0.25}).sigma
    0.25
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

from transmask_gym.masking.config import TransMaskConfig
from transmask_gym.registries import parse_options, register_spec, resolve

__all__ = [
    "IMAGE_OBS_MODES",
    "METHODS",
    "MethodSpec",
    "extractor_kwargs",
    "get_method",
    "methods_help",
    "register_method",
]

IMAGE_OBS_MODES: tuple[str, ...] = ("visual",)
"""Observation modes whose state holds image features (what ``needs_images`` asks for)."""


@dataclass(frozen=True)
class MethodSpec:
    """One method: its representation, how it is trained, how it acts, what it needs.

    Attributes:
        name: Registry name (``--method``).
        extractor: ``"module:Class"`` of an SB3 ``BaseFeaturesExtractor``.
        extractor_kwargs: Fixed keywords of the extractor (plain data).
        options: ``"module:Class"`` of the options dataclass that ``method_kwargs`` must fit
            (its fields are extractor keywords), or ``None`` for a method without options.
        description: One line for ``--help`` and reports.
        masked: Whether the extractor is a TransMask (has a mask ``M`` to draw and diagnose).
        uses_layout: The extractor gets ``state_layout`` (``StateLayout.to_dict()``) when known.
        needs_layout: The extractor cannot work without ``state_layout`` (implies
            ``uses_layout``); training without a layout is a clear error.
        needs_images: The method needs image features in the state (an observation mode of
            :data:`IMAGE_OBS_MODES`); on a privileged scene it is a clear error.
        heads: The heads the method works with (``None``: every head of the heads registry).
        pretrain: ``"module:function"``: ``pretrain(extractor, demos, config)`` trains the
            representation before the head's trainer starts (``None``: no pre-training).
        frozen: After ``pretrain``, the head's training leaves the extractor unchanged.
        trainer: ``"module:function"``: ``train(config, demos, out_dir)`` returning a
            ``TrainedPolicy``, for a method that does not train through a head's trainer
            (``None``: the head's trainer).
        policy: ``"module:Class"`` of the policy a method with its own ``trainer`` acts with
            (``Class.load(path, device=...)`` reads what ``policy.save(path)`` wrote); ``None``:
            the head's policy.
        acts: How a method with its own policy acts, one line (else the head says it).
        validation_search: Whether the validation search of
            :mod:`~transmask_gym.training.tune` applies (with a head that allows it).
        table_mix: The tables an experiment collects the method's demonstrations on by default
            (:mod:`~transmask_gym.data.table_mix`; ``"id"`` / ``"ood"`` are the splits'
            tables), ``()``: the ``id`` split's table only. VINN and CLASS train on both, as in
            the paper.
    """

    name: str
    extractor: str
    extractor_kwargs: Mapping[str, Any] = field(default_factory=dict)
    options: str | None = None
    description: str = ""
    masked: bool = False
    uses_layout: bool = False
    needs_layout: bool = False
    needs_images: bool = False
    heads: tuple[str, ...] | None = None
    pretrain: str | None = None
    frozen: bool = False
    trainer: str | None = None
    policy: str | None = None
    acts: str = ""
    validation_search: bool = True
    table_mix: tuple[str, ...] = ()

    def extractor_class(self) -> type[BaseFeaturesExtractor]:
        """Imports and returns the extractor class."""
        cls: type[BaseFeaturesExtractor] = resolve(self.extractor)
        return cls

    def options_class(self) -> type | None:
        """Imports and returns the options dataclass, or ``None``."""
        return None if self.options is None else resolve(self.options)

    def parse_options(self, method_kwargs: Mapping[str, Any]) -> Any:
        """``method_kwargs`` as the method's options dataclass (``None`` for a method without).

        Raises:
            ValueError: For keywords the method does not know (the message lists the known
                ones), keywords given to a method that takes none, or a bad value.
        """
        return parse_options(
            self.options_class(),
            method_kwargs,
            what=f"the {self.name} method",
            keyword="method_kwargs",
            none_hint="pick a method that has options (see `transmask-gym train --help`).",
        )

    def option_kwargs(self, method_kwargs: Mapping[str, Any]) -> dict[str, Any]:
        """The extractor keywords ``method_kwargs`` stands for (checked; ``None`` left out)."""
        options = self.parse_options(method_kwargs)
        if options is None:
            return {}
        # A field left at None keeps the extractor's (or the method's fixed) value.
        return {
            key: _plain(value)
            for key, value in dataclasses.asdict(options).items()
            if value is not None
        }

    def check_head(self, head: str) -> None:
        """Raises ``ValueError`` when the method does not work with ``head``."""
        if self.heads is not None and head not in self.heads:
            raise ValueError(
                f"The {self.name} method works with the heads {list(self.heads)}, not "
                f"head={head!r}."
            )

    def check_state(self, obs_mode: str) -> None:
        """Raises ``ValueError`` when the method cannot use a state of ``obs_mode``."""
        if self.needs_images and obs_mode not in IMAGE_OBS_MODES:
            raise ValueError(
                f"The {self.name} method needs image features in the state, but obs_mode="
                f"{obs_mode!r} has none; use obs_mode one of {list(IMAGE_OBS_MODES)}."
            )

    def pretrain_function(self) -> Callable[..., Any] | None:
        """Imports and returns the pre-training function, or ``None``."""
        return None if self.pretrain is None else resolve(self.pretrain)

    def train_function(self) -> Callable[..., Any] | None:
        """Imports and returns the method's own trainer, or ``None`` (the head's trains it)."""
        return None if self.trainer is None else resolve(self.trainer)

    def policy_class(self) -> Any | None:
        """Imports and returns the method's own policy class, or ``None`` (the head's)."""
        return None if self.policy is None else resolve(self.policy)


def _plain(value: Any) -> Any:
    return list(value) if isinstance(value, tuple) else value


def _transmask(
    name: str,
    normalization: str,
    row_scale: str = "none",
    pixels: bool = False,
    rows_per_element: int = 1,
    column_scale: str = "none",
    image_penalty: float = 0.0,
) -> MethodSpec:
    # All written out, so a saved policy keeps its mask whatever TransMask's defaults become.
    kwargs = {
        "normalization": normalization,
        "standardize": "fixed",
        "row_scale": row_scale,
        "rows_per_element": rows_per_element,
        "column_scale": column_scale,
        "image_penalty": image_penalty,
    }
    scaled = "" if row_scale == "none" else f", rows scaled to unit {row_scale}"
    if rows_per_element > 1:
        scaled += f", {rows_per_element} rows per element"
    if column_scale != "none":
        scaled += f", columns scaled ({column_scale})"
    if image_penalty:
        scaled += f", image-feature columns paid for ({image_penalty:g})"
    encoder = " over a trainable ResNet-18 per camera (obs_mode=pixels)" if pixels else ""
    return MethodSpec(
        name=name,
        extractor=f"transmask_gym.masking:{'PixelTransMask' if pixels else 'TransMask'}",
        extractor_kwargs=kwargs,
        options="transmask_gym.masking.options:TransMaskOptions",
        masked=True,
        uses_layout=True,
        needs_layout=pixels,
        description=f"TransMASK: a learned static {normalization} mask z = M s before the head"
        + scaled
        + encoder,
    )


def _transmask_of(name: str, config: TransMaskConfig) -> MethodSpec:
    """A TransMask method with a preset's mask options (the others at the extractor's own)."""
    return _transmask(
        name,
        config.normalization,
        row_scale=config.row_scale,
        rows_per_element=config.rows_per_element,
        column_scale=config.column_scale,
        image_penalty=config.image_penalty,
    )


METHODS: dict[str, MethodSpec] = {
    "bc": MethodSpec(
        name="bc",
        extractor="transmask_gym.masking:NormalizedFlattenExtractor",
        description="plain BC: the standardised state goes straight to the head",
    ),
    # The default, TransMaskConfig.default(): the paper's square softmax mask, which replaced
    # the 3-row sparsemax mask under the rule written before the dev-task re-check was complete
    # (issue 26; docs/design/choosing-the-default.md). On the visual state it pays for the
    # image-feature columns (issue 31: docs/design/texture.md); a no-op elsewhere, where it runs
    # exactly what transmask-softmax runs.
    "transmask": _transmask_of("transmask", TransMaskConfig.default()),
    # The default before the re-check (issue 11: chosen on pick-place, push, dial-turn and Lift
    # over seeds and factor splits); its records of that time were renamed to this name.
    "transmask-sparsemax-3rows": _transmask_of(
        "transmask-sparsemax-3rows", TransMaskConfig.sparsemax_3rows()
    ),
    "transmask-softmax": _transmask("transmask-softmax", "softmax"),  # the paper's mask
    "transmask-sparsemax": _transmask("transmask-sparsemax", "sparsemax"),
    "transmask-entmax15": _transmask("transmask-entmax15", "entmax15"),
    "transmask-l2": _transmask("transmask-l2", "softmax", row_scale="l2"),
    "transmask-sparsemax-l2": _transmask("transmask-sparsemax-l2", "sparsemax", row_scale="l2"),
    "bc-pixels": MethodSpec(
        name="bc-pixels",
        extractor="transmask_gym.masking:PixelFlattenExtractor",
        needs_layout=True,
        description="plain BC over a trainable ResNet-18 per camera (obs_mode=pixels)",
    ),
    "transmask-pixels": _transmask("transmask-pixels", "sparsemax", row_scale="l2", pixels=True),
    "transmask-sparsemax-pixels": _transmask(
        "transmask-sparsemax-pixels", "sparsemax", pixels=True
    ),
    "oracle": MethodSpec(
        name="oracle",
        extractor="transmask_gym.baselines.oracle:OracleExtractor",
        needs_layout=True,
        description="oracle: the head sees only the elements the layout marks relevant",
    ),
    "group-lasso": MethodSpec(
        name="group-lasso",
        extractor="transmask_gym.baselines.group_lasso:GroupLassoExtractor",
        options="transmask_gym.baselines.group_lasso:GroupLassoOptions",
        uses_layout=True,
        description="group lasso on a linear first layer, per element or per layout group "
        "(options: strength, groups, width)",
    ),
    "stg": MethodSpec(
        name="stg",
        extractor="transmask_gym.baselines.stg:StgExtractor",
        options="transmask_gym.baselines.stg:StgOptions",
        description="stochastic gates per element (Yamada et al. 2020; options: strength, "
        "sigma, init_mean)",
    ),
    "vae": MethodSpec(
        name="vae",
        extractor="transmask_gym.baselines.vae:VaeExtractor",
        options="transmask_gym.baselines.vae:VaeOptions",
        description="VAE bottleneck with a KL term; the head decodes the latent to the action "
        "(options: latent_dim, beta, hidden)",
    ),
    # Pre-trained representations (VINN, CLASS): trained on the ID and the OOD table.
    "vinn": MethodSpec(
        name="vinn",
        extractor="transmask_gym.baselines.encoders:EncoderExtractor",
        options="transmask_gym.baselines.vinn:VINNConfig",
        trainer="transmask_gym.training.knn_train:train_vinn",
        policy="transmask_gym.baselines.knn:KNNPolicy",
        acts="the k nearest demo embeddings' actions, weighted softmax(-d / temperature)",
        validation_search=False,
        table_mix=("id", "ood"),
        description="VINN: a BYOL encoder (images on a pixels state, else the state with "
        "noise views) and a kNN policy over the demos",
    ),
    "class": MethodSpec(
        name="class",
        extractor="transmask_gym.baselines.encoders:EncoderExtractor",
        options="transmask_gym.baselines.class_baseline:CLASSConfig",
        trainer="transmask_gym.training.knn_train:train_class_knn",
        policy="transmask_gym.baselines.knn:KNNPolicy",
        acts="the k nearest demo embeddings' actions (cosine), weighted softmax(-d / temperature)",
        validation_search=False,
        table_mix=("id", "ood"),
        description="CLASS: a contrastive encoder (positives: DTW-similar future action chunks) "
        "and a kNN policy over the demos",
    ),
    "class-mlp": MethodSpec(
        name="class-mlp",
        extractor="transmask_gym.baselines.encoders:PretrainedEncoderExtractor",
        options="transmask_gym.baselines.supcon:ContrastiveConfig",
        pretrain="transmask_gym.baselines.class_baseline:pretrain_class_extractor",
        frozen=True,
        heads=("mlp",),
        table_mix=("id", "ood"),
        description="CLASS's contrastive encoder, frozen, under the MLP head",
    ),
}


def register_method(
    spec: MethodSpec | str, /, *, replace: bool = False, **fields: Any
) -> MethodSpec:
    """Registers a method, so ``--method NAME``, sweeps and saved policies know it.

    Use it from your own package (as gymnasium's ``register``): the paths name your modules,
    which are imported only when the method is used.

    Args:
        spec: A :class:`MethodSpec`, or the method's name with ``fields`` the other
            :class:`MethodSpec` attributes (``extractor="my_pkg.mod:Class"``, ...).
        replace: Replace a method already registered under the name (otherwise an error).
        **fields: :class:`MethodSpec` attributes when ``spec`` is a name.

    Returns:
        The registered spec.

    Raises:
        ValueError: For a name already taken, a malformed path, or fields beside a spec.

    Example:
        >>> spec = register_method("bc-again", extractor="transmask_gym.masking:"
        ...                        "NormalizedFlattenExtractor", description="plain BC, again")
        >>> get_method("bc-again").description
        'plain BC, again'
        >>> _ = METHODS.pop("bc-again")
    """
    return register_spec(
        METHODS,
        MethodSpec,
        spec,
        fields,
        replace=replace,
        kind="method",
        class_paths=lambda method: (method.extractor, method.policy),
    )


def get_method(name: str) -> MethodSpec:
    """The method called ``name``.

    Raises:
        ValueError: For an unknown name; the message lists the known ones.
    """
    if name not in METHODS:
        raise ValueError(f"Unknown method {name!r}; known methods: {sorted(METHODS)}.")
    return METHODS[name]


def extractor_kwargs(
    method: MethodSpec,
    standardization: Mapping[str, Any],
    state_layout: Mapping[str, Any] | None = None,
    method_kwargs: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """The full ``features_extractor_kwargs`` of ``method`` (plain data, saved with the policy).

    Args:
        method: The method.
        standardization: ``fit_standardization(...)`` of the demonstrations.
        state_layout: ``StateLayout.to_dict()``; given to extractors that use a layout.
        method_kwargs: The method's options (checked against its options dataclass).

    Raises:
        ValueError: For bad ``method_kwargs``, or a method that needs the layout without one.
    """
    kwargs = {
        **method.extractor_kwargs,
        **method.option_kwargs(method_kwargs or {}),
        **standardization,
    }
    if method.needs_layout and state_layout is None:
        raise ValueError(
            f"The {method.name} method needs the scene's state layout (which elements are "
            "relevant); train it on demonstrations whose manifest has a state_layout."
        )
    if (method.uses_layout or method.needs_layout) and state_layout is not None:
        kwargs["state_layout"] = dict(state_layout)
    return kwargs


def methods_help() -> str:
    """``name: description`` for every method, one per line (sorted by name)."""
    width = max(len(name) for name in METHODS)
    return "\n".join(
        f"  {name.ljust(width)}  {METHODS[name].description}" for name in sorted(METHODS)
    )
