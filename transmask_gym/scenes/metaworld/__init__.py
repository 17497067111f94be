"""Meta-World scenes with distractors, table textures and ID/OOD spawn regions."""
