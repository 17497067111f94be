# The two Quickstart commands: `make demo` (the main job) and `make test` (the tests).
# Both bootstrap what they need: uv (from PyPI, if it is not on PATH), the locked environment
# (uv sync, from uv.lock, with every extra: the dev group holds transmask-gym[all]), and for the
# tests OSMesa for CPU rendering (apt, when run as root). The demo renders nothing, so it needs no
# OpenGL; building a scene picks a headless back end that loads (OSMesa, else EGL) or switches
# rendering off with the reason. `make lint` also checks the layers (lint-imports).

UV := $(shell command -v uv 2>/dev/null || echo "python3 -m uv")

.PHONY: demo test test-slow lint docs bootstrap osmesa

bootstrap:
	@$(UV) --version >/dev/null 2>&1 || python3 -m pip install -q uv || python3 -m pip install -q --user --break-system-packages uv

osmesa:
	@ldconfig -p 2>/dev/null | grep -q libOSMesa || { \
	  if [ "$$(id -u)" = 0 ]; then \
	    (DEBIAN_FRONTEND=noninteractive apt-get install -y -q libosmesa6 >/dev/null 2>&1 || \
	     (apt-get update -q >/dev/null && DEBIAN_FRONTEND=noninteractive apt-get install -y -q libosmesa6 >/dev/null)); \
	  else echo "CPU rendering needs OSMesa: sudo apt-get install -y libosmesa6" >&2; exit 1; fi; }

demo: bootstrap
	$(UV) run transmask-gym demo

test: bootstrap osmesa
	$(UV) run pytest

test-slow: bootstrap osmesa
	$(UV) run pytest -m slow

lint: bootstrap
	$(UV) run ruff check . && $(UV) run ruff format --check . && $(UV) run mypy && $(UV) run lint-imports

# The docs site (Sphinx + furo + myst-parser) into docs/_build/html, warnings as errors.
docs: bootstrap
	$(UV) run sphinx-build -W --keep-going -b html docs docs/_build/html
