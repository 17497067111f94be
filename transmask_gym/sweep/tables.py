"""The result tables of the README and the docs, generated from the tracked results store.

- :func:`store_status`: how many cells of a store are done, stale and left.
- :func:`headline_markdown`: the README's headline table (rliable IQM per method and split over
  the held-out test tasks) with the store's status.
- :func:`texture_claim_markdown`: the README's texture lines (the texture goal's count per
  texture store).
- :func:`results_page`: a docs page for one store (status, IQM table, per-task means, the
  default against BC per task, the element AUROC, the ANOVA and the power table).
- :func:`confusion_markdown`: the coverage table's confusion column: BC's and the expert's
  success on ``id`` and ``ood-distractors`` per task and distractor placement.
- :func:`texture_pilot_markdown`: the texture pilots' success per split
  (``docs/design/texture.md``).
- the dev-task decision of ``docs/design/choosing-the-default.md``
  (:func:`~transmask_gym.sweep.decision.decision_markdown`).
- the horizons table of ``docs/design/protocol.md``
  (:func:`~transmask_gym.sweep.horizon_table.horizons_markdown`).
- :func:`replace_block`: puts generated text between a file's start and end markers.
- :func:`update_tables`: regenerates (or, with ``check``, compares) every generated block.
- :data:`HEADLINE_STORES`, :data:`README_MARKERS`, :data:`TEXTURE_STORES`,
  :data:`TEXTURE_CLAIM_MARKERS`.

Nothing here is typed by hand: ``python benchmarks/update_tables.py`` rewrites the blocks, and
``tests/test_generated_tables.py`` fails when a block differs from what the store gives.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from transmask_gym.atomic import atomic_write_text
from transmask_gym.scenes.benchmark_split import scene_role
from transmask_gym.scenes.metaworld.mt50 import task_family
from transmask_gym.scenes.metaworld.placement import distractor_preset
from transmask_gym.sweep.aggregate import iqm_table
from transmask_gym.sweep.cells import CellState
from transmask_gym.sweep.decision import decision_markdown
from transmask_gym.sweep.goals import goal_markdown
from transmask_gym.sweep.horizon_table import horizons_markdown
from transmask_gym.sweep.markdown import markdown_table
from transmask_gym.sweep.power import power_markdown
from transmask_gym.sweep.report import anova_markdown
from transmask_gym.sweep.results import (
    SweepResults,
    importance_frame,
    load_results,
    success_frame,
)
from transmask_gym.sweep.store import STORE_FILE
from transmask_gym.sweep.texture_goal import (
    BC_KEEPS,
    DEFAULT_KEEPS,
    UNSEEN,
    texture_goal_markdown,
    texture_goal_rows,
)
from transmask_gym.training.methods import get_method

__all__ = [
    "HEADLINE_STORES",
    "README_MARKERS",
    "StoreStatus",
    "confused_bc",
    "confusion_markdown",
    "confusion_variation",
    "headline_markdown",
    "replace_block",
    "results_page",
    "store_status",
    "texture_claim_markdown",
    "texture_pilot_markdown",
    "update_tables",
]

HEADLINE_STORES = (
    (Path("benchmarks/results/test_privileged"), "Held-out test tasks"),
    (
        Path("benchmarks/results/dev_default"),
        "Dev tasks, where the default was chosen (`transmask-softmax` is its mask on this state)",
    ),
)
README_MARKERS = ("<!-- results-table:start -->", "<!-- results-table:end -->")
TEXTURE_STORES = (
    (
        Path("benchmarks/results/texture_goal"),
        "Lift and five held-out tasks at the pilots' size (30 demos, 150 steps)",
    ),
    (
        Path("benchmarks/results/texture_goal_robosuite"),
        "robosuite at 100 demos and each scene's own horizon",
    ),
)
TEXTURE_CLAIM_MARKERS = ("<!-- texture-claim:start -->", "<!-- texture-claim:end -->")
CONFUSION_MARKERS = ("<!-- confusion-table:start -->", "<!-- confusion-table:end -->")
CONFUSION_RECORDS = Path("benchmarks/results/confusion")
TEXTURE_PILOT_MARKERS = ("<!-- texture-pilot-table:start -->", "<!-- texture-pilot-table:end -->")
TEXTURE_PILOT_RECORDS = Path("benchmarks/results/texture_pilot")
TEXTURE_PILOT_PAGE = Path("docs/design/texture.md")
DECISION_MARKERS = ("<!-- default-decision:start -->", "<!-- default-decision:end -->")
DECISION_PAGE = Path("docs/design/choosing-the-default.md")
CONFUSION_PAGE = Path("docs/design/scenes.md")
HORIZON_MARKERS = ("<!-- horizons-table:start -->", "<!-- horizons-table:end -->")
HORIZON_PAGE = Path("docs/design/protocol.md")
HORIZON_FILES = "benchmarks/results/speed/success_horizons*.json"
RESULTS_DOCS = Path("docs/results")
_BASELINE = "bc"
_DEFAULT = "transmask"


@dataclass(frozen=True)
class StoreStatus:
    """Cell counts of a store.

    Attributes:
        total: Cells in the sweep's grid.
        done: Cells with a current record.
        stale: Cells whose record is stale (code or version changed since).
        cell_hours: Hours of wall time the current records hold.
    """

    total: int
    done: int
    stale: int
    cell_hours: float

    @property
    def left(self) -> int:
        """Cells still to run (stale ones included)."""
        return self.total - self.done

    def sentence(self) -> str:
        """One line: ``12 of 192 cells done (3 stale, 180 to run; 2.1 cell-hours)``."""
        return (
            f"{self.done} of {self.total} cells done ({self.stale} stale, {self.left} to run; "
            f"{self.cell_hours:.1f} cell-hours)"
        )


def store_status(results: SweepResults) -> StoreStatus:
    """The counts of a loaded store."""
    hours = sum(float(r.get("wall_time_s", 0.0)) for r in results.results.values()) / 3600
    return StoreStatus(
        total=len(results.statuses),
        done=sum(s.state is CellState.DONE for s in results.statuses),
        stale=sum(s.state is CellState.STALE for s in results.statuses),
        cell_hours=hours,
    )


def _cell(value: float, low: float, high: float, interval: bool = True) -> str:
    return f"{value:.2f} [{low:.2f}, {high:.2f}]" if interval else f"{value:.2f}"


def _iqm_markdown(frame: pd.DataFrame, methods: Sequence[str], splits: Sequence[str]) -> str:
    rows = iqm_table(frame, splits, methods, baseline=_BASELINE)
    if not rows:
        return "No (task, seed) subject has every method yet."
    by_key = {(r.method, r.split): r for r in rows}
    interval = rows[0].seeds > 1  # one seed per task: the stratified bootstrap has no spread
    shown = [s for s in splits if any((m, s) in by_key for m in methods)]
    header = ["method", *shown, *(f"P(> {_BASELINE}), {s}" for s in shown)]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for method in methods:
        cells = [method]
        for split in shown:
            row = by_key.get((method, split))
            cells.append(_cell(row.iqm, row.low, row.high, interval) if row else "–")
        for split in shown:
            row = by_key.get((method, split))
            if row is None or row.improves is None:
                cells.append("–")
            else:
                low, high = row.improves_low or 0.0, row.improves_high or 0.0
                cells.append(_cell(row.improves, low, high, interval))
        lines.append("| " + " | ".join(cells) + " |")
    first = rows[0]
    lines.append("")
    spread = (
        "with stratified-bootstrap 95 % intervals"
        if interval
        else "(no interval: with one seed per task the stratified bootstrap has nothing to "
        "resample)"
    )
    lines.append(
        f"rliable interquartile mean of the success rate over {first.tasks} tasks x "
        f"{first.seeds} seeds {spread}; P(> {_BASELINE}): the probability that the method beats "
        "it on a task (0.5: no difference)."
    )
    return "\n".join(lines)


def _shown(store: Path) -> str:
    """The store's path as the README shows it: from ``benchmarks/`` on."""
    parts = store.parts
    return (
        Path(*parts[parts.index("benchmarks") :]).as_posix()
        if "benchmarks" in parts
        else (store.as_posix())
    )


