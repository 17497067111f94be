"""transmask_gym: TransMASK, a learned static state mask for robust imitation learning.

- :class:`TransMask`: the Stable-Baselines3 features extractor ``z = M s``;
  :class:`TransMaskConfig`: its options (presets ``paper()`` and ``default()``).
- :class:`StateLayout` / :class:`StateGroup`: named groups of a state vector and their relevance.
- :func:`make_expert`: the scripted expert of a scene.
- :func:`make_scene` / :func:`scene_specs`: the registered ``TransMask/...`` gymnasium scenes.

Importing the package registers the scenes with gymnasium; the simulators themselves are imported
only when a scene is made. It also picks a headless OpenGL back end that loads (or switches
rendering off, with the reason, where none does) and, on a machine without CUDA, keeps Triton from
being imported (its LLVM crashes beside Mesa's): see :mod:`transmask_gym._gl`.
"""

from transmask_gym._gl import block_triton_without_cuda, configure_default_gl

# Before anything imports MuJoCo or torch's compiler: keep Mesa's LLVM and Triton's apart, and
# make sure `import mujoco` cannot fail on a missing GL library (see transmask_gym/_gl.py).
block_triton_without_cuda()
configure_default_gl()

from transmask_gym.experts import Expert, make_expert  # noqa: E402
from transmask_gym.layout import StateGroup, StateLayout  # noqa: E402
from transmask_gym.masking import TransMask, TransMaskConfig  # noqa: E402
from transmask_gym.scenes import make_scene, register_scenes, scene_specs  # noqa: E402

register_scenes()

__version__ = "0.1.0"

__all__ = [
    "Expert",
    "StateGroup",
    "StateLayout",
    "TransMask",
    "TransMaskConfig",
    "__version__",
    "make_expert",
    "make_scene",
    "scene_specs",
]
