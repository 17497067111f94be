"""The heads registry: a head name to how its policy is built, trained, saved / loaded and acts.

- :class:`HeadSpec`: one head (plain data: ``"module:attribute"`` paths, imported lazily).
- :data:`HEADS`: ``mlp`` (tanh-bounded MLP, trained by imitation's ``bc.BC``) and ``dp``
  (a diffusion policy over action chunks, with its own training loop).
- :func:`get_head` / :func:`check_head`: look a name up; an unknown name lists the known ones.
- :func:`register_head`: adds a head from any package (no edit of this one needed).

A head consumes ``z`` from any features extractor (the method's) and never knows which method
made it; the pipeline (training, evaluation, the experiment cell, the CLI) asks this registry and
never branches on a head's name. Every head's policy is an SB3 ``BasePolicy`` with ``predict``,
``save`` and a ``load`` class method; the evaluator passes SB3's ``episode_start`` to
``predict``, so a head that keeps state per environment forgets it there (stateless heads ignore
it).

The trainers live in :mod:`transmask_gym.training` (a room above this one), so they are named by
path and imported only when used.

Example:
    >>> sorted(HEADS)
    ['dp', 'mlp']
    >>> get_head("dp").options_class().__name__
    'DiffusionConfig'
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from transmask_gym.registries import parse_options, register_spec, resolve

__all__ = ["HEADS", "HeadSpec", "check_head", "get_head", "register_head"]


@dataclass(frozen=True)
class HeadSpec:
    """One policy head.

    Attributes:
        name: Registry name (``--head``).
        policy: ``"module:Class"`` of the policy; ``Class.load(path, device=...)`` reads what
            ``policy.save(path)`` wrote and refuses another head's checkpoint.
        build: ``"module:function"``: ``build(extractor_class, extractor_kwargs,
            observation_space, action_space, options)`` returns the untrained policy.
        trainer: ``"module:function"``: ``train(config, demos, out_dir)`` returns a
            ``TrainedPolicy`` (``config`` is a ``TrainConfig``).
        options: ``"module:Class"`` of the dataclass that ``head_kwargs`` must fit, or ``None``
            when the head takes its options from ``TrainConfig``'s own fields.
        acts: How the policy acts, one line (for ``--help`` and reports).
        description: One line.
        validation_search: Whether the validation search
            (:mod:`~transmask_gym.training.tune`, which scores the single-step action the
            policy's ``_predict`` returns against held-out expert actions) measures this head:
            true for a head that acts one step from one observation.
    """

    name: str
    policy: str
    build: str
    trainer: str
    options: str | None = None
    acts: str = ""
    description: str = ""
    validation_search: bool = False

    def policy_class(self) -> Any:
        """Imports and returns the policy class."""
        return resolve(self.policy)

    def builder(self) -> Callable[..., Any]:
        """Imports and returns the build function."""
        builder: Callable[..., Any] = resolve(self.build)
        return builder

    def train_function(self) -> Callable[..., Any]:
        """Imports and returns the training function."""
        trainer: Callable[..., Any] = resolve(self.trainer)
        return trainer

    def options_class(self) -> type | None:
        """Imports and returns the options dataclass, or ``None``."""
        return None if self.options is None else resolve(self.options)

    def parse_options(self, head_kwargs: Mapping[str, Any]) -> Any:
        """``head_kwargs`` as the head's options dataclass (``None`` for a head without one).

        Raises:
            ValueError: For keywords the head does not know (the message lists the known ones),
                or keywords given to a head that takes none.
        """
        return parse_options(
            self.options_class(),
            head_kwargs,
            what=f"the {self.name} head",
            keyword="head_kwargs",
            none_hint="set its options through the config's own fields (e.g. net_arch).",
        )


HEADS: dict[str, HeadSpec] = {
    "mlp": HeadSpec(
        name="mlp",
        policy="transmask_gym.policies.mlp:TanhActorCriticPolicy",
        build="transmask_gym.policies.mlp:build_mlp_policy",
        trainer="transmask_gym.training.bc_train:train_bc",
        acts="one tanh-bounded action per step from z_t (stateless)",
        validation_search=True,
        description="MLP head (SB3 ActorCriticPolicy, tanh output) trained by imitation's bc.BC",
    ),
    "dp": HeadSpec(
        name="dp",
        policy="transmask_gym.policies.diffusion.policy:DiffusionPolicy",
        build="transmask_gym.policies.diffusion.policy:build_diffusion_policy",
        trainer="transmask_gym.training.dp_train:train_diffusion",
        options="transmask_gym.policies.diffusion.config:DiffusionConfig",
        acts="DDIM-denoised action chunks from a short history of z_t, executed open-loop",
        description="diffusion policy (1-D conditional U-Net over action chunks, DDPM / DDIM)",
    ),
}


def register_head(spec: HeadSpec | str, /, *, replace: bool = False, **fields: Any) -> HeadSpec:
    """Registers a head, so ``--head NAME``, sweeps and saved policies know it.

    Use it from your own package: ``policy``, ``build``, ``trainer`` and ``options`` are
    ``"module:attribute"`` paths into it, imported when the head is used. The policy class
    should mix in :class:`~transmask_gym.policies.checkpoint.HeadCheckpointMixin` (with its
    ``head_name``) so run directories save and load it without pickle.

    Args:
        spec: A :class:`HeadSpec`, or the head's name with ``fields`` the other attributes.
        replace: Replace a head already registered under the name (otherwise an error).
        **fields: :class:`HeadSpec` attributes when ``spec`` is a name.

    Returns:
        The registered spec.

    Raises:
        ValueError: For a name already taken, a malformed path, or fields beside a spec.
    """
    return register_spec(
        HEADS,
        HeadSpec,
        spec,
        fields,
        replace=replace,
        kind="head",
        class_paths=lambda head: (head.policy,),
    )


def get_head(name: str) -> HeadSpec:
    """The head called ``name``.

    Raises:
        ValueError: For an unknown name; the message lists the known ones.
    """
    check_head(name)
    return HEADS[name]


def check_head(head: str) -> None:
    """Raises ``ValueError`` listing the known heads when ``head`` is not one of them."""
    if head not in HEADS:
        raise ValueError(f"Unknown head {head!r}; known heads: {sorted(HEADS)}.")