def headline_markdown(store: str | Path, title: str) -> str:
    """One headline table of the README from ``store``, under ``title``."""
    store = Path(store)
    if not (store / STORE_FILE).is_file():
        return (
            f"**{title}** (`benchmarks/sweeps/{store.name}.yaml`): no cell has finished yet; "
            f"its records will accumulate in `{_shown(store)}`."
        )
    results = load_results(store)
    status = store_status(results)
    spec = results.spec
    frame = success_frame(results)
    lines = [
        f"**{title}** (`benchmarks/sweeps/{spec.name}.yaml`, records in `{_shown(store)}`): "
        f"{status.sentence()}.",
        "",
        _iqm_markdown(frame, spec.grid.methods, spec.settings.splits)
        if not frame.empty
        else "No cell has finished yet.",
    ]
    return "\n".join(lines)


def texture_claim_markdown(root: str | Path) -> str:
    """The README's texture lines: per store of :data:`TEXTURE_STORES`, the goal's count.

    One line per store, then one per TransMask its grid runs (the default first; baselines such
    as ``oracle`` are on the store's page): the tasks on which the mask meets the texture goal
    (:mod:`~transmask_gym.sweep.texture_goal`) among those it can judge, and how often the
    unseen tables took BC below half its ``id`` success and how often the mask kept its own.
    """
    lines = []
    for relative, title in TEXTURE_STORES:
        store = Path(root) / relative
        if not (store / STORE_FILE).is_file():
            lines.append(f"- {title} (`benchmarks/sweeps/{store.name}.yaml`): no cell yet.")
            continue
        results = load_results(store)
        lines.append(
            f"- {title} ([{store.name}](docs/results/{store.name}.md): "
            f"{store_status(results).sentence()}):"
        )
        success, importance = success_frame(results), importance_frame(results)
        masks = [m for m in results.spec.grid.methods if get_method(m).masked]
        for method in sorted(masks, key=lambda m: m != _DEFAULT):
            name = f"`{method}`" + (" (the default)" if method == _DEFAULT else "")
            rows = texture_goal_rows(success, importance, method, _BASELINE)
            if not rows:
                lines.append(f"  - {name}: no task has it and `{_BASELINE}` yet.")
                continue
            met = [row.task for row in rows if row.met]
            judged = sum(row.judged for row in rows)
            lines.append(
                f"  - {name}: the goal met on {len(met)} of the {judged} tasks it can judge"
                + (f" ({', '.join(met)})" if met else "")
                + f"; of {len(rows)} tasks with both, the unseen tables took `{_BASELINE}` below "
                f"{BC_KEEPS:.0%} of its `id` success on {sum(row.bc_falls for row in rows)}, and "
                f"the mask kept at least {DEFAULT_KEEPS:.0%} of its own on "
                f"{sum(row.default_holds for row in rows)}."
            )
    return "\n".join(lines)


