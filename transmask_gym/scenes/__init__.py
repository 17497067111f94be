"""Gymnasium scenes for Meta-World and robosuite with ID/OOD presets.

- :mod:`.options`: split presets and keyword validation shared by every simulator.
- :mod:`.sampling`: non-overlapping placement in a spawn disc.
- :mod:`.colors`: distractor colours.
- :mod:`.registry`: the gymnasium ids; :func:`make_scene`.
- :mod:`.metaworld`, :mod:`.robosuite`: the simulator-specific scenes (imported lazily).
"""

from transmask_gym.scenes.options import SceneOptions, SplitPreset, resolve_scene_options
from transmask_gym.scenes.registry import SceneSpec, make_scene, register_scenes, scene_specs

__all__ = [
    "SceneOptions",
    "SceneSpec",
    "SplitPreset",
    "make_scene",
    "register_scenes",
    "resolve_scene_options",
    "scene_specs",
]
