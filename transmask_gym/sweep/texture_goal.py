"""The texture claim's goal, checked per task: the default mask on tables never seen in training.

Trained on one table, on the visual state, the default keeps at least :data:`DEFAULT_KEEPS` of
its ``id`` success on ``ood-texture-unseen`` (held-out tables) where plain BC keeps less than
:data:`BC_KEEPS` of its own, and the mask ranks the relevant groups above the image-feature
groups (:data:`~transmask_gym.layout.IMAGE_GROUPS`) with a group AUROC of at least
:data:`MIN_GROUP_AUROC`. A task is judged only where both methods reach :data:`MIN_ID` on
``id``.

- :func:`texture_goal_rows`: one :class:`TextureGoalRow` per task, from a store's
  :func:`~transmask_gym.sweep.results.success_frame` and
  :func:`~transmask_gym.sweep.results.importance_frame` (means over the seeds both methods
  have).
- :func:`group_readout`: the image-feature groups' importance against the relevant groups'.
- :func:`texture_goal_markdown`: the rows as a table, with a sentence counting the tasks that
  meet the goal.

Example:
    >>> import pandas as pd
    >>> success = pd.DataFrame(
    ...     [
    ...         {"task": "t", "seed": 0, "method": m, "state_type": "visual", "split": s,
    ...          "success_rate": r}
    ...         for m, rates in [("bc", (0.4, 0.0)), ("transmask", (0.8, 0.7))]
    ...         for s, r in zip(("id", "ood-texture-unseen"), rates)
    ...     ]
    ... )
    >>> importance = pd.DataFrame(
    ...     [
    ...         {"task": "t", "seed": 0, "method": "transmask", "state_type": "visual",
    ...          "group": g, "importance": v, "relevant": rel}
    ...         for g, v, rel in [("image_env", 0.0, False), ("box/target/env", 0.3, True)]
    ...     ]
    ... )
    >>> row = texture_goal_rows(success, importance)[0]
    >>> (round(row.default_keeps, 3), row.bc_keeps, row.group_auroc, row.met)
    (0.875, 0.0, 1.0, True)
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd

from transmask_gym.layout import IMAGE_GROUPS
from transmask_gym.masking.readout import importance_auroc
from transmask_gym.sweep.goals import paired_split_means
from transmask_gym.sweep.markdown import markdown_table

__all__ = [
    "BC_KEEPS",
    "DEFAULT_KEEPS",
    "MIN_GROUP_AUROC",
    "MIN_ID",
    "UNSEEN",
    "TextureGoalRow",
    "group_readout",
    "texture_goal_markdown",
    "texture_goal_rows",
]

DEFAULT_KEEPS = 0.8
"""The share of its ``id`` success the default keeps on the unseen tables."""
BC_KEEPS = 0.5
"""BC keeps less than this share of its own."""
MIN_GROUP_AUROC = 0.9
"""The relevant groups over the image-feature groups, by the mask's importance."""
MIN_ID = 0.25
"""Both methods' ``id`` success from which a task is judged: below it a share kept is noise
(at 20 rollouts, 0.1 is two successes)."""
UNSEEN = "ood-texture-unseen"
"""The split of held-out tables."""
_STATE = "visual"


@dataclass(frozen=True)
class TextureGoalRow:
    """The texture goal's parts on one task.

    Attributes:
        task: The task.
        seeds: Seeds that both methods have.
        bc_id: BC's mean ``id`` success.
        bc_unseen: BC's mean success on the unseen tables.
        default_id: The default's mean ``id`` success.
        default_unseen: The default's mean success on the unseen tables.
        image_importance: The default's mean importance of the image-feature groups.
        relevant_importance: Its mean importance of the relevant (non-image) groups.
        group_auroc: Its mean AUROC of the relevant groups over the image-feature groups
            (``nan`` where the records carry no layout).
    """

    task: str
    seeds: int
    bc_id: float
    bc_unseen: float
    default_id: float
    default_unseen: float
    image_importance: float
    relevant_importance: float
    group_auroc: float

    @property
    def default_keeps(self) -> float:
        """The default's unseen-table success over its ``id`` success (``nan`` if ``id`` is 0)."""
        return self.default_unseen / self.default_id if self.default_id > 0 else math.nan

    @property
    def bc_keeps(self) -> float:
        """BC's unseen-table success over its ``id`` success (``nan`` if ``id`` is 0)."""
        return self.bc_unseen / self.bc_id if self.bc_id > 0 else math.nan

    @property
    def default_holds(self) -> bool:
        """Whether the default keeps at least :data:`DEFAULT_KEEPS` of its ``id`` success."""
        return self.default_keeps >= DEFAULT_KEEPS

    @property
    def bc_falls(self) -> bool:
        """Whether BC keeps less than :data:`BC_KEEPS` of its own: the table confuses it here."""
        return self.bc_keeps < BC_KEEPS

    @property
    def reads_boxes(self) -> bool:
        """Whether the group AUROC is at least :data:`MIN_GROUP_AUROC`."""
        return self.group_auroc >= MIN_GROUP_AUROC

    @property
    def judged(self) -> bool:
        """Whether both methods reach :data:`MIN_ID` on ``id`` (else the shares are noise)."""
        return min(self.bc_id, self.default_id) >= MIN_ID

    @property
    def met(self) -> bool:
        """Whether the task is judged and every part holds (an undefined part does not)."""
        return self.judged and self.default_holds and self.bc_falls and self.reads_boxes