def results_page(store: str | Path) -> str:
    """A Markdown page for ``store``: status, IQM table, per-task mean success per method."""
    store = Path(store)
    results = load_results(store)
    spec = results.spec
    status = store_status(results)
    frame = success_frame(results)
    lines = [
        f"# Results: {spec.name}",
        "",
        f"Generated from `{_shown(store)}` by `python benchmarks/update_tables.py`; do not "
        "edit. Sweep file: "
        f"`benchmarks/sweeps/{spec.name}.yaml`. {status.sentence()}.",
        "",
    ]
    if frame.empty:
        return "\n".join([*lines, "No cell has finished yet.", ""])
    lines += ["## Across tasks", "", _iqm_markdown(frame, spec.grid.methods, spec.settings.splits)]
    means = frame.pivot_table(
        index=["task", "split"], columns="method", values="success_rate", aggfunc="mean"
    )
    seeds = frame.groupby(["task", "method"])["seed"].nunique().groupby("task").min()
    methods = [m for m in spec.grid.methods if m in means.columns]
    lines += [
        "",
        "## Per task (mean success over the seeds done)",
        "",
        "| task | seeds | split | " + " | ".join(methods) + " |",
        "|---|---|---|" + "---|" * len(methods),
    ]
    for (task, split), row in means.iterrows():
        values = " | ".join("–" if pd.isna(row[m]) else f"{row[m]:.2f}" for m in methods)
        lines.append(f"| {task} | {int(seeds[task])} | {split} | {values} |")
    if UNSEEN in set(frame["split"]) and {_DEFAULT, _BASELINE} <= set(methods):
        goal = texture_goal_markdown(frame, importance_frame(results), _DEFAULT, _BASELINE)
        lines += ["", "## The texture goal, per task", "", goal]
    lines += _comparison_sections(frame, methods)
    lines.append("")
    return "\n".join(lines)


