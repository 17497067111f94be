"""Sphinx configuration of the transmask_gym docs (furo theme, Markdown pages via myst-parser).

Build with ``make docs`` (``sphinx-build -W --keep-going -b html docs docs/_build/html``): warnings
are errors. The reference pages (``docs/reference/*.md``, git-ignored) are written here at every
build, one per room of the package with one autodoc section per module, so a new module appears
without editing anything; their text is the package's docstrings (Google style, read by
napoleon), which are the source of truth.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

REFERENCE = Path(__file__).resolve().parent / "reference"
ROOMS = {
    "": "The package, its layout and its command",
    "masking": "The mask: extractor, normalisers, read-out, plots",
    "scenes": "Scenes: registry, options, Meta-World and robosuite",
    "observations": "Observation builders: cameras, boxes, image features",
    "experts": "Scripted experts",
    "data": "Demonstrations: collection, storage, cache",
    "policies": "Policy heads: MLP and diffusion",
    "training": "Training and evaluation",
    "baselines": "Baselines",
    "rl": "Reinforcement learning",
    "sweep": "Sweeps and reports",
}
"""Sub-package (``""``: the top level) -> the title of its reference page, in the site's order.

A sub-package not listed here gets a page of its own after these, titled by its name."""


def _section(module: str, members: bool) -> list[str]:
    directive = [".. automodule:: " + module] + ([] if members else ["   :no-members:"])
    return [f"## `{module}`", "", "```{eval-rst}", *directive, "```", ""]


def _room_modules(package: Path, dotted: str, top_level: bool) -> list[tuple[str, bool]]:
    """``(module, is_package)`` for every public module of a room (the top level: its files)."""
    found: list[tuple[str, bool]] = []
    for path in sorted(package.iterdir()):
        if path.name.startswith("_"):
            continue
        if path.is_dir() and (path / "__init__.py").exists():
            if top_level:
                continue
            found.append((f"{dotted}.{path.name}", True))
            found.extend(_room_modules(path, f"{dotted}.{path.name}", False))
        elif path.suffix == ".py":
            found.append((f"{dotted}.{path.stem}", False))
    return found


def write_reference_pages() -> None:
    """Writes ``docs/reference/NN-<room>.md``: a room's docstring, then each module's members."""
    REFERENCE.mkdir(exist_ok=True)
    for stale in REFERENCE.glob("*.md"):
        stale.unlink()
    rooms = dict(ROOMS)
    for path in sorted((ROOT / "transmask_gym").iterdir()):
        if (path / "__init__.py").exists() and not path.name.startswith("_"):
            rooms.setdefault(path.name, f"transmask_gym.{path.name}")
    for number, (room, title) in enumerate(rooms.items(), start=1):
        dotted = "transmask_gym" + (f".{room}" if room else "")
        package = ROOT / dotted.replace(".", "/")
        lines = [f"# {title}", "", "```{eval-rst}", f".. automodule:: {dotted}", "   :no-members:"]
        lines += ["```", ""]
        for module, is_package in _room_modules(package, dotted, top_level=not room):
            lines += _section(module, members=not is_package)
        name = room or "package"
        (REFERENCE / f"{number:02d}-{name}.md").write_text("\n".join(lines))


write_reference_pages()

project = "transmask_gym"
author = "transmask_gym developers"
copyright = "transmask_gym developers"
release = "0.1.0"

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.viewcode",
]
source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
exclude_patterns = ["_build"]
html_theme = "furo"
html_title = "transmask_gym"

myst_enable_extensions = ["colon_fence", "deflist"]
myst_heading_anchors = 3

napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_rtype = False
# Each module documents what it defines; a name it re-exports is documented where it lives.
autodoc_default_options = {"members": True, "show-inheritance": True, "ignore-module-all": True}
autodoc_member_order = "bysource"
autodoc_typehints = "description"
# The docstrings cross-reference with :class:`Name` in their own module's scope; names from
# torch, SB3 and gymnasium have no inventory here, so unresolved references are not warnings.
nitpicky = False
