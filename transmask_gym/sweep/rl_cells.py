"""RL cells of a sweep: an SB3 algorithm on a scene, with a representation, per seed.

- :class:`RLCell`: one RL run of the sweep's ``rl`` section (scene, state, method, algorithm,
  seed + settings), optionally warm-started from a BC cell of the same sweep or a run directory.
- :data:`RL_KIND`: the ``kind`` of an RL cell's ``result.json``.

An RL cell lives in ``cells/<cell_id>/`` like a BC cell, with the id
``scene__rl-<method>__<algorithm>__seed{S}`` (``__<obs_mode>`` appended for a state other than
the privileged one; a sweep's RL cells come from :func:`~transmask_gym.sweep.spec.expand_rl_cells`).
The directory is an ``transmask-gym rl`` run directory (``model.zip``,
``rl.json``, ``learning_curve.csv`` / ``.png``, ``mask.png``) plus ``result.json``, the same
contract as a BC cell's (``config``, ``splits``, ``wall_time_s``) with the learning ``curve``
added, so the runner resumes and re-runs RL cells exactly as BC cells. RL cells run after every
BC cell (``phase`` 1): a warm start reads the BC cell's ``policy/`` directory, which must have
finished. The evaluation episodes of a seed are the same for every RL method (``eval_seed`` is
the cell's seed unless the ``rl.evaluation`` settings fix it).

Example:
    >>> from transmask_gym.sweep.spec import expand_rl_cells, parse_sweep
    >>> spec = parse_sweep({
    ...     "grid": {"scenes": ["TransMask/metaworld-reach-v0"], "methods": ["transmask"],
    ...              "heads": ["mlp"], "n_demos": [2], "seeds": [0]},
    ...     "settings": {"epochs": 1, "n_rollouts": 2, "scene_kwargs": {"distractors": 2}},
    ...     "rl": {"algorithms": ["sac"], "seeds": [0],
    ...            "methods": {"flatten": {"extractor": "flatten"},
    ...                        "bc": {"mask": "frozen", "warm_start": {"method": "transmask"}}}}})
    >>> [(cell.cell_id, cell.warm_cell) for cell in expand_rl_cells(spec)]
    ... # doctest: +NORMALIZE_WHITESPACE
    [('metaworld-reach-v0__rl-flatten__sac__seed0', None),
     ('metaworld-reach-v0__rl-bc__sac__seed0', 'metaworld-reach-v0__transmask__mlp__n2__seed0')]
"""

from __future__ import annotations

import dataclasses
import json
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

from transmask_gym.atomic import atomic_write_json
from transmask_gym.data.scene_config import SceneConfig
from transmask_gym.rl.config import RLConfig
from transmask_gym.rl.train import train_rl
from transmask_gym.sweep.cells import RESULT_FILE, cell_name, scene_config_fields
from transmask_gym.training.evaluate import EvalConfig

__all__ = ["RL_KIND", "RLCell"]

RL_KIND = "rl"
# RLConfig / EvalConfig fields that do not change the result (not part of the cell's identity).
_NOT_IDENTITY_RL = ("tensorboard", "torch_threads", "checkpoint_every", "warm_start")
_NOT_IDENTITY_EVAL = ("progress", "vec_env")


def _plain(value: Any) -> Any:
    return json.loads(json.dumps(value, sort_keys=True))


