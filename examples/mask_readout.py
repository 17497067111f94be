"""The pipeline end to end, the mask's read-out and heat map, and the mask for any learner.

Trains the default ``transmask`` method through the pipeline (``load_or_collect`` ->
``train_policy`` into a run directory), prints the read-out (importance per group and how well it
separates the layout's relevant elements from the irrelevant ones: AUROC), writes the heat map of
``M`` to a PNG, then hands the learnt mask to any learner with ``MaskObservation``.

Run it with ``uv run python examples/mask_readout.py [OUT_DIR]`` (default ``results/mask_readout``);
``TRANSMASK_TINY=1`` runs it at a tiny size (what ``tests/test_examples.py`` does). The region
between the ``readme-mask-observation`` markers is the README's third snippet (without the
lines marked ``tiny``, which point it at this script's output directory).
"""

# ruff: noqa: E402  (the README snippet below imports what it uses, after the training part)
import os
import sys
from pathlib import Path

import gymnasium as gym

import transmask_gym  # noqa: F401  (registers the TransMask/... scenes)
from transmask_gym.data import CollectConfig, load_or_collect
from transmask_gym.training import TrainConfig, mask_summary, train_policy, write_mask_heatmap

TINY = os.environ.get("TRANSMASK_TINY") == "1"
out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path("results/mask_readout")
scene = "TransMask/metaworld-pick-place-v0"

demos, _ = load_or_collect(
    CollectConfig(scene=scene, n_demos=2 if TINY else 50, distractors=4, progress=False)
)
trained = train_policy(
    TrainConfig(method="transmask", epochs=1 if TINY else 300, progress=False),
    demos,
    out_dir=out / "train",
)
layout = gym.make(scene).get_wrapper_attr("state_layout")
summary = mask_summary(trained.policy, layout)
if summary is None:
    raise SystemExit("This method has no importance read-out.")
print("importance per group:", summary["importance"])
print("element AUROC (relevant vs not):", summary["auroc"])
print("heat map:", write_mask_heatmap(trained.policy, layout, out / "mask.png"))

# region: readme-mask-observation
import gymnasium as gym

from transmask_gym.rl import MaskObservation

run_dir = "results/mask_readout/train"  # any BC or RL run directory (`transmask-gym train --out`)
# region: tiny
run_dir = str(out / "train")  # where this script trained (an argument may move it)
# endregion: tiny
env = MaskObservation(gym.make("TransMask/metaworld-pick-place-v0"), run_dir, mode="select")
obs, info = env.reset(seed=0)  # only the elements the mask reads, with their layout:
print(env.get_wrapper_attr("state_layout").names)  # or mode="soft": z = M s, the features
# endregion: readme-mask-observation
