"""Why a mask can cost extrapolation: the scale of ``z``, the head's gain, open-loop OOD error.

Usage:
    uv run python benchmarks/mask_extrapolation.py [--scene TransMask/metaworld-pick-place-v0]
        [--demos 20] [--epochs 100] [--seeds 0 1] [--methods bc transmask transmask-l2 ...]

Per method and seed it trains on ``--demos`` ID demonstrations (0 distractors: the mask has
nothing to remove) and measures, without rollouts:

- ``z_std``: median over elements of the standard deviation of the head's input ``z`` on the
  training states (1 for plain BC, whose ``z`` is the standardised state);
- ``gain``: the spectral norm of the head's first layer times ``z_std`` (how strongly a unit
  change of a standardised element moves the first hidden layer);
- ``effective_rank`` of ``M``;
- ``mse_id`` / ``mse_ood_target``: open-loop action error (policy scale) on held-out expert
  demonstrations of split ``id`` and of split ``ood-target`` (target and goal beyond the
  training region): the extrapolation error before any compounding in a rollout.

It answers whether the mask shrinks ``z`` (dense softmax rows average many elements) so that
the head learns large weights that amplify out-of-region inputs. Results go to
``benchmarks/out/mask_extrapolation.json``.
"""

from __future__ import annotations

import argparse
import warnings
from pathlib import Path

import numpy as np
import torch

import transmask_gym  # noqa: F401  (registers the scenes)
from benchmarks._timing import write_results
from transmask_gym.data.cache import load_or_collect
from transmask_gym.data.collect import CollectConfig
from transmask_gym.masking import TransMask, collapse_diagnostics
from transmask_gym.training.bc_train import TrainConfig, train_bc
from transmask_gym.training.tune import heldout_mse

OUT = Path(__file__).parent / "out" / "mask_extrapolation.json"


def measure(policy, demos_train, demos_id, demos_ood) -> dict[str, float]:
    """The diagnostics of one trained policy."""
    states = torch.as_tensor(np.concatenate([t.obs[:-1] for t in demos_train.trajectories]))
    extractor = policy.features_extractor
    with torch.no_grad():
        z = extractor(states)
        z_std = float(z.std(dim=0).median())
        first = next(m for m in policy.mlp_extractor.policy_net.modules() if hasattr(m, "weight"))
        gain = float(torch.linalg.matrix_norm(first.weight, ord=2)) * z_std
    rank = (
        collapse_diagnostics(extractor.mask()).effective_rank
        if isinstance(extractor, TransMask)
        else float("nan")
    )
    return {
        "z_std": z_std,
        "gain": gain,
        "effective_rank": rank,
        "mse_id": heldout_mse(policy, demos_id),
        "mse_ood_target": heldout_mse(policy, demos_ood),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--scene", default="TransMask/metaworld-pick-place-v0")
    parser.add_argument("--demos", type=int, default=20)
    parser.add_argument("--epochs", type=int, default=100)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    parser.add_argument(
        "--methods", nargs="+", default=["bc", "transmask", "transmask-l2", "transmask-sparsemax"]
    )
    args = parser.parse_args()
    torch.set_num_threads(1)
    base = {"scene": args.scene, "distractors": 0, "progress": False}
    results: dict[str, dict[str, dict[str, float]]] = {}
    for seed in args.seeds:
        train = load_or_collect(CollectConfig(**base, n_demos=args.demos, seed=seed))[0]
        held = load_or_collect(CollectConfig(**base, n_demos=10, seed=1000 + seed))[0]
        ood = load_or_collect(
            CollectConfig(**base, n_demos=10, seed=1000 + seed, split="ood-target")
        )[0]
        for method in args.methods:
            config = TrainConfig(method=method, epochs=args.epochs, train_seed=seed, progress=False)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                trained = train_bc(config, train)
            row = measure(trained.policy, train, held, ood)
            row["final_loss"] = float(trained.metadata["final_loss"])
            results.setdefault(method, {})[f"seed{seed}"] = row
            ratio = row["mse_ood_target"] / row["mse_id"]
            print(
                f"seed {seed} {method:24s} z_std {row['z_std']:.3f}  gain {row['gain']:7.2f}  "
                f"rank {row['effective_rank']:5.2f}  mse id {row['mse_id']:.4f}  "
                f"ood-target {row['mse_ood_target']:.4f}  (x{ratio:.1f})",
                flush=True,
            )
    write_results(OUT, args.scene, {"args": vars(args), "results": results})


if __name__ == "__main__":
    main()
