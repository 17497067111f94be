"""What every registry of the package shares: lazy ``"module:attribute"`` paths and options.

- :func:`resolve`: imports ``"module:attribute"`` and returns the attribute (registries name
  classes and functions by path, so nothing is imported before it is used).
- :func:`parse_options`: ``kwargs`` as an instance of an options dataclass; unknown keys and a
  registry entry that takes no options are clear errors naming the entry.
- :func:`register_spec`: adds a spec (a method's, a head's) to its table, with the checks that
  ``register_method`` and ``register_head`` share.
- :data:`CLASSES`, :func:`register_class`, :func:`class_name`, :func:`registered_class`: the
  classes a saved policy may name (extractors, policies, activations, optimisers), each by a
  registered name. A checkpoint's JSON names classes only this way, so loading one imports
  nothing but the modules registered here: a name that is not registered is refused.

The heads (``head_kwargs``) and the methods (``method_kwargs``) both go through it, so a typo in
either names the known keys the same way.

Example:
    >>> from dataclasses import dataclass
    >>> @dataclass
    ... class Options:
    ...     strength: float = 1.0
    >>> parse_options(Options, {"strength": 0.5}, what="the stg method", keyword="method_kwargs")
    Options(strength=0.5)
    >>> parse_options(Options, {"strenght": 0.5}, what="the stg method", keyword="method_kwargs")
    Traceback (most recent call last):
    ...
    ValueError: Unknown method_kwargs ['strenght'] for the stg method; known: ['strength'].
"""

from __future__ import annotations

import dataclasses
import importlib
from collections.abc import Callable, Iterable, Mapping
from typing import Any, TypeVar, cast

__all__ = [
    "CLASSES",
    "class_name",
    "parse_options",
    "register_class",
    "register_spec",
    "registered_class",
    "resolve",
]

CLASSES: dict[str, str] = {
    # features extractors of the methods registry
    "TransMask": "transmask_gym.masking:TransMask",
    "PixelTransMask": "transmask_gym.masking:PixelTransMask",
    "NormalizedFlattenExtractor": "transmask_gym.masking:NormalizedFlattenExtractor",
    "PixelFlattenExtractor": "transmask_gym.masking:PixelFlattenExtractor",
    "OracleExtractor": "transmask_gym.baselines.oracle:OracleExtractor",
    "GroupLassoExtractor": "transmask_gym.baselines.group_lasso:GroupLassoExtractor",
    "StgExtractor": "transmask_gym.baselines.stg:StgExtractor",
    "VaeExtractor": "transmask_gym.baselines.vae:VaeExtractor",
    "EncoderExtractor": "transmask_gym.baselines.encoders:EncoderExtractor",
    "PretrainedEncoderExtractor": "transmask_gym.baselines.encoders:PretrainedEncoderExtractor",
    # built by the kNN trainer (VINN) rather than named by a method
    "ImageFeatureExtractor": "transmask_gym.baselines.byol_images:ImageFeatureExtractor",
    "PixelEmbeddingExtractor": "transmask_gym.baselines.byol_images:PixelEmbeddingExtractor",
    # policies of the heads and methods registries
    "TanhActorCriticPolicy": "transmask_gym.policies.mlp:TanhActorCriticPolicy",
    "DiffusionPolicy": "transmask_gym.policies.diffusion.policy:DiffusionPolicy",
    "KNNPolicy": "transmask_gym.baselines.knn:KNNPolicy",
    # what SB3 policies name in their constructor data
    "ReLU": "torch.nn:ReLU",
    "Tanh": "torch.nn:Tanh",
    "ELU": "torch.nn:ELU",
    "GELU": "torch.nn:GELU",
    "LeakyReLU": "torch.nn:LeakyReLU",
    "SiLU": "torch.nn:SiLU",
    "Mish": "torch.nn:Mish",
    "Adam": "torch.optim:Adam",
    "AdamW": "torch.optim:AdamW",
    "SGD": "torch.optim:SGD",
    "RMSprop": "torch.optim:RMSprop",
}
"""Registered name to ``"module:Class"``: the classes a saved policy's JSON may name.

:func:`~transmask_gym.training.methods.register_method` and
:func:`~transmask_gym.policies.registry.register_head` add their extractor and policy classes.
"""


def resolve(path: str) -> Any:
    """The attribute that ``"module:attribute"`` names (the module is imported now).

    Raises:
        ValueError: If ``path`` has no ``":"``.

    Example:
        >>> resolve("math:pi")
        3.141592653589793
    """
    module_name, sep, attribute = path.partition(":")
    if not sep or not module_name or not attribute:
        raise ValueError(f"Expected a 'module:attribute' path, got {path!r}.")
    return getattr(importlib.import_module(module_name), attribute)


