"""The ``transmask-gym rl`` subcommand: where the run goes, and the function the CLI calls.

- :class:`RLOutput`: the run directory.
- :func:`run_rl_command`: trains, prints the final success rates, returns the exit status.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from transmask_gym.data.scene_config import SceneConfig
from transmask_gym.rl.config import RLConfig
from transmask_gym.rl.train import train_rl
from transmask_gym.training.evaluate import EvalConfig

__all__ = ["RLOutput", "run_rl_command"]


@dataclass
class RLOutput:
    """Where ``rl`` writes.

    Attributes:
        out: The run directory (model, curve, figures, checkpoints, TensorBoard logs).
    """

    out: str = field(default="results/rl", metadata={"help": "Run directory of the RL run."})


def run_rl_command(
    scene: SceneConfig, config: RLConfig, evaluation: EvalConfig, output: RLOutput
) -> int:
    """Runs :func:`~transmask_gym.rl.train_rl` and prints the final success per split."""
    run = train_rl(scene, config, evaluation, output.out, progress=evaluation.progress)
    final = ", ".join(f"{split} {rate:.2f}" for split, rate in run.final_success().items())
    print(
        f"{config.algorithm} + {config.extractor} on {scene.scene}: {run.model.num_timesteps} "
        f"steps, success {final} -> {output.out}"
    )
    return 0
