# The texture goal (issue 31, item 3) on robosuite, at sizes where plain BC learns the task.
#
# texture_goal.yaml runs the pilots' size (30 demos, a 150-step horizon) on both simulators. On
# robosuite that size judges nothing: BC reached 0.00 on Stack's id split, and on Push the
# scripted expert itself succeeded on only 0.85 / 0.70 of its episodes within 150 steps (it
# needs up to 289; benchmarks/results/speed/success_horizons_robosuite.json). Here every scene
# keeps its own horizon (Lift 200 steps, Stack and Push 300), with 100 demonstrations, the
# paper's size; the rest is texture_goal's: trained on one table, the visual state, bc and the
# default, 20 rollouts on id and on tables never seen in training, seed 0. Lift is robosuite's
# dev task, Stack and Push its test tasks (transmask_gym/scenes/benchmark_split.py).
#
#   transmask-gym sweep benchmarks/sweeps/texture_goal_robosuite.yaml --budget 2h   # resumable
name: texture_goal_robosuite
grid:
  scenes:
    # The test tasks first, then the dev task.
    - TransMask/robosuite-push-v0
    - TransMask/robosuite-stack-v0
    - TransMask/robosuite-lift-v0
  states: [visual]
  # The default since the dev-task re-check (the paper's softmax mask with the image penalty).
  # Push's first cells ran the default of the time (3 sparsemax rows per element, records
  # renamed); that record stays in the store, outside the tables.
  methods: [bc, transmask]
  heads: [mlp]
  n_demos: [100]
  seeds: [0]
settings:
  epochs: 150
  n_rollouts: 20
  splits: [id, ood-texture-unseen]
  scene_kwargs:
    distractors: 4
    image_size: 84
  experiment:
    batch_size: 64
    lr: 0.0001