def parse_options(
    options_class: type | None,
    kwargs: Mapping[str, Any],
    *,
    what: str,
    keyword: str,
    none_hint: str = "",
) -> Any:
    """``kwargs`` as ``options_class`` (``None`` for an entry without options).

    Args:
        options_class: A dataclass whose ``__post_init__`` checks its values, or ``None``.
        kwargs: The keywords (plain data, e.g. parsed from JSON or a sweep file).
        what: The entry, for messages (``"the dp head"``).
        keyword: The config field the keywords came from (``"head_kwargs"``).
        none_hint: Appended to the message when an entry without options gets some.

    Raises:
        ValueError: For keys the options class does not know (the message lists the known
            ones), keywords given to an entry that takes none, or a value the class rejects.
    """
    if options_class is None:
        if kwargs:
            ending = f"; {none_hint}" if none_hint else "."
            raise ValueError(
                f"{what[:1].upper()}{what[1:]} takes no {keyword} (got {sorted(kwargs)}){ending}"
            )
        return None
    known = [f.name for f in dataclasses.fields(options_class) if f.init]
    unknown = sorted(set(kwargs) - set(known))
    if unknown:
        raise ValueError(f"Unknown {keyword} {unknown} for {what}; known: {known}.")
    try:
        return options_class(**kwargs)
    except TypeError as error:
        raise ValueError(f"Bad {keyword} for {what}: {error}") from error


def register_class(path: str, name: str | None = None) -> str:
    """Registers the class at ``path`` (``"module:Class"``) under ``name`` (default: ``Class``).

    Registering the same path under the same name again does nothing.

    Returns:
        The registered name.

    Raises:
        ValueError: For a malformed path, or a name already registered for another path.

    Example:
        >>> register_class("transmask_gym.masking:TransMask")
        'TransMask'
    """
    module_name, sep, attribute = path.partition(":")
    if not sep or not module_name or not attribute:
        raise ValueError(f"Expected a 'module:Class' path, got {path!r}.")
    name = attribute.rpartition(".")[2] if name is None else name
    known = CLASSES.get(name)
    if known is not None and known != path:
        raise ValueError(
            f"The class name {name!r} is registered for {known!r} already; register {path!r} "
            "under another name (register_class(path, name=...))."
        )
    CLASSES[name] = path
    return name


def class_name(cls: type) -> str:
    """The registered name of ``cls`` (what a saved policy's JSON names it by).

    Raises:
        ValueError: If ``cls`` is not registered; the message says how to register it.

    Example:
        >>> import torch
        >>> class_name(torch.nn.ReLU)
        'ReLU'
    """
    for name, path in CLASSES.items():
        if path.rpartition(":")[2].rpartition(".")[2] != cls.__name__:
            continue  # resolve only the candidates: nothing else is imported
        try:
            if resolve(path) is cls:
                return name
        except ImportError:  # pragma: no cover - an optional dependency is missing
            continue
    raise ValueError(
        f"{cls.__module__}.{cls.__qualname__} is not a registered class, so a policy that uses "
        "it cannot be saved as JSON. Register it: register_method / register_head do it for "
        "their classes, transmask_gym.registries.register_class for any other."
    )


def registered_class(name: str, base: type | None = None) -> type:
    """The class registered as ``name`` (checked to subclass ``base``, if given).

    Raises:
        ValueError: For an unregistered name (the message lists the known ones) or a class
            that is not a ``base``.
    """
    if not isinstance(name, str) or name not in CLASSES:
        raise ValueError(
            f"{name!r} is not a registered class name; known: {sorted(CLASSES)}. A saved policy "
            "names its classes by these names: import the package that registers a plug-in's "
            "method or head first (register_method / register_head register their classes)."
        )
    cls = resolve(CLASSES[name])
    if not isinstance(cls, type) or (base is not None and not issubclass(cls, base)):
        expected = "a class" if base is None else f"a subclass of {base.__name__}"
        raise ValueError(f"The class registered as {name!r} is not {expected}.")
    return cls


Spec = TypeVar("Spec")


def register_spec(
    table: dict[str, Spec],
    spec_type: type[Spec],
    spec: Spec | str,
    fields: Mapping[str, Any],
    *,
    replace: bool,
    kind: str,
    class_paths: Callable[[Spec], Iterable[str | None]] = lambda spec: (),
) -> Spec:
    """Adds ``spec`` to ``table`` (a registry of named, frozen spec dataclasses); returns it.

    Args:
        table: The registry (name to spec).
        spec_type: Its spec dataclass (with a ``name`` field).
        spec: A ``spec_type`` instance, or the name with ``fields`` the other attributes.
        fields: ``spec_type`` attributes when ``spec`` is a name (empty otherwise).
        replace: Replace an entry already registered under the name.
        kind: What the registry holds, for messages (``"method"``, ``"head"``).
        class_paths: The ``"module:Class"`` paths of a spec that saved policies will name;
            each is registered with :func:`register_class` unless it is already.

    Raises:
        ValueError: For a name already taken by another spec, or fields beside a spec.
        TypeError: When ``spec`` is neither a ``spec_type`` nor a name.
    """
    what = spec_type.__name__
    if isinstance(spec, str):
        spec = cast(Any, spec_type)(name=spec, **fields)
    elif fields:
        raise ValueError(f"Pass either a {what} or a name with fields, not both: {dict(fields)}.")
    if not isinstance(spec, spec_type):
        raise TypeError(f"Expected a {what} or a name, actual type: {type(spec).__name__}.")
    name = str(cast(Any, spec).name)
    if name in table and not replace and table[name] != spec:
        raise ValueError(
            f"A {kind} called {name!r} is registered already; pick another name or pass "
            "replace=True."
        )
    for path in class_paths(spec):
        if path is not None and path not in CLASSES.values():
            register_class(path, name=path)
    table[name] = spec
    return spec
