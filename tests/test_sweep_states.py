"""The sweep's ``states`` axis: one cell per observation mode, visual keywords only where used."""

from __future__ import annotations

import pytest

from transmask_gym.sweep.spec import SweepSpecError, expand_cells, load_sweep, parse_sweep

SCENE = "TransMask/metaworld-pick-place-v0"


def spec(states: list[str] | None, **scene_kwargs: object) -> dict[str, object]:
    grid: dict[str, object] = {
        "scenes": [SCENE],
        "methods": ["bc"],
        "heads": ["mlp"],
        "n_demos": [2],
        "seeds": [0],
    }
    if states is not None:
        grid["states"] = states
    return {"grid": grid, "settings": {"epochs": 1, "n_rollouts": 1, "scene_kwargs": scene_kwargs}}


def test_states_axis_makes_one_cell_per_state_with_its_own_id() -> None:
    cells = expand_cells(parse_sweep(spec(["privileged", "boxes", "visual"], image_size=64)))
    assert [c.cell_id for c in cells] == [
        "metaworld-pick-place-v0__bc__mlp__n2__seed0",
        "metaworld-pick-place-v0__bc__mlp__n2__seed0__boxes",
        "metaworld-pick-place-v0__bc__mlp__n2__seed0__visual",
    ]
    assert [c.state_type for c in cells] == ["privileged", "boxes", "visual"]
    assert "image_size" not in cells[0].scene_kwargs
    assert cells[2].experiment_config().scene_kwargs == {"image_size": 64}
    assert cells[1].demo_key != cells[2].demo_key


def test_without_states_the_cells_keep_their_ids() -> None:
    (cell,) = expand_cells(parse_sweep(spec(None)))
    assert cell.cell_id == "metaworld-pick-place-v0__bc__mlp__n2__seed0"


def test_states_axis_errors_name_the_key() -> None:
    with pytest.raises(SweepSpecError, match=r"grid.states\[0\]: unknown state 'rgbd'"):
        parse_sweep(spec(["rgbd"]))
    with pytest.raises(SweepSpecError, match=r"grid\.states sets the observation mode"):
        parse_sweep(spec(["boxes"], obs_mode="visual"))


def test_the_paper_visual_sweep_file_validates() -> None:
    sweep = load_sweep("benchmarks/sweeps/paper_visual.yaml")
    assert sweep.grid.states == ("privileged", "boxes", "visual")
    assert len(expand_cells(sweep)) == 6 * 3 * 3 * 3


def test_a_spec_round_trips_through_its_dict_with_and_without_states() -> None:
    for states in (None, ["boxes", "visual"]):
        parsed = parse_sweep(spec(states))
        assert parse_sweep(parsed.to_dict()) == parsed