@dataclass(frozen=True)
class RLCell:
    """One RL run of a sweep.

    Attributes:
        scene: Gymnasium id of the scene.
        method: The RL method's name in the sweep file (``rl.methods``).
        algorithm: SB3 algorithm name.
        seed: RL seed (weights, exploration, training episodes; evaluation episodes too unless
            ``evaluation.eval_seed`` is set).
        n_rollouts: Evaluation rollouts per split.
        splits: Evaluation splits.
        scene_kwargs: Scene keywords (without ``split``).
        rl: :class:`~transmask_gym.rl.RLConfig` fields (the shared settings updated by the
            method's own).
        evaluation: Further :class:`~transmask_gym.training.EvalConfig` fields.
        warm_cell: Id of the BC cell of this sweep to warm-start from, or ``None``.
        warm_dir: A BC run directory to warm-start from, or ``None``.
        warm_config: The warm-start BC cell's ``config_fields()`` (part of this cell's identity:
            a BC cell run again with other settings makes its RL cells run again).
    """

    scene: str
    method: str
    algorithm: str
    seed: int
    n_rollouts: int
    splits: tuple[str, ...] = ("id", "ood")
    scene_kwargs: Mapping[str, Any] = field(default_factory=dict)
    rl: Mapping[str, Any] = field(default_factory=dict)
    evaluation: Mapping[str, Any] = field(default_factory=dict)
    warm_cell: str | None = None
    warm_dir: str | None = None
    warm_config: Mapping[str, Any] = field(default_factory=dict)
    phase: ClassVar[int] = 1

    @property
    def cell_id(self) -> str:
        """``scene__rl-<method>__<algorithm>__seed{S}``, safe as a directory name."""
        return cell_name(
            self.scene, f"rl-{self.method}__{self.algorithm}__seed{self.seed}", self.scene_kwargs
        )

    @property
    def demo_key(self) -> None:
        """RL collects no demonstrations (a warm start reads a finished BC cell)."""
        return None

    @property
    def inputs(self) -> tuple[str, ...]:
        """The warm-start BC cell, if any (its directory is read)."""
        return () if self.warm_cell is None else (self.warm_cell,)

    @property
    def warm_start(self) -> str | None:
        """Where the warm start comes from: ``cell:<BC cell id>``, a run directory, or ``None``."""
        if self.warm_cell is not None:
            return f"cell:{self.warm_cell}"
        return self.warm_dir

    @property
    def state_type(self) -> str:
        """The state the policy sees: the scene's ``obs_mode`` (``"privileged"`` by default)."""
        return str(self.scene_kwargs.get("obs_mode", "privileged"))

    def scene_config(self) -> SceneConfig:
        """The scene config of training and evaluation."""
        own, extras = scene_config_fields(self.scene_kwargs)
        return SceneConfig(scene=self.scene, scene_kwargs=extras, **own)

    def rl_config(self, warm_start: str | None = None) -> RLConfig:
        """The :class:`~transmask_gym.rl.RLConfig` of this cell, warm-starting from ``warm_start``.

        Raises:
            ValueError: When the settings do not make a valid config.
        """
        try:
            return RLConfig(
                **{
                    **dict(self.rl),
                    "algorithm": self.algorithm,
                    "rl_seed": self.seed,
                    "warm_start": warm_start,
                }
            )
        except TypeError as error:
            raise ValueError(f"the RL settings do not fit RLConfig: {error}") from error

    def eval_config(self) -> EvalConfig:
        """The periodic evaluation: the sweep's rollouts and splits, seeded by the cell's seed."""
        values = {"eval_seed": self.seed, **dict(self.evaluation)}
        try:
            return EvalConfig(
                n_rollouts=self.n_rollouts, splits=tuple(self.splits), progress=False, **values
            )
        except TypeError as error:
            message = f"the RL evaluation settings do not fit EvalConfig: {error}"
            raise ValueError(message) from error

    def config_fields(self) -> dict[str, Any]:
        """What a finished ``result.json``'s ``config`` must match (plain JSON data)."""
        rl = dataclasses.asdict(self.rl_config(self.warm_start))
        evaluation = dataclasses.asdict(self.eval_config())
        return _plain(
            {
                "kind": RL_KIND,
                "method": self.method,
                "scene": dataclasses.asdict(self.scene_config()),
                "rl": {k: v for k, v in rl.items() if k not in _NOT_IDENTITY_RL},
                "evaluation": {k: v for k, v in evaluation.items() if k not in _NOT_IDENTITY_EVAL},
                "warm_start": self.warm_start,
                "warm_start_config": dict(self.warm_config),
            }
        )

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready description (for error files)."""
        return {"cell_id": self.cell_id, **_plain(dataclasses.asdict(self))}

    def _warm_directory(self, directory: Path) -> str | None:
        if self.warm_cell is None:
            return self.warm_dir
        bc_cell = directory.parent / self.warm_cell
        if not (bc_cell / RESULT_FILE).is_file():
            raise FileNotFoundError(
                f"The RL cell warm-starts from the BC cell {self.warm_cell}, which has not "
                f"finished ({bc_cell / RESULT_FILE} is missing; see its error.json). BC cells run "
                "before RL cells in the same sweep; run the sweep again."
            )
        return str(bc_cell / "policy")

    def run(self, directory: Path) -> None:
        """Trains and evaluates into ``directory``; ``result.json`` is written last, atomically.

        Raises:
            FileNotFoundError: When the warm-start BC cell has not finished.
            ValueError: For settings that do not fit the scene (and RL's own checks).
        """
        start = time.perf_counter()
        directory = Path(directory)
        config = self.rl_config(self._warm_directory(directory))
        run = train_rl(self.scene_config(), config, self.eval_config(), directory, progress=False)
        mask = run.metadata.get("mask") or {}
        atomic_write_json(
            directory / RESULT_FILE,
            {
                "kind": RL_KIND,
                "config": self.config_fields(),
                "splits": run.metadata["final_splits"],
                "curve": run.curve,
                "auroc": mask.get("auroc"),
                "importance": mask.get("importance"),
                "train_time_s": run.metadata["train_time_s"],
                "wall_time_s": round(time.perf_counter() - start, 3),
            },
        )
