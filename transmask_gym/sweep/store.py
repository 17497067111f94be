"""The tracked results store: one compact JSON record per finished cell, kept in the repository.

- :func:`init_store` / :func:`is_store`: a store directory (``store.json`` names its sweep).
- :func:`make_record` / :func:`write_record`: a cell's ``result.json`` -> its compact record
  (config, config hash, commit, package versions, machine, per-episode outcomes of every split,
  importance, timings, the fingerprints of the code that ran it; no policies, no images).
- :func:`record_status`: whether a cell's record is done, stale (its code or the benchmark
  version changed since), corrupt or missing.
- :func:`code_fingerprints`: per module of this package, a hash of its code without docstrings.
- :func:`result_code_origin`: a hash of a commit's result-bearing files (commits that share it
  ran the same code).
- :data:`BENCHMARK_VERSION`, :data:`RECORD_FORMAT`, :data:`STORE_FILE`.

A store looks like this (``benchmarks/results/<sweep>/`` in the repository)::

    store.json              {"format": 1, "sweep": {...the sweep file, parsed...}}
    cells/<cell_id>.json    one record per finished cell
    claims/<cell_id>.claim  while a cell runs: who runs it (not tracked; see sweep.claims)

A record is stale, and reported as such instead of being mixed into tables, when the code of a
module the cell's process had loaded has changed since (docstrings and comments do not count),
when :data:`BENCHMARK_VERSION` or the sweep file's ``version`` was raised, or when its record
format is older than :data:`RECORD_FORMAT`. ``transmask-gym sweep`` runs stale cells again.

Example:
    >>> outcomes = [{"seed": 7, "success": True, "steps": 31}, {"seed": 8, "success": False,
    ...             "steps": 150}]
    >>> compact_outcomes(outcomes)
    {'seeds': [7, 8], 'success': [1, 0], 'steps': [31, 150]}
"""

from __future__ import annotations

import ast
import functools
import hashlib
import json
import os
import platform
import subprocess
import sys
import time
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from transmask_gym.atomic import atomic_write_text
from transmask_gym.data.storage import DemoFileError, read_manifest
from transmask_gym.layout import StateLayout
from transmask_gym.sweep.cells import (
    CellState,
    CellStatus,
    SweepCell,
    read_json,
    validate_result,
)
from transmask_gym.sweep.spec import SweepSpec, expand_cells, parse_sweep

__all__ = [
    "BENCHMARK_VERSION",
    "CLAIMS_DIR",
    "RECORDS_DIR",
    "RECORD_FORMAT",
    "STORE_FILE",
    "checkout_commit",
    "code_fingerprints",
    "compact_json",
    "compact_outcomes",
    "config_hash",
    "init_store",
    "is_store",
    "make_record",
    "read_store_spec",
    "record_path",
    "record_status",
    "result_code_origin",
    "write_record",
]

STORE_FILE = "store.json"
RECORDS_DIR = "cells"
CLAIMS_DIR = "claims"
RECORD_FORMAT = 1
BENCHMARK_VERSION = 1
"""Raise this when a change alters what every cell measures without touching a module's code
(e.g. a data file such as the scenes' coverage); every record then reads as stale."""

_PACKAGE = "transmask_gym"
# Modules that orchestrate, print or report but never change a cell's numbers.
_NOT_RESULT_CODE = (f"{_PACKAGE}.sweep", f"{_PACKAGE}.cli", f"{_PACKAGE}.progress")
_DROPPED_DEMO_KEYS = ("path",)
_KEPT_RESULT_KEYS = (
    "config",
    "splits",
    "expert",
    "importance",
    "auroc",
    "auroc_undefined",
    "informative",
    "collapse",
    "demos",
    "train",
    "tuning",
    "visual",
    "versions",
    "wall_time_s",
)


def is_store(directory: str | Path) -> bool:
    """Whether ``directory`` is a results store (it holds ``store.json``)."""
    return (Path(directory) / STORE_FILE).is_file()


