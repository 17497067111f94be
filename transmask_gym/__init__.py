"""transmask_gym: TransMASK, a learned static state mask for robust imitation learning.

- :class:`TransMask`: the Stable-Baselines3 features extractor ``z = M s``.
- :class:`StateLayout` / :class:`StateGroup`: named groups of a state vector and their relevance.
- :func:`make_expert`: the scripted expert of a scene.
- :func:`make_scene` / :func:`scene_specs`: the registered ``TransMask/...`` gymnasium scenes.

Importing the package registers the scenes with gymnasium; the simulators themselves are imported
only when a scene is made.
"""

from transmask_gym._gl import configure_default_gl, load_torch_compiler_before_osmesa

configure_default_gl()
load_torch_compiler_before_osmesa()

from transmask_gym.experts import Expert, make_expert  # noqa: E402
from transmask_gym.layout import StateGroup, StateLayout  # noqa: E402
from transmask_gym.masking import TransMask  # noqa: E402
from transmask_gym.scenes import make_scene, register_scenes, scene_specs  # noqa: E402

register_scenes()

__version__ = "0.1.0"

__all__ = [
    "Expert",
    "StateGroup",
    "StateLayout",
    "TransMask",
    "__version__",
    "make_expert",
    "make_scene",
    "scene_specs",
]
