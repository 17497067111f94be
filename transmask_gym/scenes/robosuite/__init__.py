"""robosuite scenes with distractors, table textures and ID/OOD spawn regions.

- :mod:`.catalog`: the gymnasium ids (data; imports no simulator).
- :mod:`.presets`: table textures, split presets and task constants (data).
- :mod:`.placement`: the spawn-disc placement sampler (robosuite).
- :mod:`.tasks`: robosuite's Lift and Stack, and a Push task, with distractors and textures.
- :mod:`.scene`: :class:`~transmask_gym.scenes.robosuite.scene.RobosuiteScene`, the gymnasium env.
"""

from transmask_gym.noise import quiet_robosuite

# Before any module of this package imports robosuite: its five import-time warnings are noise.
quiet_robosuite()
