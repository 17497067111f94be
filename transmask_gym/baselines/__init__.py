"""Baseline methods: one module per method, each named by path in the methods registry.

- :mod:`.protocol`: what an extractor may offer the trainers and the read-out
  (``auxiliary_loss``, ``importance``).
- :mod:`.oracle`, :mod:`.group_lasso`, :mod:`.stg`, :mod:`.vae`: the extractors and their
  options.

Nothing is imported here: :data:`transmask_gym.training.methods.METHODS` names each class by
``"module:Class"`` and imports it when a method is used.
"""