def group_readout(
    importance: Mapping[str, float], relevant: Iterable[str]
) -> tuple[float, float, float]:
    """The image-feature groups' importance against the relevant groups', at group level.

    Args:
        importance: Mean importance per group of the state layout.
        relevant: Names of the layout's relevant groups (image groups among them are ignored).

    Returns:
        ``(image mean, relevant mean, group AUROC)``, the AUROC ranking the relevant groups over
        the image-feature groups (1.0: every relevant group above every image group); all
        ``nan`` where either set is empty.
    """
    image = [value for name, value in importance.items() if name in IMAGE_GROUPS]
    wanted = set(relevant) - set(IMAGE_GROUPS)
    chosen = [value for name, value in importance.items() if name in wanted]
    if not image or not chosen:
        return math.nan, math.nan, math.nan
    scores = np.array(chosen + image, dtype=float)
    labels = np.array([True] * len(chosen) + [False] * len(image))
    return float(np.mean(image)), float(np.mean(chosen)), importance_auroc(scores, labels)


def _cell_readout(cell: pd.DataFrame) -> tuple[float, float, float]:
    """:func:`group_readout` of one cell's rows of an importance frame."""
    importance = dict(zip(cell["group"], cell["importance"].astype(float), strict=True))
    relevant = cell[cell["relevant"] == True]["group"]  # noqa: E712
    return group_readout(importance, relevant)


def texture_goal_rows(
    success: pd.DataFrame,
    importance: pd.DataFrame,
    default: str = "transmask",
    baseline: str = "bc",
) -> list[TextureGoalRow]:
    """The texture goal per task, on the visual state, over the seeds both methods have.

    Args:
        success: A :func:`~transmask_gym.sweep.results.success_frame`.
        importance: An :func:`~transmask_gym.sweep.results.importance_frame` of the same store.
        default: The mask whose claim is checked.
        baseline: The method it is compared with.
    """
    if success.empty or UNSEEN not in set(success["split"]):
        return []
    visual = success[success["state_type"] == _STATE]
    rows = []
    for task, frame in visual.groupby("task", sort=True):
        paired = paired_split_means(frame, default, baseline)
        if paired is None:
            continue
        both, means = paired
        if UNSEEN not in means.index or "id" not in means.index:
            continue
        groups = importance[
            (importance["task"] == task)
            & (importance["method"] == default)
            & (importance["state_type"] == _STATE)
            & importance["seed"].isin(both)
        ]
        readouts = np.array(
            [_cell_readout(cell) for _, cell in groups.groupby("seed")], dtype=float
        ).reshape(-1, 3)
        image, relevant, auroc = readouts.mean(axis=0).tolist() if len(readouts) else [math.nan] * 3
        rows.append(
            TextureGoalRow(
                task=str(task),
                seeds=len(both),
                bc_id=float(means.loc["id", baseline]),
                bc_unseen=float(means.loc[UNSEEN, baseline]),
                default_id=float(means.loc["id", default]),
                default_unseen=float(means.loc[UNSEEN, default]),
                image_importance=image,
                relevant_importance=relevant,
                group_auroc=auroc,
            )
        )
    return rows


def _mark(value: bool) -> str:
    return "yes" if value else "no"


def _share(value: float) -> str:
    return "–" if math.isnan(value) else f"{value:.0%}"


def _value(value: float) -> str:
    return "–" if math.isnan(value) else f"{value:.2f}"


def texture_goal_markdown(
    success: pd.DataFrame,
    importance: pd.DataFrame,
    default: str = "transmask",
    baseline: str = "bc",
) -> str:
    """The texture goal per task as Markdown: a counting sentence, then one row per task."""
    rows = texture_goal_rows(success, importance, default, baseline)
    if not rows:
        return (
            f"No task has both `{default}` and `{baseline}` on the visual state's `id` and "
            f"`{UNSEEN}` on a common seed yet."
        )
    table = [
        [
            row.task,
            str(row.seeds),
            _mark(row.judged),
            f"{row.bc_id:.2f} / {row.bc_unseen:.2f} ({_share(row.bc_keeps)})",
            _mark(row.bc_falls),
            f"{row.default_id:.2f} / {row.default_unseen:.2f} ({_share(row.default_keeps)})",
            _mark(row.default_holds),
            f"{_value(row.image_importance)} / {_value(row.relevant_importance)}",
            _value(row.group_auroc),
            _mark(row.reads_boxes),
            _mark(row.met),
        ]
        for row in rows
    ]
    header = [
        "task",
        "seeds",
        f"id ≥ {MIN_ID}",
        f"{baseline}: id / unseen (kept)",
        f"< {BC_KEEPS:.0%}",
        f"{default}: id / unseen (kept)",
        f"≥ {DEFAULT_KEEPS:.0%}",
        "image / relevant groups' importance",
        "group AUROC",
        f"≥ {MIN_GROUP_AUROC}",
        "all",
    ]
    sentence = (
        f"On the visual state, trained on one table: `{default}` keeps at least "
        f"{DEFAULT_KEEPS:.0%} of its `id` success on the unseen tables while `{baseline}` keeps "
        f"less than {BC_KEEPS:.0%} of its own, with the relevant groups above the image-feature "
        f"groups (group AUROC at least {MIN_GROUP_AUROC}), on {sum(r.met for r in rows)} of "
        f"{len(rows)} tasks; a task is judged where both methods reach {MIN_ID} on `id` "
        f"({sum(r.judged for r in rows)} of them). The table confuses `{baseline}` (it keeps "
        f"less than {BC_KEEPS:.0%}) on {sum(r.bc_falls for r in rows)}; `{default}` keeps at least "
        f"{DEFAULT_KEEPS:.0%} on {sum(r.default_holds for r in rows)}, and reads the boxes over "
        f"the image features on {sum(r.reads_boxes for r in rows)}. Means over the seeds both "
        "methods have; a share is undefined (–) where the `id` success is 0, and an undefined "
        "part is not met."
    )
    return sentence + "\n\n" + markdown_table(header, table)