def init_store(directory: str | Path, spec: SweepSpec, replace_grid: bool = False) -> Path:
    """Creates (or updates) the store of ``spec`` in ``directory``; returns its records folder.

    ``store.json`` names the sweep whose grid the tables are built over. It is written when
    missing, and replaced when ``spec``'s grid holds every cell of the stored one (a grid that
    grew); a run on a narrower grid (``--set 'grid.seeds=[0]'``) keeps the wider one, unless
    ``replace_grid`` (a sweep file that dropped cells for good: their records stay in the
    records folder, outside every table).
    """
    directory = Path(directory)
    (directory / RECORDS_DIR).mkdir(parents=True, exist_ok=True)
    if is_store(directory) and not replace_grid:
        try:
            stored = parse_sweep(read_store_spec(directory), source=str(directory))
        except ValueError:
            stored = None
        if stored is not None:
            old = {cell.cell_id for cell in expand_cells(stored)}
            if not old <= {cell.cell_id for cell in expand_cells(spec)}:
                return directory / RECORDS_DIR
    atomic_write_text(
        directory / STORE_FILE,
        compact_json({"format": RECORD_FORMAT, "sweep": spec.to_dict()}),
    )
    return directory / RECORDS_DIR


def read_store_spec(directory: str | Path) -> Mapping[str, Any]:
    """The parsed sweep mapping that ``store.json`` of ``directory`` holds.

    Raises:
        FileNotFoundError: When ``directory`` is not a store.
        ValueError: When ``store.json`` is not a store file.
    """
    path = Path(directory) / STORE_FILE
    if not path.is_file():
        raise FileNotFoundError(f"{directory} is not a results store: {STORE_FILE} is missing.")
    data = read_json(path)
    if not isinstance(data, Mapping) or not isinstance(data.get("sweep"), Mapping):
        raise ValueError(f"{path} is not a results store file: it has no 'sweep' object.")
    return data["sweep"]


def record_path(store: str | Path, cell_id: str) -> Path:
    """Where the record of ``cell_id`` lives in ``store``."""
    return Path(store) / RECORDS_DIR / f"{cell_id}.json"


# --------------------------------------------------------------------------- code fingerprints


def _module_file(module: str, root: Path) -> Path | None:
    """The source file of a module of this package, from its name (nothing is imported)."""
    parts = module.split(".")[1:]
    base = root.joinpath(*parts)
    for candidate in (base.with_suffix(".py"), base / "__init__.py"):
        if candidate.is_file():
            return candidate
    return None


def _strip_docstrings(tree: ast.AST) -> ast.AST:
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if (
            isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef))
            and isinstance(body, list)
            and body
            and isinstance(body[0], ast.Expr)
            and isinstance(body[0].value, ast.Constant)
            and isinstance(body[0].value.value, str)
        ):
            node.body = body[1:] or [ast.Pass()]
    return tree


def _fingerprint(path: Path) -> str:
    """12 hex digits of the module's syntax tree without docstrings (comments never enter it)."""
    return _fingerprint_of(path.read_text(), str(path))


@functools.lru_cache(maxsize=1024)
def _fingerprint_of(source: str, filename: str) -> str:
    # Cached on the source text: a store's records share their modules, so each unchanged module
    # is parsed once per process.
    tree = _strip_docstrings(ast.parse(source, filename=filename))
    return hashlib.sha256(ast.dump(tree).encode()).hexdigest()[:12]


def _package_root() -> Path:
    return Path(__file__).resolve().parents[1]


def code_fingerprints(modules: Iterable[str] | None = None) -> dict[str, str]:
    """Fingerprints of this package's result-bearing modules.

    Args:
        modules: Module names (``transmask_gym.masking.extractor``); ``None``: the ones loaded in
            this process. The sweep, CLI and progress modules are left out: they never change a
            cell's numbers.

    Returns:
        Module name to 12 hex digits; ``"missing"`` for a module whose source is gone.
    """
    names = sorted(m for m in sys.modules if m == _PACKAGE or m.startswith(_PACKAGE + "."))
    chosen = sorted(modules) if modules is not None else names
    root = _package_root()
    fingerprints = {}
    for name in chosen:
        if name == _PACKAGE or name.startswith(_NOT_RESULT_CODE):
            continue
        path = _module_file(name, root)
        fingerprints[name] = _fingerprint(path) if path is not None else "missing"
    return fingerprints


# --------------------------------------------------------------------------- records


