"""The ``rl`` section of a sweep file: RL cells on the grid's scenes, and their warm starts.

- :class:`RLSpec`: algorithms x seeds x methods (each method's :class:`~transmask_gym.rl.RLConfig`
  fields), the shared RL settings and the evaluation's :class:`~transmask_gym.training.EvalConfig`
  fields.
- :class:`WarmStartRef`: a masked BC cell of the same sweep an RL method starts from.
- :func:`parse_rl`: the ``rl`` mapping -> :class:`RLSpec`, checked against the grid.

A ``warm_start`` is a BC run directory (a string) or a BC cell of this sweep: ``{method: M}``
plus, where the grid has several, ``head``, ``n_demos`` and ``seed`` (default: the RL cell's own
seed); the cell of the same scene and state is meant.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

from transmask_gym.rl.algorithms import ALGORITHMS
from transmask_gym.sweep.grid import GridSpec
from transmask_gym.sweep.schema import (
    SweepSpecError,
    check_int,
    check_keys,
    check_list,
    check_str,
    eval_fields_of,
    name_in,
    rl_fields_of,
)
from transmask_gym.training.methods import get_method

__all__ = ["RLSpec", "WarmStartRef", "parse_rl"]


@dataclass(frozen=True)
class WarmStartRef:
    """A BC cell of the same sweep (same scene and state) whose mask an RL method starts from.

    Attributes:
        method: The BC cell's method (a masked one).
        head: Its head.
        n_demos: Its demo count.
        seed: Its seed; ``None``: the RL cell's own seed.
    """

    method: str
    head: str
    n_demos: int
    seed: int | None = None


@dataclass(frozen=True)
class RLSpec:
    """The ``rl`` section: RL cells, one per scene x state x method x algorithm x seed.

    Attributes:
        algorithms: SB3 algorithm names (``sac``, ``td3``, ``ppo``).
        seeds: RL seeds.
        methods: Method name to its :class:`~transmask_gym.rl.RLConfig` fields (``extractor``,
            ``mask``, ...; without ``warm_start``).
        warm_starts: Method name to its warm start: a :class:`WarmStartRef` or a run directory.
        settings: :class:`~transmask_gym.rl.RLConfig` fields every RL cell shares.
        evaluation: :class:`~transmask_gym.training.EvalConfig` fields (``eval_seed``,
            ``n_envs``, ``vec_env``); rollouts and splits are the sweep's.
    """

    algorithms: tuple[str, ...]
    seeds: tuple[int, ...]
    methods: Mapping[str, Mapping[str, Any]]
    warm_starts: Mapping[str, WarmStartRef | str] = field(default_factory=dict)
    settings: Mapping[str, Any] = field(default_factory=dict)
    evaluation: Mapping[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """The ``rl`` section as :func:`parse_sweep` reads it."""
        methods = {}
        for name, fields in self.methods.items():
            methods[name] = dict(fields)
            warm = self.warm_starts.get(name)
            if isinstance(warm, WarmStartRef):
                methods[name]["warm_start"] = {
                    k: v for k, v in asdict(warm).items() if v is not None
                }
            elif warm is not None:
                methods[name]["warm_start"] = warm
        return {
            "algorithms": list(self.algorithms),
            "seeds": list(self.seeds),
            "methods": methods,
            "settings": dict(self.settings),
            "evaluation": dict(self.evaluation),
        }


def _unique_rl_value(values: Sequence[Any], key: str, path: str) -> Any:
    if len(values) > 1:
        raise SweepSpecError(
            f"{path}.{key}: the grid has several ({list(values)}); say which BC cell to start from."
        )
    return values[0]


def _parse_warm_start(value: Any, path: str, grid: GridSpec, seeds: Sequence[int]) -> Any:
    """A run directory (string) or a :class:`WarmStartRef` to a masked BC cell of the grid."""
    if isinstance(value, str):
        return check_str(value, path)
    check_keys(value, path, ("method",), ("head", "n_demos", "seed"))
    method = name_in(lambda: grid.methods, "BC method of grid.methods")(
        value["method"], f"{path}.method"
    )
    if not get_method(method).masked:
        raise SweepSpecError(
            f"{path}.method: {method!r} has no mask to start from; name a TransMask method."
        )
    head = value["head"] if "head" in value else _unique_rl_value(grid.heads, "head", path)
    name_in(lambda: grid.heads, "head of grid.heads")(head, f"{path}.head")
    n_demos = (
        value["n_demos"] if "n_demos" in value else _unique_rl_value(grid.n_demos, "n_demos", path)
    )
    if n_demos not in grid.n_demos:
        raise SweepSpecError(f"{path}.n_demos: {n_demos!r} is not in grid.n_demos {grid.n_demos}.")
    seed = value.get("seed")
    if seed is None:
        missing = [s for s in seeds if s not in grid.seeds]
        if missing:
            raise SweepSpecError(
                f"{path}: RL seeds {missing} have no BC cell of the same seed (grid.seeds "
                f"{list(grid.seeds)}); set {path}.seed to the BC seed to start from."
            )
    elif check_int(seed, f"{path}.seed", 0) not in grid.seeds:
        raise SweepSpecError(f"{path}.seed: {seed} is not in grid.seeds {list(grid.seeds)}.")
    return WarmStartRef(method=method, head=str(head), n_demos=int(n_demos), seed=seed)


def parse_rl(data: Any, path: str, grid: GridSpec) -> RLSpec:
    """The ``rl`` mapping at key path ``path``, validated against ``grid``.

    Raises:
        SweepSpecError: For a bad key or name, or a warm start no BC cell of the grid matches.
    """
    check_keys(data, path, ("algorithms", "seeds", "methods"), ("settings", "evaluation"))
    algorithms = check_list(
        data["algorithms"], f"{path}.algorithms", name_in(lambda: sorted(ALGORITHMS), "algorithm")
    )
    seeds = check_list(data["seeds"], f"{path}.seeds", lambda v, p: check_int(v, p, 0))
    methods_data = data["methods"]
    if not isinstance(methods_data, Mapping) or not methods_data:
        raise SweepSpecError(
            f"{path}.methods: expected a non-empty mapping of method name to RLConfig fields, "
            "e.g. {flatten: {extractor: flatten}}."
        )
    methods: dict[str, dict[str, Any]] = {}
    warm_starts: dict[str, WarmStartRef | str] = {}
    for name, fields in methods_data.items():
        where = f"{path}.methods.{name}"
        if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.-]*", name):
            raise SweepSpecError(
                f"{where}: a method name must be letters, digits, '_', '.' or '-' (it names the "
                "cell's directory)."
            )
        fields = dict(fields or {})
        if "warm_start" in fields:
            warm_starts[name] = _parse_warm_start(
                fields.pop("warm_start"), f"{where}.warm_start", grid, seeds
            )
        methods[name] = rl_fields_of(fields, where)
    return RLSpec(
        algorithms=algorithms,
        seeds=seeds,
        methods=methods,
        warm_starts=warm_starts,
        settings=rl_fields_of(data.get("settings", {}), f"{path}.settings"),
        evaluation=eval_fields_of(data.get("evaluation", {}), f"{path}.evaluation"),
    )
