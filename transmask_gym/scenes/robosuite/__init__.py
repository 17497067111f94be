"""robosuite scenes with distractors, table textures and ID/OOD spawn regions.

- :mod:`.catalog`: the gymnasium ids (data; imports no simulator).
- :mod:`.presets`: table textures, split presets and task constants (data).
- :mod:`.placement`: the spawn-disc placement sampler (robosuite).
- :mod:`.tasks`: robosuite's Lift and Stack, and a Push task, with distractors and textures.
- :mod:`.scene`: :class:`~transmask_gym.scenes.robosuite.scene.RobosuiteScene`, the gymnasium env.

Every module here that imports robosuite calls :func:`transmask_gym._gl.prepare_simulator`
first, which also drops robosuite's five import-time warnings.
"""
