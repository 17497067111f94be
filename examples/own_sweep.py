"""A sweep of your own: a grid of scenes x methods x seeds, run resumably, then the report.

The grid is plain data (the same keys as a YAML file under ``benchmarks/sweeps/``, given here as a
dict); every cell collects its demonstrations (cached), trains, evaluates each split and writes
``cells/<cell_id>/result.json``. Running it again skips the finished cells. The report holds a
CSV, a Markdown Table 1 with statistics, and figures.

Run it with ``uv run python examples/own_sweep.py [OUT_DIR]`` (default ``results/own_sweep``);
``TRANSMASK_TINY=1`` runs it at a tiny size (what ``tests/test_examples.py`` does). From the
command line the same sweep is ``transmask-gym sweep FILE.yaml --out DIR --report``.
"""

import os
import sys
from pathlib import Path

from transmask_gym.sweep import run_sweep, write_report
from transmask_gym.sweep.spec import parse_sweep

TINY = os.environ.get("TRANSMASK_TINY") == "1"
scenes = ["TransMask/metaworld-pick-place-v0", "TransMask/metaworld-push-v0"]
splits = ["id", "ood-distractors", "ood-target"]
if TINY:
    scenes, splits = scenes[:1], splits[:2]
out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path("results/own_sweep")

sweep = parse_sweep(
    {
        "name": "own",
        "grid": {
            "scenes": scenes,
            "methods": ["bc", "transmask"],
            "heads": ["mlp"],
            "n_demos": [2 if TINY else 50],
            "seeds": [0] if TINY else [0, 1, 2],
        },
        "settings": {
            "epochs": 1 if TINY else 300,
            "n_rollouts": 1 if TINY else 50,
            "splits": splits,
            "scene_kwargs": {"distractors": 2 if TINY else 4},
            "experiment": {"n_envs": 1, "expert_ceiling": not TINY},
        },
    },
    source="own_sweep.py",
)
summary = run_sweep(sweep, out, workers=1, progress=False)
print(f"{summary.total} cells, {summary.skipped} already done, {len(summary.outcomes)} run now")
report = write_report(out)
print("report:", report.markdown)
print(report.markdown.read_text()[:1500])
