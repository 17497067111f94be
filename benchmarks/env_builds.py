"""Environment builds of one cell's evaluation: with the compiled-model cache against without.

Usage:
    uv run python benchmarks/env_builds.py [--scenes ...] [--n-envs 4] [--splits id ood ...]

For each scene (default: Meta-World pick-place and robosuite Lift, 4 distractors) it builds the
evaluation environments of one cell, ``n_envs`` per split for every split (default: the six
factor splits, 24 builds, what :func:`~transmask_gym.training.evaluate.evaluate_splits` builds
for a cell), once with the model cache off (``TRANSMASK_GYM_MODEL_CACHE=0``: every build
compiles, the previous behaviour, the baseline) and once with it on (starting empty), and prints
the seconds of each and their ratio, measured in the same run. Each environment is reset once
and closed. Results go to ``benchmarks/out/env_builds.json``.
"""

from __future__ import annotations

import argparse
import os
import time
import warnings
from pathlib import Path
from typing import Any

import transmask_gym  # noqa: F401  (registers the scenes)
from benchmarks._timing import write_results
from transmask_gym.data.scene_config import SceneConfig, make_scene_env
from transmask_gym.scenes.model_cache import (
    MODEL_CACHE_ENV_VAR,
    clear_model_cache,
    model_cache_info,
)
from transmask_gym.scenes.options import FACTOR_SPLITS

OUT = Path(__file__).parent / "out" / "env_builds.json"
SCENES = ("TransMask/metaworld-pick-place-v0", "TransMask/robosuite-lift-v0")


def build_seconds(scene: SceneConfig, splits: list[str], n_envs: int, cache: bool) -> float:
    """Seconds to build (and reset once) ``n_envs`` environments of every split."""
    os.environ[MODEL_CACHE_ENV_VAR] = "1" if cache else "0"
    clear_model_cache()
    start = time.perf_counter()
    for split in splits:
        for index in range(n_envs):
            env = make_scene_env(scene, split)
            env.reset(seed=index)
            env.close()
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--scenes", nargs="+", default=list(SCENES))
    parser.add_argument("--splits", nargs="+", default=list(FACTOR_SPLITS))
    parser.add_argument("--n-envs", type=int, default=4)
    args = parser.parse_args()
    previous = os.environ.get(MODEL_CACHE_ENV_VAR)
    for scene_id in args.scenes:
        scene = SceneConfig(scene=scene_id, distractors=4)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            make_scene_env(scene, "id").close()  # imports and first-use costs, untimed
            fresh = build_seconds(scene, args.splits, args.n_envs, cache=False)
            cached = build_seconds(scene, args.splits, args.n_envs, cache=True)
        info = model_cache_info()
        builds = len(args.splits) * args.n_envs
        result: dict[str, Any] = {
            "splits": args.splits,
            "builds": builds,
            "fresh_s": fresh,
            "cached_s": cached,
            "ratio_cached_to_fresh": cached / fresh,
            "compiles_cached": info["misses"],
            "load_average": os.getloadavg(),
        }
        print(
            f"{scene_id}: {builds} builds ({len(args.splits)} splits x {args.n_envs} envs): "
            f"fresh {fresh:.1f} s ({fresh / builds:.3f} s each), cached {cached:.1f} s "
            f"({cached / builds:.3f} s each, {info['misses']} compiles), "
            f"ratio {cached / fresh:.2f}x"
        )
        write_results(OUT, scene_id, result)
    if previous is None:
        os.environ.pop(MODEL_CACHE_ENV_VAR, None)
    else:
        os.environ[MODEL_CACHE_ENV_VAR] = previous
    print(f"load average {os.getloadavg()}; wrote {OUT}")


if __name__ == "__main__":
    main()
