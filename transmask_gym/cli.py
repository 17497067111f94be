"""The ``transmask-gym`` command: subcommands generated from config dataclasses.

- :class:`Command`: one subcommand: its config dataclasses, the function it runs, a help line.
- :data:`COMMANDS`: subcommand name to :class:`Command` (``collect``, ``export``, ``train``,
  ``evaluate``, ``demo``, ``rl``, ``sweep``, ``report``); add an entry (or call
  :func:`register_command`) for a new subcommand.
- :func:`add_dataclass_arguments` / :func:`configs_from_namespace`: a dataclass's fields as
  options (``n_demos`` -> ``--n-demos``; help from ``field(metadata={"help": ...})``).
- :func:`build_parser`, :func:`main`.
- :func:`sweep_main` / :func:`report_main`: ``transmask-gym sweep`` / ``report`` from Python
  (``argv`` without the subcommand's name).

User errors (an unknown scene or method, a damaged demo file, a policy that does not fit the
scene) print one line and exit with status 2; ``--debug`` shows the traceback instead.

Example:
    >>> parser = build_parser()
    >>> namespace = parser.parse_args(["collect", "--n-demos", "3", "--no-progress"])
    >>> (config,) = configs_from_namespace(COMMANDS["collect"].configs, namespace)
    >>> config.n_demos, config.progress
    (3, False)
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import types
import typing
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from transmask_gym.atomic import atomic_write_json
from transmask_gym.data import (
    CollectConfig,
    CollectionError,
    DemoFileError,
    SceneConfig,
    load_demoset,
    load_or_collect,
)
from transmask_gym.lerobot import LeRobotSource
from transmask_gym.lerobot.commands import ExportTarget, episode_length_needed, run_export
from transmask_gym.noise import route_warnings_to_logging, show_library_noise
from transmask_gym.rl import RLConfig
from transmask_gym.rl.commands import RLOutput, run_rl_command
from transmask_gym.sweep.commands import ReportArgs, SweepArgs, run_report_args, run_sweep_args
from transmask_gym.training import (
    EvalConfig,
    TrainConfig,
    TrainedPolicy,
    evaluate_splits,
    mask_summary,
    train_policy,
)
from transmask_gym.training.demo import DemoConfig, run_demo
from transmask_gym.training.evaluate import pin_visual_weights
from transmask_gym.training.methods import get_method, methods_help

__all__ = [
    "COMMANDS",
    "Command",
    "DemoConfig",
    "EvaluateTarget",
    "TrainOutput",
    "UserError",
    "add_dataclass_arguments",
    "build_parser",
    "configs_from_namespace",
    "main",
    "register_command",
    "report_main",
    "sweep_main",
]

UserError = (ValueError, KeyError, FileNotFoundError, DemoFileError, CollectionError)
"""Exceptions reported as a one-line message and exit status 2."""


@dataclass(frozen=True)
class Command:
    """One subcommand.

    Attributes:
        configs: Config dataclasses whose fields become options; a field name shared by two
            configs is one option that fills both.
        run: Called with one instance of each config, in order; returns an exit status.
        help: One line for ``transmask-gym --help``.
        epilog: Returns text shown after the options in ``transmask-gym NAME --help`` (e.g.
            the registry's methods, one per line), or ``None``.
    """

    configs: tuple[type, ...]
    run: Callable[..., int]
    help: str
    epilog: Callable[[], str] | None = None


# --- dataclass -> argparse --------------------------------------------------------------------


def _unwrap_optional(annotation: Any) -> tuple[Any, bool]:
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        args = [arg for arg in typing.get_args(annotation) if arg is not type(None)]
        if len(args) == 1:
            return args[0], True
    return annotation, False


def _json_object(text: str) -> dict[str, Any]:
    try:
        value = json.loads(text)
    except json.JSONDecodeError as error:
        raise argparse.ArgumentTypeError(f"not a JSON object: {error}") from error
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError(f"not a JSON object: {text!r}")
    return value


def _option_kwargs(annotation: Any, default: Any) -> dict[str, Any]:
    """``add_argument`` keywords for a field's type."""
    inner, optional = _unwrap_optional(annotation)
    origin = typing.get_origin(inner)
    if inner is bool:
        return {"action": argparse.BooleanOptionalAction}
    if origin is tuple or origin is list:
        item = typing.get_args(inner)[0] if typing.get_args(inner) else str
        # Repeating the option adds to the list (``--set a --set b`` is ``--set a b``).
        return {"nargs": "+", "action": "extend", "type": item, "metavar": item.__name__.upper()}
    if origin is dict or inner is dict:
        return {"type": _json_object, "metavar": "JSON"}
    if inner in (int, float, str):
        return {"type": inner, "metavar": inner.__name__.upper() + ("|None" if optional else "")}
    raise TypeError(f"No command-line form for a field of type {annotation!r}.")


def _default_of(spec: dataclasses.Field[Any]) -> Any:
    if spec.default is not dataclasses.MISSING:
        return spec.default
    if spec.default_factory is not dataclasses.MISSING:
        return spec.default_factory()
    return None


def add_dataclass_arguments(
    parser: argparse.ArgumentParser, config_class: type, seen: set[str] | None = None
) -> None:
    """Adds one option per field of ``config_class`` (skipping names in ``seen``).

    Args:
        parser: The (sub)parser.
        config_class: A dataclass whose fields all have defaults.
        seen: Field names already added by another config of the same command; updated.
    """
    seen = set() if seen is None else seen
    hints = typing.get_type_hints(config_class)
    group = parser.add_argument_group(config_class.__name__)
    for spec in dataclasses.fields(config_class):
        if spec.name in seen or not spec.init:
            continue
        seen.add(spec.name)
        default = _default_of(spec)
        shown = " ".join(map(str, default)) if isinstance(default, (tuple, list)) else default
        if isinstance(default, dict):
            shown = json.dumps(default)
        help_text = spec.metadata.get("help", "")
        if spec.metadata.get("positional"):  # e.g. the FILE of `sweep FILE`
            kwargs = _option_kwargs(hints[spec.name], default)
            kwargs["metavar"] = spec.name.upper()
            group.add_argument(spec.name, help=help_text, **kwargs)
            continue
        group.add_argument(
            f"--{spec.name.replace('_', '-')}",
            dest=spec.name,
            default=argparse.SUPPRESS,
            help=f"{help_text} (default: {shown})",
            **_option_kwargs(hints[spec.name], default),
        )


def configs_from_namespace(
    config_classes: Sequence[type], namespace: argparse.Namespace
) -> list[Any]:
    """Builds one instance of each config class from the parsed options (defaults elsewhere)."""
    given = vars(namespace)
    configs = []
    for config_class in config_classes:
        names = {spec.name for spec in dataclasses.fields(config_class) if spec.init}
        kwargs = {name: given[name] for name in names if name in given}
        configs.append(config_class(**kwargs))
    return configs


# --- the subcommands --------------------------------------------------------------------------


@dataclass
class TrainOutput:
    """Where ``train`` reads demonstrations from and writes the policy to.

    Attributes:
        out: The run directory for the policy, its curve and checkpoints.
        demos: A demonstration directory to train on instead of the cache's.
    """

    out: str = field(default="results/train", metadata={"help": "Run directory for the policy."})
    demos: str | None = field(
        default=None,
        metadata={"help": "Train on this demonstration directory instead of collecting/caching."},
    )


@dataclass
class EvaluateTarget:
    """What ``evaluate`` evaluates, on which scene, and where the results go.

    Attributes:
        policy: A run directory written by ``transmask-gym train``.
        scene: Scene id (default: the one the policy was trained on).
        distractors: Number of distractors (default: the policy's).
        out: Results JSON path (default: ``<policy>/evaluation.json``).
    """

    policy: str = field(default="results/train", metadata={"help": "Run directory of the policy."})
    scene: str | None = field(default=None, metadata={"help": "Scene id (default: the policy's)."})
    distractors: int | None = field(
        default=None, metadata={"help": "Number of distractors (default: the policy's)."}
    )
    out: str | None = field(
        default=None, metadata={"help": "Results JSON (default: <policy>/evaluation.json)."}
    )


def _run_collect(config: CollectConfig) -> int:
    demos, hit = load_or_collect(config)
    source = "cache hit" if hit else "collected"
    print(
        f"{source}: {demos.manifest['n_demos']} demos of {demos.manifest['scene']} "
        f"({demos.manifest['discarded']} of {demos.manifest['attempts']} episodes discarded, "
        f"{demos.n_transitions} transitions) in {demos.path}"
    )
    return 0


def _run_train(
    collect: CollectConfig, train: TrainConfig, output: TrainOutput, source: LeRobotSource
) -> int:
    default_mix = get_method(train.method).table_mix
    if collect.table_mix is None and default_mix:  # VINN / CLASS: the ID and the OOD table
        collect = dataclasses.replace(collect, table_mix=tuple(default_mix))
    if source.dataset and output.demos:
        raise ValueError("Give either --dataset (a LeRobot dataset) or --demos, not both.")
    if source.dataset:
        demos = source.load(episode_length_needed(train.head, train.head_kwargs))
    else:
        demos = load_demoset(output.demos) if output.demos else load_or_collect(collect)[0]
    trained = train_policy(train, demos, output.out)
    print(
        f"trained {train.method} ({train.head} head) for {train.epochs} epochs on "
        f"{demos.manifest['n_demos']} demos "
        f"(final loss {trained.metadata['final_loss']:.4g}) -> {output.out}"
    )
    return 0


def _run_evaluate(target: EvaluateTarget, evaluation: EvalConfig) -> int:
    trained = TrainedPolicy.load(target.policy)
    keywords = {k: v for k, v in trained.metadata["keywords"].items() if k != "split"}
    base = {
        name: keywords.pop(name)
        for name in ("distractors", "obs_mode", "lookalike")
        if name in keywords
    }
    if target.distractors is not None:
        base["distractors"] = target.distractors
    scene = SceneConfig(
        scene=target.scene or trained.metadata["scene"], scene_kwargs=keywords, **base
    )
    scene = pin_visual_weights(scene, trained.metadata.get("visual"))
    splits = evaluate_splits(
        trained.policy,
        scene,
        evaluation.splits,
        evaluation.n_rollouts,
        seed=evaluation.eval_seed,
        n_envs=evaluation.n_envs,
        vec_env=evaluation.vec_env,
        progress=evaluation.progress,
    )
    summary = mask_summary(trained.policy, trained.layout)
    result = {
        "policy": target.policy,
        "method": trained.method,
        "head": trained.metadata["config"].get("head", "mlp"),
        "scene": dataclasses.asdict(scene),
        "evaluation": dataclasses.asdict(evaluation),
        "splits": splits,
        **(
            summary
            or {"importance": None, "auroc": None, "auroc_undefined": None, "collapse": None}
        ),
    }
    out = Path(target.out) if target.out else Path(target.policy) / "evaluation.json"
    atomic_write_json(out, result)
    for split, numbers in splits.items():
        print(
            f"{split}: {numbers['successes']}/{numbers['episodes']} = {numbers['success_rate']:.2f}"
        )
    print(f"results -> {out}")
    return 0


def _run_demo(config: DemoConfig) -> int:
    run_demo(config)
    return 0


COMMANDS: dict[str, Command] = {
    "collect": Command(
        (CollectConfig,), _run_collect, "Collect (or load from the cache) expert demonstrations."
    ),
    "export": Command(
        (CollectConfig, ExportTarget),
        run_export,
        "Write (cached) demonstrations as a LeRobotDataset v3.0 directory (--format lerobot).",
    ),
    "train": Command(
        (CollectConfig, TrainConfig, TrainOutput, LeRobotSource),
        _run_train,
        "Train a policy on (cached) demonstrations or a LeRobot dataset (--dataset DIR).",
        epilog=lambda: f"methods (--method; options: --method-kwargs JSON):\n{methods_help()}",
    ),
    "evaluate": Command(
        (EvaluateTarget, EvalConfig),
        _run_evaluate,
        "Success rate of a trained policy on the ID and OOD splits.",
    ),
    "demo": Command(
        (DemoConfig,),
        _run_demo,
        "Collect, train BC and TransMASK, evaluate on ID and OOD, print the table, draw the mask.",
    ),
    "rl": Command(
        (SceneConfig, RLConfig, EvalConfig, RLOutput),
        run_rl_command,
        "Train SB3 PPO / SAC / TD3 with TransMask or flatten; warm start from a BC mask.",
    ),
    "sweep": Command(
        (SweepArgs,),
        run_sweep_args,
        "Run a YAML grid of experiments (resumable; local processes or a Ray cluster).",
    ),
    "report": Command(
        (ReportArgs,),
        run_report_args,
        "CSV, Table-1-style Markdown, ANOVA and figures of a sweep directory.",
    ),
}


def register_command(name: str, command: Command) -> None:
    """Adds a subcommand (e.g. ``sweep``); a name already taken raises ``ValueError``."""
    if name in COMMANDS:
        raise ValueError(f"A subcommand {name!r} exists already; known: {sorted(COMMANDS)}.")
    COMMANDS[name] = command


def build_parser() -> argparse.ArgumentParser:
    """The ``transmask-gym`` parser with one subparser per entry of :data:`COMMANDS`."""
    parser = argparse.ArgumentParser(
        prog="transmask-gym",
        description="TransMASK on Meta-World and robosuite: demonstrations, BC, evaluation.",
    )
    parser.add_argument("--debug", action="store_true", help="Show tracebacks of errors.")
    parser.add_argument(
        "--verbose",
        action="store_true",
        help="Also show the simulators' known noise (robosuite's import warnings, Meta-World's "
        "saturation warnings), which is filtered otherwise.",
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, command in COMMANDS.items():
        subparser = subparsers.add_parser(
            name,
            help=command.help,
            description=command.help,
            epilog=command.epilog() if command.epilog else None,
            formatter_class=argparse.RawDescriptionHelpFormatter,
        )
        seen: set[str] = set()
        for config_class in command.configs:
            add_dataclass_arguments(subparser, config_class, seen)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Runs ``transmask-gym``; returns the exit status (2 for a user error, after one line)."""
    parser = build_parser()
    namespace = parser.parse_args(argv)
    if namespace.verbose:
        show_library_noise()
    command = COMMANDS[namespace.command]
    try:
        configs = configs_from_namespace(command.configs, namespace)
        with route_warnings_to_logging():
            return int(command.run(*configs))
    except UserError as error:
        if namespace.debug:
            raise
        message = error.args[0] if isinstance(error, KeyError) and error.args else error
        print(f"transmask-gym {namespace.command}: error: {message}", file=sys.stderr)
        raise SystemExit(2) from None


def sweep_main(argv: Sequence[str] = ()) -> int:
    """``transmask-gym sweep ARGV...``; returns the exit status."""
    return main(["sweep", *argv])


def report_main(argv: Sequence[str] = ()) -> int:
    """``transmask-gym report ARGV...``; returns the exit status."""
    return main(["report", *argv])


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
