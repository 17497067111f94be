# How should the default TransMask's mask start and move? (issue 11, item 6). Without
# distractors, the near-uniform start with fast logits (init_diagonal 0, logit_scale 30) lost to
# plain BC on pick-place `ood-target` (100 demos, 200 epochs, 100 rollouts, seeds 0-2: 0.47 vs
# 0.80): 14 rows for 14 columns, the mask drops elements that are redundant in the training
# region (the hand's x, the goal's y) and mixes the puck's x into rows with its height, so the
# head cannot extrapolate where the puck goes further out. Starting each row on its own element
# (z near s, as plain BC starts) with slower logits keeps every relevant column while the head
# learns, and the imitation loss then moves the rows of irrelevant elements away.
#
# Both starts are written out, so this file means the same whatever the defaults are:
#   transmask-gym sweep benchmarks/sweeps/mask_start.yaml --out results/mask_start
#   transmask-gym sweep benchmarks/sweeps/mask_start.yaml --out results/mask_start_0d \
#     --set settings.scene_kwargs.distractors=0 'settings.splits=[id, ood-target]'
#   transmask-gym report results/mask_start
# 18 cells; ~35 min with 2 workers on 2 cores (the 0-distractor run ~15 min).
name: mask_start
grid:
  scenes:
    - TransMask/metaworld-pick-place-v0
    - TransMask/metaworld-push-v0
  methods: [bc, transmask-sparsemax-l2, transmask]
  heads: [mlp]
  n_demos: [100]
  seeds: [0, 1, 2]
settings:
  epochs: 200
  n_rollouts: 100
  splits: [id, ood-distractors, ood-target]
  scene_kwargs:
    distractors: 4
    obs_mode: privileged
  experiment:
    batch_size: 64
    lr: 0.0001
    expert_ceiling: false
  method_kwargs:
    transmask-sparsemax-l2: {init_diagonal: 0.0, logit_scale: 30.0}  # the start before
    transmask: {init_diagonal: 0.9, logit_scale: 3.0}                # the start after
