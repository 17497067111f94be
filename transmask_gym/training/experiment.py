"""One experiment cell: collect (cached) -> train -> evaluate each split -> ``result.json``.

- :class:`ExperimentConfig`: scene, method, head, sizes and seed of one cell (flat, plain data).
- :func:`run_experiment`: runs the cell and writes ``result.json`` atomically into ``out_dir``.
- :data:`RESULT_FILE`.

The result (also returned) is::

    {"config": {...ExperimentConfig fields...},
     "splits": {"id": {"success_rate", "successes", "episodes", "mean_steps", "outcomes"}, ...,
                "ood-texture": {"same_as": "id", ...the id split's figures...}},  # privileged
     "expert": {"id": {"success_rate", "successes", "episodes", "cache_hit"}, ...} | None,
     "importance": {group: value} | None,   # masked methods only
     "auroc": float | None,                  # importance vs the layout's relevant groups
     "auroc_undefined": str | None,          # why auroc is None for a masked method
     "informative": {"auroc", "group_auroc", "n_constant", "constant", ...} | None,
     "collapse": {...} | None,               # effective rank, distinct columns, ...
     "demos": {"cache_hit", "path", "attempts", "discarded", "n_transitions",
               "table_mix"},                 # the tables of a mix, else None
     "train": {"final_loss", "train_time_s", "epochs", "lr"},
     "tuning": {"lr", "epochs", "points": [...], "n_fit", "n_heldout"} | None,
     "heatmap": "mask.png" | None,
     "versions": {...},
     "wall_time_s": float}

``out_dir`` also receives ``policy/`` (the trained-policy run directory) and, for masked
methods, ``mask.png``. The seed drives the demonstrations, the training and the evaluation
episodes; with ``tune_lr`` / ``tune_epochs`` a validation search on held-out training demos
(:mod:`~transmask_gym.training.tune`) picks ``lr`` and ``epochs`` first, with the same grid for
every method. The evaluation episodes of a seed are the same for every method, and the scripted
expert's success on the same episodes (``expert``, cached per scene, split, seed and episode
count) is the ceiling the report reads them against.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from transmask_gym.atomic import atomic_write_json
from transmask_gym.data.cache import load_or_collect
from transmask_gym.data.collect import CollectConfig
from transmask_gym.data.provenance import package_versions
from transmask_gym.data.scene_config import SceneConfig
from transmask_gym.policies import get_head
from transmask_gym.scenes import scene_specs
from transmask_gym.scenes.keywords import check_scene_keywords
from transmask_gym.scenes.options import VISUAL_OBS_MODES, same_as_by_construction
from transmask_gym.training.bc_train import TrainConfig
from transmask_gym.training.ceiling import expert_ceiling
from transmask_gym.training.evaluate import VEC_ENVS, evaluate_splits, pin_visual_weights
from transmask_gym.training.methods import METHODS, get_method
from transmask_gym.training.policy import DEFAULT_NET_ARCH, HEADS
from transmask_gym.training.readout import mask_summary, write_mask_heatmap
from transmask_gym.training.train import train_policy
from transmask_gym.training.tune import check_validation_search, tune_hyperparameters

__all__ = ["RESULT_FILE", "ExperimentConfig", "run_experiment"]

RESULT_FILE = "result.json"


@dataclass
class ExperimentConfig(SceneConfig):
    """One cell of an experiment grid.

    Attributes:
        method: Method name (see ``transmask_gym.training.METHODS``).
        head: Policy head (``mlp`` or ``dp``).
        n_demos: Successful demonstrations to train on (collected from split ``id``).
        seed: Seed of the demonstrations, the training and the evaluation episodes.
        epochs: Training epochs.
        n_rollouts: Evaluation episodes per split.
        splits: Splits to evaluate on.
        batch_size: Transitions per gradient step.
        lr: Adam learning rate.
        loss: ``mse`` or ``nll``.
        net_arch: Hidden widths of the policy MLP.
        n_envs: Evaluation environments stepped together.
        vec_env: ``dummy``, ``subproc`` or ``auto`` (subproc where it pays off; see
            :func:`~transmask_gym.training.vec_env.choose_vec_env`).
        cache_dir: Demonstration cache (default ``$TRANSMASK_GYM_CACHE`` or ``~/.cache/...``).
        progress: Show progress bars.
        head_kwargs: Options of the head (``dp``: ``DiffusionConfig`` fields).
        expert_ceiling: Also evaluate the scripted expert on the same episodes (cached).
        tune_lr: Learning rates of a validation search (empty: no search, use ``lr``).
        tune_epochs: Epoch counts of the validation search (empty: use ``epochs``).
        tune_holdout: Fraction of the training demonstrations held out to score the search.
        method_kwargs: Options of the method (its options dataclass; e.g. ``stg``:
            ``strength``, ``sigma``).
        table_mix: Tables the training demos are collected on, split evenly (textures, or
            ``id`` / ``ood`` for the split's table); ``None``: the method's default (VINN and
            CLASS: ``id ood``, the others the ``id`` table only); ``none``: the ``id`` table.
        train_device: Torch device of training (``"cuda"`` for the pixel methods on a GPU).
        store_images: Store the camera images with the training demonstrations (visual and
            boxes states; a privileged state has no cameras and ignores it, so one sweep can
            set it for its whole ``states`` axis). It does not change the result.
    """

    method: str = field(
        default="transmask", metadata={"help": f"Method: one of {', '.join(sorted(METHODS))}."}
    )
    head: str = field(
        default="mlp", metadata={"help": f"Policy head: one of {', '.join(sorted(HEADS))}."}
    )
    n_demos: int = field(default=100, metadata={"help": "Demonstrations to train on."})
    seed: int = field(default=0, metadata={"help": "Seed of demos, training and evaluation."})
    epochs: int = field(default=300, metadata={"help": "Training epochs."})
    n_rollouts: int = field(default=100, metadata={"help": "Evaluation episodes per split."})
    splits: tuple[str, ...] = field(default=("id", "ood"), metadata={"help": "Splits to evaluate."})
    batch_size: int = field(default=64, metadata={"help": "Transitions per gradient step."})
    lr: float = field(default=1e-4, metadata={"help": "Adam learning rate."})
    loss: str = field(default="mse", metadata={"help": "Imitation loss: mse or nll."})
    net_arch: tuple[int, ...] = field(
        default=DEFAULT_NET_ARCH, metadata={"help": "Hidden widths of the policy MLP."}
    )
    n_envs: int = field(default=4, metadata={"help": "Evaluation environments stepped together."})
    vec_env: str = field(
        default="dummy", metadata={"help": "dummy, subproc or auto (subproc where it pays off)."}
    )
    cache_dir: str | None = field(default=None, metadata={"help": "Demonstration cache directory."})
    progress: bool = field(default=True, metadata={"help": "Show progress bars."})
    head_kwargs: dict[str, Any] = field(
        default_factory=dict, metadata={"help": "Head options as JSON (dp: DiffusionConfig)."}
    )
    expert_ceiling: bool = field(
        default=True,
        metadata={"help": "Also evaluate the scripted expert on the same episodes (cached)."},
    )
    tune_lr: tuple[float, ...] = field(
        default=(), metadata={"help": "Learning rates of a validation search on held-out demos."}
    )
    tune_epochs: tuple[int, ...] = field(
        default=(), metadata={"help": "Epoch counts of the validation search."}
    )
    tune_holdout: float = field(
        default=0.2, metadata={"help": "Fraction of training demos held out for the search."}
    )
    method_kwargs: dict[str, Any] = field(
        default_factory=dict,
        metadata={"help": "Method options as JSON (e.g. stg: strength, sigma)."},
    )
    table_mix: tuple[str, ...] | None = field(
        default=None,
        metadata={
            "help": "Collect the training demos split evenly over these tables (e.g. id ood, "
            "or wood marble); default: the method's (vinn, class: id ood); none: id table only."
        },
    )
    store_images: bool = field(
        default=False,
        metadata={"help": "Store camera images with the demos (visual / boxes states)."},
    )
    train_device: str = field(
        default="cpu", metadata={"help": "Torch device of training (cuda for pixel methods)."}
    )

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.scene in scene_specs():  # a scene registered elsewhere: gymnasium checks it
            check_scene_keywords(self.scene, self.keywords("id"))
        method = get_method(self.method)
        get_head(self.head).parse_options(self.head_kwargs)
        method.check_head(self.head)
        method.parse_options(self.method_kwargs)
        method.check_state(self.obs_mode)
        self.method_kwargs = dict(self.method_kwargs)
        if self.table_mix is not None:
            self.table_mix = tuple(str(name) for name in self.table_mix)
        self.collect_config()  # checks the table mix (an unknown texture lists the known ones)
        if self.vec_env not in VEC_ENVS:
            raise ValueError(f"Unknown vec_env {self.vec_env!r}; choose one of {list(VEC_ENVS)}.")
        self.splits = tuple(self.splits)
        self.net_arch = tuple(int(width) for width in self.net_arch)
        self.tune_lr = tuple(float(lr) for lr in self.tune_lr)
        self.tune_epochs = tuple(int(epochs) for epochs in self.tune_epochs)
        if self.tune_lr or self.tune_epochs:
            check_validation_search(self.method, self.head)
        for name in ("n_demos", "epochs", "n_rollouts", "n_envs"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)!r}.")

    def scene_config(self) -> SceneConfig:
        """The scene part of the config."""
        names = [f.name for f in dataclasses.fields(SceneConfig)]
        return SceneConfig(**{name: getattr(self, name) for name in names})

    def collect_config(self) -> CollectConfig:
        """The collection config (training demos come from split ``id``)."""
        return CollectConfig(
            **dataclasses.asdict(self.scene_config()),
            n_demos=self.n_demos,
            seed=self.seed,
            split="id",
            cache_dir=self.cache_dir,
            progress=self.progress,
            table_mix=self.resolved_table_mix(),
            store_images=self.store_images and self.obs_mode in VISUAL_OBS_MODES,
        )

    def resolved_table_mix(self) -> tuple[str, ...]:
        """The tables the training demos come from (``()``: the ``id`` split's table only)."""
        if self.table_mix is None:
            return tuple(get_method(self.method).table_mix)
        return () if tuple(self.table_mix) == ("none",) else tuple(self.table_mix)

    def train_config(self) -> TrainConfig:
        """The training config."""
        return TrainConfig(
            method=self.method,
            head=self.head,
            epochs=self.epochs,
            batch_size=self.batch_size,
            lr=self.lr,
            loss=self.loss,
            net_arch=self.net_arch,
            train_seed=self.seed,
            progress=self.progress,
            head_kwargs=dict(self.head_kwargs),
            method_kwargs=dict(self.method_kwargs),
            device=self.train_device,
        )


def _identical_splits(config: ExperimentConfig) -> dict[str, str]:
    """Requested splits that repeat another requested split by construction for this state."""
    same_as = {}
    for split in config.splits:
        twin = same_as_by_construction(split, config.obs_mode)
        if twin is not None and twin in config.splits:
            same_as[split] = twin
    return same_as


def _with_identical(
    scores: dict[str, Any], same_as: dict[str, str], order: tuple[str, ...]
) -> dict[str, Any]:
    """The evaluated splits plus, for each one not evaluated, its twin's figures and ``same_as``.

    The twin's per-episode outcomes are not repeated; the splits keep the requested order.
    """
    out: dict[str, Any] = {}
    for split in order:
        if split in same_as:
            twin = {k: v for k, v in scores[same_as[split]].items() if k != "outcomes"}
            out[split] = {**twin, "same_as": same_as[split]}
        elif split in scores:
            out[split] = scores[split]
    return out


def run_experiment(config: ExperimentConfig, out_dir: Path | str) -> dict[str, Any]:
    """Runs one cell and writes ``out_dir/result.json`` (atomically); returns the same dict.

    Args:
        config: The cell.
        out_dir: Directory for ``result.json``, ``policy/`` and ``mask.png``.

    Returns:
        The result (see the module docstring).
    """
    start = time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    demos, cache_hit = load_or_collect(config.collect_config())
    train_config, tuning = config.train_config(), None
    if config.tune_lr or config.tune_epochs:
        tuning = tune_hyperparameters(
            train_config, demos, config.tune_lr, config.tune_epochs, config.tune_holdout
        )
        train_config = dataclasses.replace(train_config, lr=tuning.lr, epochs=tuning.epochs)
    trained = train_policy(train_config, demos, out / "policy")
    same_as = _identical_splits(config)
    splits = evaluate_splits(
        trained.policy,
        pin_visual_weights(config.scene_config(), trained.metadata.get("visual")),
        [split for split in config.splits if split not in same_as],
        config.n_rollouts,
        seed=config.seed,
        n_envs=config.n_envs,
        vec_env=config.vec_env,
        progress=config.progress,
    )
    splits = _with_identical(splits, same_as, config.splits)
    expert = (
        expert_ceiling(
            config.scene_config(),
            [split for split in config.splits if split not in same_as],
            config.n_rollouts,
            seed=config.seed,
            n_envs=config.n_envs,
            cache_dir=config.cache_dir,
        )
        if config.expert_ceiling
        else None
    )
    if expert is not None:
        expert = _with_identical(expert, same_as, config.splits)
    summary = mask_summary(trained.policy, demos.layout, demos.observations().std(axis=0))
    heatmap = write_mask_heatmap(
        trained.policy, demos.layout, out / "mask.png", title=f"{config.method} on {config.scene}"
    )
    result: dict[str, Any] = {
        "config": dataclasses.asdict(config),
        "splits": splits,
        "expert": expert,
        "importance": summary["importance"] if summary else None,
        "auroc": summary["auroc"] if summary else None,
        "auroc_undefined": summary["auroc_undefined"] if summary else None,
        "informative": summary["informative"] if summary else None,
        "collapse": summary["collapse"] if summary else None,
        "demos": {
            "cache_hit": cache_hit,
            "path": str(demos.path) if demos.path else None,
            **{key: demos.manifest.get(key) for key in ("attempts", "discarded", "n_transitions")},
            "table_mix": demos.manifest.get("table_mix"),
        },
        "train": {
            "final_loss": trained.metadata["final_loss"],
            "train_time_s": trained.metadata["train_time_s"],
            "epochs": train_config.epochs,
            "lr": train_config.lr,
        },
        "tuning": tuning.to_dict() if tuning else None,
        "heatmap": heatmap.name if heatmap else None,
        "visual": demos.manifest.get("visual"),
        "versions": package_versions(),
        "wall_time_s": round(time.perf_counter() - start, 3),
    }
    atomic_write_json(out / RESULT_FILE, result)
    return result
