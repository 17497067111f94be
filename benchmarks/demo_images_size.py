"""Size of the camera images stored with demonstrations: compressed archive against raw uint8.

Usage:
    uv run python benchmarks/demo_images_size.py [--scene TransMask/metaworld-pick-place-v0]
        [--size 84] [--demos 3] [--distractors 4]

Collects ``--demos`` expert demonstrations with ``store_images=True`` (``obs_mode="boxes"`` with
projected boxes: the stored RGB frames are the same as in the ``"visual"`` mode, without the
ResNet cost) into a temporary cache, and reports the bytes of ``images.npz`` and of the raw
uint8 frames (both cameras), per 100-step episode, and their ratio (the baseline is the raw
size of the same frames). Results go to ``benchmarks/out/demo_images_size.json``.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from benchmarks._timing import write_results
from transmask_gym.data import CollectConfig, load_or_collect

OUT = Path(__file__).parent / "out" / "demo_images_size.json"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="TransMask/metaworld-pick-place-v0")
    parser.add_argument("--size", type=int, default=84)
    parser.add_argument("--demos", type=int, default=3)
    parser.add_argument("--distractors", type=int, default=4)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as cache:
        config = CollectConfig(
            scene=args.scene,
            n_demos=args.demos,
            distractors=args.distractors,
            obs_mode="boxes",
            scene_kwargs={"image_size": args.size, "box_source": "projected"},
            cache_dir=cache,
            progress=False,
            store_images=True,
        )
        demos, _ = load_or_collect(config)
        entry = demos.manifest["images"]
        frames = demos.n_transitions + len(demos.trajectories)  # T_i + 1 frames per episode
        per_100 = 100.0 / frames
        compressed = entry["file"]["bytes"] * per_100
        raw = entry["raw_bytes"] * per_100
    payload = {
        "scene": args.scene,
        "image_size": args.size,
        "cameras": entry["roles"],
        "episodes": len(demos.trajectories),
        "frames": frames,
        "compressed_bytes_per_100_steps": round(compressed),
        "raw_bytes_per_100_steps": round(raw),
        "ratio_compressed_to_raw": round(compressed / raw, 4),
    }
    print(
        f"{args.scene} {args.size}x{args.size}, {len(entry['roles'])} cameras, "
        f"{payload['episodes']} episodes / {frames} frames: per 100-step episode "
        f"{compressed / 1e6:.2f} MB compressed vs {raw / 1e6:.2f} MB raw "
        f"(ratio {compressed / raw:.3f} against raw uint8)"
    )
    write_results(OUT, f"{args.scene}@{args.size}", payload)


if __name__ == "__main__":
    main()