def _comparison_sections(frame: pd.DataFrame, methods: Sequence[str]) -> list[str]:
    """The default against BC per task (the goal), the element AUROC, the ANOVA and power."""
    sections: list[str] = []
    if {_DEFAULT, _BASELINE} <= set(methods):
        sections += ["", "## The default against BC, per task", "", goal_markdown(frame)]
    if "informative.auroc" in frame and frame["informative.auroc"].notna().any():
        cells = frame.drop_duplicates("cell_id").dropna(subset=["informative.auroc"])
        auroc = cells.pivot_table(
            index="task", columns="method", values="informative.auroc", aggfunc="mean"
        )
        shown = [m for m in methods if m in auroc.columns]
        rows = [
            [str(task), *("–" if pd.isna(row[m]) else f"{row[m]:.2f}" for m in shown)]
            for task, row in auroc.iterrows()
        ]
        sections += [
            "",
            "## Element AUROC of the mask's read-out (mean over the seeds done)",
            "",
            "Over the elements that vary in the demonstrations; 1.0: every relevant element "
            "ranks above every irrelevant one.",
            "",
            markdown_table(["task", *shown], rows),
        ]
    sections += [
        "",
        "## Do the methods differ? Repeated-measures ANOVA per split",
        "",
        "Success ~ method within (task, seed) subjects that have every method.",
        "",
        anova_markdown(frame, methods),
        "",
        "## Power: the smallest difference each comparison could detect",
        "",
        f"Each method against `{_BASELINE}`, per split, at p < 0.05 (two-sided) with power 0.8: "
        "the two-proportion z-test over the episodes (optimistic: it ignores seed-to-seed "
        "variance) and the paired t-test over (task, seed) subjects.",
        "",
        power_markdown(frame, [_BASELINE, *(m for m in methods if m != _BASELINE)])
        if _BASELINE in methods
        else f"No `{_BASELINE}` in this store: nothing to compare against.",
    ]
    return sections


CONFUSION_LOSS = 0.2
"""BC's loss (``id`` - ``ood-distractors``) from which a confusion record counts as confused."""
CONFUSION_EXPERT = 0.9
"""The expert's success it must keep on both splits meanwhile."""
CONFUSION_DEMOS = 50
"""The demonstrations of the records that count (others are variations, shown only)."""
DISTRACTOR_PROXY_FILE = Path("correlation") / "distractors.json"
"""Beside the confusion records: how much the distractors' starts tell about the target's."""


def confusion_variation(config: dict[str, Any]) -> str:
    """A confusion record's settings away from 4 distractors, 50 demos, no look-alikes.

    Example:
        >>> confusion_variation({"distractors": 8, "n_demos": 10, "lookalike": False})
        '8 distractors, 10 demos'
        >>> confusion_variation({"distractors": 4, "n_demos": 50, "lookalike": False})
        '-'
    """
    parts = []
    if int(config["distractors"]) != 4:
        parts.append(f"{int(config['distractors'])} distractors")
    if int(config["n_demos"]) != CONFUSION_DEMOS:
        parts.append(f"{int(config['n_demos'])} demos")
    if config.get("lookalike"):
        parts.append("look-alikes")
    return ", ".join(parts) or "-"


def confused_bc(record: dict[str, Any]) -> bool:
    """Whether a confusion record counts as BC confused by the distractors.

    It does where BC (50 demos, no look-alikes) loses at least :data:`CONFUSION_LOSS` under
    ``ood-distractors`` while the expert keeps :data:`CONFUSION_EXPERT` on both splits.
    """
    bc = {split: float(scores["success_rate"]) for split, scores in record["bc"].items()}
    expert = [float(rate) for rate in (record.get("expert") or {}).values()]
    config = record["config"]
    counts = int(config["n_demos"]) == CONFUSION_DEMOS and not config.get("lookalike")
    loss = bc["id"] - bc["ood-distractors"]
    return counts and loss >= CONFUSION_LOSS - 1e-9 and min(expert, default=0.0) >= CONFUSION_EXPERT