def config_hash(config: Mapping[str, Any]) -> str:
    """16 hex digits of a cell's identifying config (keys sorted, JSON)."""
    text = json.dumps(config, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def compact_outcomes(outcomes: Iterable[Mapping[str, Any]]) -> dict[str, list[int]]:
    """Per-episode outcomes as three aligned lists (episode seed, success 0/1, steps).

    A successful episode ends at its first successful step, so its ``steps`` is the step at
    which it succeeded.
    """
    episodes = list(outcomes)
    return {
        "seeds": [int(e["seed"]) for e in episodes],
        "success": [int(bool(e["success"])) for e in episodes],
        "steps": [int(e["steps"]) for e in episodes],
    }


def _compact_split(scores: Mapping[str, Any]) -> dict[str, Any]:
    out = {key: value for key, value in scores.items() if key != "outcomes"}
    if isinstance(scores.get("outcomes"), list):
        out["episodes_detail"] = compact_outcomes(scores["outcomes"])
    return out


def _compact_splits(splits: Any) -> Any:
    if not isinstance(splits, Mapping):
        return splits
    return {str(split): _compact_split(scores) for split, scores in splits.items()}


def _git(*args: str, cwd: Path | None = None) -> str | None:
    try:
        completed = subprocess.run(
            ["git", *args],
            cwd=cwd or _package_root(),
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return completed.stdout.strip()


@functools.lru_cache(maxsize=256)
def result_code_origin(commit: str, repository: Path | None = None) -> str | None:
    """A short hash of the result-bearing files at ``commit``; ``None`` if git cannot say.

    ``repository``: a folder of the git repository (default: this package's checkout).

    The files are the package's (its data files included) and ``uv.lock``, without the
    modules that never change a cell's numbers (``sweep``, ``cli``, ``progress``). Two commits
    with the same hash ran the same code for every cell, so records produced at either are one
    origin (:func:`~transmask_gym.sweep.reproduce.reproduction_group`).
    """
    listing = _git(
        "ls-tree", "-r", "--full-tree", commit, "--", _PACKAGE, "uv.lock", cwd=repository
    )
    if not listing:
        return None
    skipped = tuple(name.replace(".", "/") for name in _NOT_RESULT_CODE)
    kept = [
        line for line in listing.splitlines() if not line.split("\t", 1)[-1].startswith(skipped)
    ]
    return hashlib.sha256("\n".join(kept).encode()).hexdigest()[:8]


def checkout_commit() -> dict[str, Any]:
    """The checkout's commit and whether result-bearing files differed from it."""
    commit = _git("rev-parse", "HEAD")
    if commit is None:
        return {"commit": None, "dirty": None}
    status = _git("status", "--porcelain", "--untracked-files=no", "--", _PACKAGE)
    return {"commit": commit, "dirty": bool(status)}


def _cpu_model() -> str | None:
    """The CPU's model name (Linux ``/proc/cpuinfo``), ``None`` where it cannot be read.

    torch's CPU kernels may round differently on another CPU model, so a record that does not
    reproduce on another machine can be told apart from one whose code changed.
    """
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as cpuinfo:
            for line in cpuinfo:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        return None
    return None


def _machine() -> dict[str, Any]:
    import torch

    return {
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "cpu_model": _cpu_model(),
        "cpu_count": os.cpu_count(),
        "torch_threads": torch.get_num_threads(),
        "cuda": torch.cuda.is_available(),
    }


def make_record(
    cell: SweepCell,
    result: Mapping[str, Any],
    *,
    sweep_version: int = 1,
    modules: Iterable[str] | None = None,
) -> dict[str, Any]:
    """The compact record of a finished cell.

    Args:
        cell: The cell.
        result: Its ``result.json`` (see :mod:`transmask_gym.training.experiment`).
        sweep_version: The sweep file's declared ``version``.
        modules: The modules the cell's process had loaded (``None``: this process's).

    Returns:
        The record: the result's keys the report reads (outcomes as aligned lists, no demo path),
        ``state_layout`` (:func:`layout_of_demos`) and ``record`` (format, versions,
        cell id, config hash, commit, machine, finish time, code fingerprints).
    """
    kept = {key: result[key] for key in _KEPT_RESULT_KEYS if key in result}
    kept["splits"] = _compact_splits(kept.get("splits"))
    if isinstance(kept.get("expert"), Mapping):
        kept["expert"] = _compact_splits(kept["expert"])
    if isinstance(kept.get("demos"), Mapping):
        demos = kept["demos"]
        kept["demos"] = {k: v for k, v in demos.items() if k not in _DROPPED_DEMO_KEYS}
        kept["state_layout"] = layout_of_demos(demos.get("path"))
    provenance = {
        "format": RECORD_FORMAT,
        "benchmark_version": BENCHMARK_VERSION,
        "sweep_version": sweep_version,
        "cell_id": cell.cell_id,
        "config_hash": config_hash(cell.config_fields()),
        **checkout_commit(),
        "machine": _machine(),
        "finished": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "code": code_fingerprints(modules),
    }
    return {"record": provenance, **kept}


def layout_of_demos(directory: str | Path | None) -> dict[str, Any] | None:
    """The state layout a cell trained on (``StateLayout.to_dict``), from its demos' manifest.

    Its groups' ``relevant`` flags are the ground truth, kept in the record so that a report
    can rank groups against it (e.g. the relevant boxes over the image features) without
    building the scene. ``None`` when the demonstration set is not on disk or its manifest has
    no layout.
    """
    if not directory:
        return None
    try:
        return StateLayout.from_dict(read_manifest(directory)["state_layout"]).to_dict()
    except (DemoFileError, ValueError, KeyError, TypeError):
        return None


def write_record(store: str | Path, record: Mapping[str, Any]) -> Path:
    """Writes a record into ``store`` atomically; returns its path."""
    path = record_path(store, str(record["record"]["cell_id"]))
    atomic_write_text(path, compact_json(record))
    return path


def _staleness(record: Mapping[str, Any], sweep_version: int) -> str:
    """Why a valid record no longer describes the current code ("" when it still does)."""
    provenance = record["record"]
    if int(provenance.get("format", 0)) < RECORD_FORMAT:
        return f"record format {provenance.get('format')}, now {RECORD_FORMAT}"
    if provenance.get("benchmark_version") != BENCHMARK_VERSION:
        return f"benchmark version {provenance.get('benchmark_version')}, now {BENCHMARK_VERSION}"
    if provenance.get("sweep_version", 1) != sweep_version:
        return f"sweep version {provenance.get('sweep_version', 1)}, now {sweep_version}"
    recorded = provenance.get("code")
    if not isinstance(recorded, Mapping):
        return "the record has no code fingerprints"
    current = code_fingerprints(recorded)
    changed = [name for name, digest in recorded.items() if current.get(name) != digest]
    if changed:
        shown = ", ".join(name.removeprefix(_PACKAGE + ".") for name in changed[:4])
        more = f" and {len(changed) - 4} more" if len(changed) > 4 else ""
        commit = str(provenance.get("commit") or "")[:10] or "an unknown commit"
        return f"code changed since {commit}: {shown}{more}"
    return ""


def record_status(
    cell: SweepCell, store: str | Path, sweep_version: int = 1, path: Path | None = None
) -> CellStatus:
    """Reads the record of ``cell`` in ``store`` (or at ``path``) and classifies it.

    Returns:
        ``DONE`` for a valid, matching and current record; ``STALE`` when it is valid but its
        code or a declared version changed since; ``CORRUPT`` when it does not parse, lacks keys
        or belongs to other settings; ``PENDING`` when there is none.
    """
    path = record_path(store, cell.cell_id) if path is None else path
    if not path.exists():
        return CellStatus(cell, CellState.PENDING, "not run yet")
    try:
        record = read_json(path)
        validate_result(cell, record)
        if not isinstance(record.get("record"), Mapping):
            raise ValueError("it has no 'record' provenance object")
    except ValueError as error:
        return CellStatus(cell, CellState.CORRUPT, f"{path}: {error}")
    reason = _staleness(record, sweep_version)
    if reason:
        return CellStatus(cell, CellState.STALE, reason)
    return CellStatus(cell, CellState.DONE)


# --------------------------------------------------------------------------- compact JSON


def compact_json(data: Any, indent: int = 1) -> str:
    """JSON with objects indented and lists of plain values on one line (small, diffable).

    Example:
        >>> print(compact_json({"a": [1, 2], "b": {"c": None}}), end="")
        {
         "a": [1, 2],
         "b": {
          "c": null
         }
        }
    """
    return _dump(data, indent, 0) + "\n"


def _dump(value: Any, indent: int, level: int) -> str:
    inner = " " * (indent * (level + 1))
    outer = " " * (indent * level)
    if isinstance(value, Mapping) and value:
        items = [
            f"{inner}{json.dumps(str(key))}: {_dump(item, indent, level + 1)}"
            for key, item in value.items()
        ]
        return "{\n" + ",\n".join(items) + "\n" + outer + "}"
    if isinstance(value, (list, tuple)) and any(
        isinstance(v, (Mapping, list, tuple)) for v in value
    ):
        items = [f"{inner}{_dump(item, indent, level + 1)}" for item in value]
        return "[\n" + ",\n".join(items) + "\n" + outer + "]"
    return json.dumps(value)
