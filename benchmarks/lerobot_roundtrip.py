"""Does the LeRobot import lose anything? An exported Meta-World set trained back through --dataset.

Usage:
    uv run python benchmarks/lerobot_roundtrip.py [--scene TransMask/metaworld-pick-place-v0]
        [--demos 100] [--epochs 100] [--method transmask] [--head mlp] [--rollouts 30]
        [--seed 0] [--work DIR]

Steps, all through the ``transmask-gym`` command itself (``transmask_gym.cli.main``):

1. ``collect`` ``--demos`` expert demonstrations into a cache under ``--work``;
2. ``export --format lerobot`` them (the files written and their sizes are recorded);
3. the import alone, ``load_lerobot`` of that directory, timed (median of 5 reads);
4. ``train`` the same method and head with the same ``--train-seed`` twice: on the cached
   (native) set and with ``--dataset`` on the export; the two policies' parameters are compared
   tensor by tensor;
5. ``evaluate`` both on the ``id`` and ``ood`` splits with the same evaluation seed.

The import loses nothing when the parameters are identical and so are the success rates.
Results go to ``benchmarks/out/lerobot_roundtrip.json`` (section: the scene, method and head).
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from benchmarks._timing import write_results
from transmask_gym.cli import main as cli
from transmask_gym.lerobot import load_lerobot
from transmask_gym.training import TrainedPolicy

OUT = Path(__file__).parent / "out" / "lerobot_roundtrip.json"


def _same_parameters(first: Path, second: Path) -> bool:
    a = TrainedPolicy.load(first).policy.state_dict()
    b = TrainedPolicy.load(second).policy.state_dict()
    return a.keys() == b.keys() and all(torch.equal(a[key], b[key]) for key in a)


def _evaluate(run: Path, rollouts: int) -> dict[str, float]:
    argv = ["evaluate", "--policy", str(run), "--n-rollouts", str(rollouts), "--no-progress"]
    assert cli(argv) == 0
    splits = json.loads((run / "evaluation.json").read_text())["splits"]
    return {split: numbers["success_rate"] for split, numbers in splits.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="TransMask/metaworld-pick-place-v0")
    parser.add_argument("--demos", type=int, default=100)
    parser.add_argument("--epochs", type=int, default=100)
    parser.add_argument("--method", default="transmask")
    parser.add_argument("--head", default="mlp")
    parser.add_argument("--rollouts", type=int, default=30)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--work", default=None, help="Working directory (default: a temp dir).")
    args = parser.parse_args()
    work = Path(args.work or tempfile.mkdtemp(prefix="lerobot_roundtrip_"))
    collect = ["--scene", args.scene, "--n-demos", str(args.demos), "--seed", str(args.seed)]
    collect += ["--cache-dir", str(work / "cache"), "--no-progress"]
    train = ["--method", args.method, "--head", args.head, "--epochs", str(args.epochs)]
    train += ["--train-seed", str(args.seed), "--no-progress"]
    dataset, native, imported = work / "dataset", work / "native", work / "imported"

    assert cli(["collect", *collect]) == 0
    start = time.perf_counter()
    assert cli(["export", "--format", "lerobot", "--out", str(dataset), *collect]) == 0
    export_s = time.perf_counter() - start
    files = {
        path.relative_to(dataset).as_posix(): path.stat().st_size
        for path in sorted(dataset.rglob("*"))
        if path.is_file()
    }
    import_s = []
    for _ in range(5):
        start = time.perf_counter()
        demos = load_lerobot(dataset)
        import_s.append(time.perf_counter() - start)

    assert cli(["train", *collect, *train, "--out", str(native)]) == 0
    assert cli(["train", "--dataset", str(dataset), *train, "--out", str(imported)]) == 0
    same = _same_parameters(native, imported)
    success = {
        "native": _evaluate(native, args.rollouts),
        "dataset": _evaluate(imported, args.rollouts),
    }
    payload = {
        "command": "uv run python benchmarks/lerobot_roundtrip.py "
        + " ".join(f"--{k} {v}" for k, v in vars(args).items() if k != "work"),
        "episodes": len(demos.trajectories),
        "frames": demos.n_transitions,
        "files": files,
        "total_bytes": sum(files.values()),
        "export_s": round(export_s, 3),
        "import_s_median": round(float(np.median(import_s)), 4),
        "import_s_all": [round(value, 4) for value in import_s],
        "identical_parameters": same,
        "success": success,
        "same_success": success["native"] == success["dataset"],
        "cpu_count": os.cpu_count(),
    }
    write_results(OUT, f"{args.scene}/{args.method}/{args.head}", payload)
    print(json.dumps(payload, indent=2))


if __name__ == "__main__":
    main()