def confusion_markdown(records: str | Path) -> str:
    """Per task, placement and variation: BC's and the expert's ``id`` / ``ood-distractors``.

    Reads ``benchmarks/distractor_confusion.py``'s records (``<task>__<placement>.json``, with a
    suffix such as ``__d8__n10`` for a variation). A task counts as confusing BC where a record
    at 50 demonstrations without look-alikes does (:func:`confused_bc`); the ``preset`` column
    marks the record of the task's
    :func:`~transmask_gym.scenes.metaworld.placement.distractor_preset`.
    """
    rows, tasks, confused = [], set(), set()
    proxy = _distractor_proxy(Path(records))
    for path in sorted(Path(records).glob("*.json")):
        record = json.loads(path.read_text())
        task, placement = str(record["task"]), str(record["placement"])
        config = record["config"]
        bc = {split: float(scores["success_rate"]) for split, scores in record["bc"].items()}
        expert = {split: float(rate) for split, rate in (record.get("expert") or {}).items()}
        drop = bc["id"] - bc["ood-distractors"]
        tasks.add(task)
        if confused_bc(record):
            confused.add(task)
        preset = distractor_preset(task)
        is_preset = (
            placement in (preset.placement, "disc")
            and int(config["distractors"]) == preset.distractors
            and int(config["n_demos"]) == CONFUSION_DEMOS
            and not config.get("lookalike")
        )
        role = scene_role(f"TransMask/metaworld-{task.removesuffix('-v3')}-v0")
        nan = float("nan")
        ceiling = f"{expert.get('id', nan):.2f} / {expert.get('ood-distractors', nan):.2f}"
        rows.append(
            f"| {task} | {task_family(task)} | {role} | {placement} | "
            f"{confusion_variation(config)} | {'yes' if is_preset else ''} | {ceiling} | "
            f"{bc['id']:.2f} | {bc['ood-distractors']:.2f} | {drop:+.2f} | "
            f"{proxy.get(f'{task}__{placement}', '')} |"
        )
    if not rows:
        return "No confusion record yet (`benchmarks/distractor_confusion.py`)."
    header = [
        f"BC confused (loses >= {CONFUSION_LOSS} under `ood-distractors`, expert >= "
        f"{CONFUSION_EXPERT}) on {len(confused)} of the {len(tasks)} tasks measured, with some "
        f"placement at {CONFUSION_DEMOS} demos. Plain BC, the settings of each record "
        "(`benchmarks/results/confusion/`; one seed); `variation`: settings away from 4 "
        f"distractors and {CONFUSION_DEMOS} demos; `preset`: the task's "
        '`distractor_placement="preset"`; `proxy R2`: how much the distractors\' ID starts tell '
        "about the target's (the adjusted R^2 of a linear fit of the target's x and y on their "
        "coordinates, over the resets of `correlation/distractors.json`).",
        "",
        "| task | family | role | placement | variation | preset | expert id / ood-distractors "
        "| BC id | BC ood-distractors | loss (id - ood-distractors) | proxy R2 |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    return "\n".join([*header, *rows])


def _distractor_proxy(records: Path) -> dict[str, str]:
    """``<task>__<placement>`` to its proxy R^2 (formatted), from ``correlation/distractors.json``.

    Written by ``benchmarks/distractor_confusion.py --correlation``; empty where it is missing.
    """
    path = records / DISTRACTOR_PROXY_FILE
    if not path.is_file():
        return {}
    pairs = json.loads(path.read_text())["pairs"]
    return {key: f"{max(0.0, float(value['r2_target'])):.2f}" for key, value in pairs.items()}


def replace_block(text: str, content: str, markers: tuple[str, str] = README_MARKERS) -> str:
    """``text`` with everything between the two markers replaced by ``content``.

    Raises:
        ValueError: When a marker is missing or they are out of order.
    """
    start, end = markers
    head, found, rest = text.partition(start)
    body_end = rest.find(end)
    if not found or body_end < 0:
        raise ValueError(f"the markers {start!r} and {end!r} are missing or out of order.")
    return f"{head}{start}\n{content.strip()}\n{rest[body_end:]}"


def texture_pilot_markdown(records: str | Path) -> str:
    """The texture pilots' success per split (``benchmarks/texture_pilot.py``'s records).

    One row per pilot record (the feature-shift record has no success and is left out): the
    run, its method, state, training tables, sizes and each split's success with its count.
    """
    split_names: list[str] = []
    rows = []
    for path in sorted(Path(records).glob("*.json")):
        record = json.loads(path.read_text())
        if not isinstance(record.get("success"), dict):
            continue
        for split in record["success"]:
            if split not in split_names:
                split_names.append(split)
        rows.append(record)
    header = [
        "task",
        "run",
        "method",
        "image_penalty",
        "state",
        "training tables",
        "demos / epochs",
        "seed",
    ]
    lines = [
        "| " + " | ".join([*header, *(f"`{s}`" for s in split_names)]) + " |",
        "|" + "---|" * (len(header) + len(split_names)),
    ]
    for record in rows:
        n = int(record["n_rollouts"])
        tables = ", ".join(record.get("table_mix") or []) or "the `id` table"
        cells = [
            str(record["task"]),
            f"`{record['run']}`",
            str(record["method"]),
            _pilot_penalty(record),
            str(record["state"]),
            tables,
            f"{record['n_demos']} / {record['epochs']}",
            str(record["seed"]),
        ]
        for split in split_names:
            rate = record["success"].get(split)
            cells.append("–" if rate is None else f"{rate:.2f} ({round(rate * n)}/{n})")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _pilot_penalty(record: dict[str, Any]) -> str:
    """A pilot's mask ``image_penalty`` as it ran (pilots older than the option ran without)."""
    if "image_penalty" in record:
        value = record["image_penalty"]
    else:
        value = (record.get("method_kwargs") or {}).get("image_penalty")
        if value is None and str(record["method"]).startswith("transmask"):
            value = 0.0
    return "–" if value is None else f"{float(value):g}"


def update_tables(root: str | Path, check: bool = False) -> list[Path]:
    """Regenerates the README's headline block, the generated docs tables, one page per store.

    Args:
        root: The repository root (``README.md``, ``benchmarks/results/``, ``docs/``).
        check: Compare only; write nothing.

    Returns:
        The files whose generated text differs (with ``check``) or that were rewritten.
    """
    root = Path(root)
    changed: list[Path] = []

    def put(path: Path, text: str) -> None:
        old = path.read_text() if path.exists() else None
        if old != text:
            changed.append(path)
            if not check:
                atomic_write_text(path, text)

    readme = root / "README.md"
    block = "\n\n".join(headline_markdown(root / store, title) for store, title in HEADLINE_STORES)
    text = replace_block(readme.read_text(), block)
    put(readme, replace_block(text, texture_claim_markdown(root), TEXTURE_CLAIM_MARKERS))
    page = root / CONFUSION_PAGE
    block = confusion_markdown(root / CONFUSION_RECORDS)
    put(page, replace_block(page.read_text(), block, CONFUSION_MARKERS))
    page = root / TEXTURE_PILOT_PAGE
    block = texture_pilot_markdown(root / TEXTURE_PILOT_RECORDS)
    put(page, replace_block(page.read_text(), block, TEXTURE_PILOT_MARKERS))
    page = root / DECISION_PAGE
    put(page, replace_block(page.read_text(), decision_markdown(root), DECISION_MARKERS))
    page = root / HORIZON_PAGE
    block = horizons_markdown(sorted(root.glob(HORIZON_FILES)))
    put(page, replace_block(page.read_text(), block, HORIZON_MARKERS))
    for store_file in sorted((root / "benchmarks" / "results").glob(f"*/{STORE_FILE}")):
        page = root / RESULTS_DOCS / f"{store_file.parent.name}.md"
        put(page, results_page(store_file.parent))
    return changed
