"""The ``transmask-gym`` command, in-process: the whole loop at tiny size, the demo, bad input."""

from __future__ import annotations

import dataclasses
import json
import shutil
from pathlib import Path

import pytest

from transmask_gym.cli import COMMANDS, build_parser, main
from transmask_gym.data.storage import DATA_FILE

METAWORLD = "TransMask/metaworld-pick-place-v0"
ROBOSUITE = "TransMask/robosuite-lift-v0"
#: Episode limits for the whole loop: a policy trained for one epoch fails and runs the whole
#: horizon (500 and 200 steps), while the experts finish in 43-57 (pick-place) and ~32 (Lift).
HORIZONS = {METAWORLD: 100, ROBOSUITE: 60}


def _common(scene: str, cache: Path) -> list[str]:
    return [
        "--scene",
        scene,
        "--n-demos",
        "2",
        "--seed",
        "0",
        "--cache-dir",
        str(cache),
        "--scene-kwargs",
        json.dumps({"max_episode_steps": HORIZONS[scene]}),
        "--no-progress",
    ]


def _whole_loop(scene: str, root: Path, capsys: pytest.CaptureFixture[str]) -> Path:
    cache, run = root / "cache", root / "run"
    assert main(["collect", *_common(scene, cache)]) == 0
    assert "collected: 2 demos" in capsys.readouterr().out
    assert main(["collect", *_common(scene, cache)]) == 0
    assert "cache hit: 2 demos" in capsys.readouterr().out
    train = ["train", *_common(scene, cache), "--method", "transmask", "--epochs", "1"]
    assert main([*train, "--batch-size", "16", "--out", str(run)]) == 0
    assert "cache hit" not in capsys.readouterr().err
    evaluate = ["evaluate", "--policy", str(run), "--n-rollouts", "1", "--n-envs", "1"]
    assert main([*evaluate, "--no-progress"]) == 0
    printed = capsys.readouterr().out
    assert "id: " in printed and "ood: " in printed
    result = json.loads((run / "evaluation.json").read_text())
    assert {split: result["splits"][split]["episodes"] for split in ("id", "ood")} == {
        "id": 1,
        "ood": 1,
    }
    layout = json.loads((run / "training.json").read_text())["state_layout"]
    assert list(result["importance"]) == [group["name"] for group in layout["groups"]]
    return run


@pytest.fixture(scope="module")
def metaworld_loop(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("metaworld")


def _metaworld_run(root: Path, capsys: pytest.CaptureFixture[str]) -> Path:
    """The Meta-World loop's run directory, running the loop first if no test has yet."""
    run = root / "run"
    return run if (run / "evaluation.json").exists() else _whole_loop(METAWORLD, root, capsys)


def test_whole_loop_on_metaworld(metaworld_loop: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _metaworld_run(metaworld_loop, capsys)


@pytest.mark.slow
def test_whole_loop_on_robosuite(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _whole_loop(ROBOSUITE, tmp_path, capsys)


def _error(argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    assert exit_info.value.code == 2
    return capsys.readouterr().err


def test_policy_whose_n_does_not_match_the_scene(
    metaworld_loop: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = _metaworld_run(metaworld_loop, capsys)
    message = _error(
        ["evaluate", "--policy", str(run), "--distractors", "2", "--no-progress"], capsys
    )
    assert "n=42" in message and "Traceback" not in message


def test_missing_and_truncated_demo_files(
    metaworld_loop: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    missing = _error(["train", "--demos", str(tmp_path / "nowhere"), "--no-progress"], capsys)
    assert "does not exist" in missing and "collect again" in missing
    _metaworld_run(metaworld_loop, capsys)
    (cached,) = (metaworld_loop / "cache").iterdir()
    damaged = tmp_path / "damaged"
    shutil.copytree(cached, damaged)
    data = damaged / DATA_FILE
    data.write_bytes(data.read_bytes()[:-64])
    truncated = _error(["train", "--demos", str(damaged), "--out", str(tmp_path / "r")], capsys)
    assert "truncated" in truncated and str(damaged) in truncated


def test_unknown_scene_and_method(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    scene = _error(
        ["collect", "--scene", "TransMask/nope-v0", "--cache-dir", str(tmp_path)], capsys
    )
    assert "known scenes" in scene and METAWORLD in scene
    method = _error(["train", "--method", "nope", "--cache-dir", str(tmp_path)], capsys)
    assert "known methods" in method and "transmask-sparsemax" in method
    head = _error(["train", "--head", "diffusion", "--cache-dir", str(tmp_path)], capsys)
    assert "known heads" in head


def test_a_scene_keyword_the_scene_does_not_take(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["collect", "--n-demos", "1", "--no-progress", "--cache-dir", str(tmp_path)]
    message = _error([*argv, "--scene-kwargs", '{"hard_reset": true}'], capsys)
    assert "unknown scene keyword 'hard_reset' for MetaWorldScene; allowed: [" in message
    assert "'distractor_range'" in message and "'image_size'" in message


def test_policy_directory_that_is_not_one(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    message = _error(["evaluate", "--policy", str(tmp_path)], capsys)
    assert "policy.json (or a legacy policy.pt) and training.json are missing" in message


def test_help_explains_every_option(capsys: pytest.CaptureFixture[str]) -> None:
    parser = build_parser()
    for name, command in COMMANDS.items():
        with pytest.raises(SystemExit):
            parser.parse_args([name, "--help"])
        text = capsys.readouterr().out
        for config in command.configs:
            for spec in dataclasses.fields(config):
                positional = spec.metadata.get("positional", False)
                option = spec.name.upper() if positional else f"--{spec.name.replace('_', '-')}"
                assert option in text, (name, option)
                assert spec.metadata.get("help"), (config.__name__, spec.name)


def test_demo_at_tiny_size(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "demo"
    argv = ["demo", "--n-demos", "2", "--epochs", "1", "--n-rollouts", "1", "--n-envs", "1"]
    argv += ["--out-dir", str(out), "--cache-dir", str(tmp_path / "cache"), "--no-progress"]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    assert "bc" in printed and "transmask" in printed and "/1)" in printed
    document = json.loads((out / "demo.json").read_text())
    assert set(document["summary"]) == {"bc", "transmask"}
    assert document["summary"]["bc"]["auroc"] is None
    assert 0.0 <= document["summary"]["transmask"]["auroc"] <= 1.0
    assert (out / "mask.png").stat().st_size > 1000


def test_a_repeated_list_option_adds_to_the_list() -> None:
    # `--set a --set b` once kept only b: a sweep run that way silently ignored its first edits.
    parser = build_parser()
    namespace = parser.parse_args(
        ["sweep", "f.yaml", "--out", "o", "--set", "grid.seeds=[0]", "--set", "a=1", "b=2"]
    )
    assert namespace.set == ["grid.seeds=[0]", "a=1", "b=2"]
    assert parser.parse_args(["sweep", "f.yaml", "--out", "o"]).__dict__.get("set") is None
