"""Held-out tables: generated textures, the ``ood-texture-unseen`` split and the training mix."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from transmask_gym.data.table_mix import resolve_table_mix, scene_tables
from transmask_gym.scenes.generated_tables import GENERATED_TABLES, generated_table_image
from transmask_gym.scenes.metaworld.tasks import (
    METAWORLD_MIX_TABLES,
    METAWORLD_PRESETS,
    METAWORLD_UNSEEN_TABLES,
)
from transmask_gym.scenes.options import factor_presets, same_as_by_construction
from transmask_gym.scenes.robosuite.presets import (
    MIX_TABLES,
    ROBOSUITE_PRESETS,
    TABLE_TEXTURES,
    UNSEEN_TABLES,
)
from transmask_gym.sweep.spec import expand_cells, load_sweep

ROOT = Path(__file__).resolve().parents[1]
SCENES = ("TransMask/metaworld-pick-place-v0", "TransMask/robosuite-lift-v0")


def test_generated_textures_are_seeded_and_distinct() -> None:
    images = [generated_table_image(name, size=32) for name in GENERATED_TABLES]
    assert all(image.shape == (32, 32, 3) and image.dtype == np.uint8 for image in images)
    assert all(
        (image == generated_table_image(n, 32)).all()
        for n, image in zip(GENERATED_TABLES, images, strict=True)
    )
    means = np.array([image.reshape(-1, 3).mean(axis=0) for image in images])
    # Every pair differs in mean colour by more than a few grey levels, and none is flat.
    gaps = np.abs(means[:, None] - means[None, :]).max(axis=2)[np.triu_indices(len(images), 1)]
    assert gaps.min() > 5.0
    assert min(image.std() for image in images) > 5.0
    with pytest.raises(ValueError, match="generated tables"):
        generated_table_image("gen-99")
    with pytest.raises(ValueError, match="size >= 8"):
        generated_table_image("gen-0", size=4)


@pytest.mark.parametrize("scene", SCENES)
def test_unseen_tables_are_in_no_training_mix_or_preset(scene: str) -> None:
    tables = scene_tables(scene)
    presets = METAWORLD_PRESETS if "metaworld" in scene else ROBOSUITE_PRESETS
    unseen = set(presets["ood-texture-unseen"].table)
    assert unseen == set(tables.unseen) and len(unseen) >= 4
    assert set(tables.mix) <= set(tables.known) and unseen <= set(tables.known)
    trained_on = {tables.id, tables.ood, *tables.mix}
    for split, preset in presets.items():
        if split != "ood-texture-unseen":
            trained_on |= {preset.table} if isinstance(preset.table, str) else set(preset.table)
    assert not unseen & trained_on
    assert tables.ood not in tables.mix  # ood-texture is held out by the mix too
    mix = resolve_table_mix(scene, ("mix",))
    assert mix == tables.mix and mix[0] == tables.id and len(mix) >= 9
    assert resolve_table_mix(scene, ("mix", tables.ood)) == (*tables.mix, tables.ood)
    with pytest.raises(ValueError, match="two different tables"):
        resolve_table_mix(scene, ("mix", "id"))


def test_the_mixes_and_held_out_tables_are_the_named_ones() -> None:
    assert METAWORLD_UNSEEN_TABLES == GENERATED_TABLES[8:]
    assert set(METAWORLD_MIX_TABLES) >= set(GENERATED_TABLES[:8])
    import robosuite

    folder = os.path.join(os.path.dirname(robosuite.__file__), "models", "assets", "textures")
    for name in (*MIX_TABLES, *UNSEEN_TABLES):
        assert name in TABLE_TEXTURES and os.path.isfile(os.path.join(folder, f"{name}.png"))
    assert same_as_by_construction("ood-texture-unseen", "privileged") == "id"
    assert same_as_by_construction("ood-texture-unseen", "visual") is None


def test_factor_presets_refuse_a_training_table_as_unseen() -> None:
    with pytest.raises(ValueError, match="unseen_tables"):
        factor_presets(
            id_table="wood",
            ood_table="marble",
            id_radius=0.1,
            ood_radius=0.2,
            unseen_tables=("marble",),
        )
    with pytest.raises(ValueError, match="unseen_tables"):
        factor_presets(
            id_table="wood", ood_table="marble", id_radius=0.1, ood_radius=0.2, unseen_tables=()
        )


def test_metaworld_unseen_split_renders_the_generated_tables() -> None:
    from transmask_gym.scenes.metaworld.scene import MetaWorldScene

    env = MetaWorldScene(
        "pick-place-v3",
        distractors=0,
        split="ood-texture-unseen",
        render_mode="rgb_array",
        width=48,
        height=48,
    )
    drawn = {env.reset(seed=seed)[1]["table"] for seed in range(12)}
    assert drawn <= set(METAWORLD_UNSEEN_TABLES) and len(drawn) >= 2
    table = np.isin(env.render_segmentation()[..., 0], env.object_geoms["table"])
    colours = {}
    for name in ("wood", "gen-8", "gen-11"):
        env.set_table(name)
        colours[name] = env.render()[table].astype(float).mean(axis=0)
    # The generated textures reach the image: the table's mean colour moves with the texture.
    assert np.abs(colours["gen-8"] - colours["wood"]).max() > 20.0
    assert np.abs(colours["gen-11"] - colours["gen-8"]).max() > 20.0
    env.close()


def test_texture_sweep_parses_for_one_table_and_the_mix() -> None:
    import yaml

    queue = yaml.safe_load((ROOT / "benchmarks" / "queue.yaml").read_text())
    entries = [e for e in queue if e["file"].endswith("texture_visual.yaml")]
    assert len(entries) == 2
    names, mixes = set(), set()
    for entry in entries:
        spec = load_sweep(ROOT / entry["file"], entry.get("set", []))
        assert set(spec.grid.states) == {"visual", "boxes"}
        assert set(spec.grid.methods) == {"bc", "transmask-softmax", "transmask", "oracle"}
        assert spec.grid.seeds == (0, 1, 2) and "ood-texture-unseen" in spec.settings.splits
        configs = [cell.experiment_config() for cell in expand_cells(spec)]
        names.add(spec.name)
        mixes |= {config.resolved_table_mix() for config in configs}
    assert names == {"texture_visual", "texture_visual_mix"}
    assert mixes == {(), ("mix",)}


def test_robosuite_unseen_split_draws_its_held_out_textures() -> None:
    from transmask_gym.scenes.robosuite.scene import RobosuiteScene

    env = RobosuiteScene("Lift", distractors=1, split="ood-texture-unseen")
    drawn = {env.reset(seed=seed)[1]["table"] for seed in range(8)}
    assert drawn <= set(UNSEEN_TABLES) and len(drawn) >= 3
    env.close()


def test_every_queue_entry_loads_and_entries_sharing_a_store_share_its_settings() -> None:
    # A narrower entry (fewer methods, first) may feed a store another entry fills, but two
    # entries that put different settings into one store would mix configs in its tables.
    import yaml

    queue = yaml.safe_load((ROOT / "benchmarks" / "queue.yaml").read_text())
    settings: dict[str, object] = {}
    for entry in queue:
        spec = load_sweep(ROOT / entry["file"], entry.get("set", []))
        assert settings.setdefault(spec.name, spec.settings) == spec.settings, spec.name
    assert {"texture_goal", "texture_goal_mix", "texture_goal_boxes"} <= set(settings)
