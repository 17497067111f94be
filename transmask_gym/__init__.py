"""transmask_gym: TransMASK, a learned static state mask for robust imitation learning.

- :class:`TransMask`: the Stable-Baselines3 features extractor ``z = M s``;
  :class:`TransMaskConfig`: its options (presets ``paper()`` and ``default()``).
- :class:`StateLayout` / :class:`StateGroup`: named groups of a state vector and their relevance.
- :func:`make_expert`: the scripted expert of a scene.
- :func:`make_scene` / :func:`scene_specs`: the registered ``TransMask/...`` gymnasium scenes.
- :func:`load_policy`: a trained run directory as a controller with ``reset()`` / ``act(obs)``
  (imported on first use, so that ``import transmask_gym`` stays light).
- :func:`register_method` / :func:`register_head`: plug a method or a head in from your own
  package (imported on first use, so ``import transmask_gym`` does not load the trainers).

Importing the package registers the scenes' names with gymnasium and nothing else: no simulator
is imported and neither ``MUJOCO_GL`` nor Triton is touched. When a scene is built, the module
that imports its simulator first picks a headless OpenGL back end that loads (or switches
rendering off, with the reason) and, on a machine without CUDA, keeps Triton from being imported
(its LLVM crashes beside Mesa's): see :mod:`transmask_gym._gl`. The simulators are extras
(``pip install "transmask-gym[metaworld]"``); a scene whose extra is missing says which.
"""

from transmask_gym.experts import Expert, make_expert
from transmask_gym.layout import StateGroup, StateLayout
from transmask_gym.masking import TransMask, TransMaskConfig
from transmask_gym.scenes import make_scene, register_scenes, scene_specs

register_scenes()

__version__ = "0.1.0"

_LAZY = {
    "load_policy": "transmask_gym.training.deploy",
    "register_method": "transmask_gym.training.methods",
    "register_head": "transmask_gym.policies.registry",
}


def __getattr__(name: str) -> object:
    """``load_policy``, ``register_method`` and ``register_head``, imported when first asked for.

    PEP 562: the training stack (imitation, SB3) loads only when one of them is used.
    """
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'transmask_gym' has no attribute {name!r}")


__all__ = [
    "Expert",
    "StateGroup",
    "StateLayout",
    "TransMask",
    "TransMaskConfig",
    "__version__",
    "load_policy",
    "make_expert",
    "make_scene",
    "register_head",
    "register_method",
    "scene_specs",
]
