"""The examples run as written (at a tiny size), and the README's snippets are copies of them.

Each example is executed in this process (``runpy``, so the heavy imports are paid once) with
``TRANSMASK_TINY=1`` and the demonstration cache in a temporary directory. A README snippet is
the region of its example between ``# region: readme-<name>`` and ``# endregion: readme-<name>``,
without the lines inside ``# region: tiny`` ... ``# endregion: tiny`` (the tiny-size switch).
"""

from __future__ import annotations

import re
import runpy
import sys
from pathlib import Path

import pytest

from transmask_gym.registries import CLASSES
from transmask_gym.training import METHODS

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
README_SNIPPETS = {
    "bc": "bc_transmask.py",
    "ppo": "ppo_transmask.py",
    "mask-observation": "mask_readout.py",
}


def snippet_of_example(path: Path, name: str) -> str:
    """The README region ``name`` of the example at ``path``, without its tiny-size switch."""
    lines = path.read_text().splitlines()
    start, end = f"# region: readme-{name}", f"# endregion: readme-{name}"
    if start not in lines or end not in lines:
        raise ValueError(f"{path.name} has no region readme-{name}.")
    region = lines[lines.index(start) + 1 : lines.index(end)]
    kept, tiny = [], False
    for line in region:
        if line.strip() == "# region: tiny":
            tiny = True
        elif line.strip() == "# endregion: tiny":
            tiny = False
        elif not tiny:
            kept.append(line)
    return "\n".join(kept).strip()


def readme_python_blocks() -> list[str]:
    text = (ROOT / "README.md").read_text()
    return [block.strip() for block in re.findall(r"```python\n(.*?)```", text, flags=re.S)]


@pytest.mark.parametrize("name", sorted(README_SNIPPETS))
def test_readme_snippet_is_the_example(name: str) -> None:
    snippet = snippet_of_example(EXAMPLES / README_SNIPPETS[name], name)
    assert snippet in readme_python_blocks(), (
        f"The README has no python block equal to the readme-{name} region of "
        f"examples/{README_SNIPPETS[name]}; copy the region (without its tiny-size lines) into "
        "the README."
    )


def test_snippet_extraction_drops_the_tiny_switch(tmp_path: Path) -> None:
    example = tmp_path / "example.py"
    example.write_text(
        "x = 0\n# region: readme-a\nn = 10\n# region: tiny\nn = 1\n# endregion: tiny\n"
        "print(n)\n# endregion: readme-a\n"
    )
    assert snippet_of_example(example, "a") == "n = 10\nprint(n)"
    with pytest.raises(ValueError, match="no region readme-b"):
        snippet_of_example(example, "b")


@pytest.fixture
def tiny(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> Path:
    monkeypatch.setenv("TRANSMASK_TINY", "1")
    monkeypatch.setenv("TRANSMASK_GYM_CACHE", str(tmp_path / "cache"))
    monkeypatch.chdir(tmp_path)
    return tmp_path


def run_example(name: str, *args: str) -> dict:
    saved = sys.argv
    sys.argv = [str(EXAMPLES / name), *args]
    try:
        return runpy.run_path(str(EXAMPLES / name), run_name="__main__")
    finally:
        sys.argv = saved


def test_bc_transmask(tiny: Path) -> None:
    namespace = run_example("bc_transmask.py")
    assert set(namespace["results"]) == {"id", "ood"}
    importance = namespace["policy"].features_extractor.importance()
    assert importance.shape == (namespace["env"].observation_space.shape[0],)


def test_ppo_transmask(tiny: Path, capsys: pytest.CaptureFixture[str]) -> None:
    run_example("ppo_transmask.py")
    assert "the loaded model acts the same: True" in capsys.readouterr().out


def test_mask_readout(tiny: Path) -> None:
    namespace = run_example("mask_readout.py", str(tiny / "out"))
    assert (tiny / "out" / "mask.png").stat().st_size > 0
    assert 0.0 <= namespace["summary"]["auroc"] <= 1.0
    assert namespace["obs"].shape == namespace["env"].observation_space.shape


def test_own_sweep(tiny: Path) -> None:
    namespace = run_example("own_sweep.py", str(tiny / "sweep"))
    assert namespace["summary"].total == 2
    assert "Table 1" in namespace["report"].markdown.read_text()


def test_new_method(tiny: Path) -> None:
    classes = dict(CLASSES)
    try:
        namespace = run_example("new_method.py")
    finally:
        # The example registers its method and classes under ``__main__``: later tests that walk
        # the registries must not meet them.
        METHODS.pop("scaled", None)
        CLASSES.clear()
        CLASSES.update(classes)
    assert set(namespace["results"]) == {"id", "ood"}
    assert set(namespace["summary"]["importance"]) == set(namespace["layout"].names)
