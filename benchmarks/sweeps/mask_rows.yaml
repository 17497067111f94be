# How many rows should the default TransMask's mask have? (issue 11, item 6). The paper's mask
# is square (n rows for n state elements). Without distractors the square sparsemax mask lost to
# plain BC on pick-place `ood-target` (0.47 vs 0.80 over seeds 0-2): with 14 rows for 14
# elements the rows compete, so elements the head needs only weakly in the training region (the
# hand's x, the goal's y) lose every row, and the puck's x is read only mixed into rows with its
# height. With 3 rows per element every relevant element keeps rows, and irrelevant ones still
# lose all of theirs.
#
#   transmask-gym sweep benchmarks/sweeps/mask_rows.yaml --out results/mask_rows
#   transmask-gym sweep benchmarks/sweeps/mask_rows.yaml --out results/mask_rows_0d \
#     --set settings.scene_kwargs.distractors=0 'settings.splits=[id, ood-target]'
#   transmask-gym report results/mask_rows
# 27 cells each; ~35 min (4 distractors) and ~20 min (none) with 2 workers on 2 cores.
name: mask_rows
grid:
  scenes:
    - TransMask/metaworld-pick-place-v0
    - TransMask/metaworld-push-v0
    - TransMask/metaworld-dial-turn-v0
  methods: [bc, transmask-sparsemax-l2, transmask-sparsemax-3rows]  # plain BC, the square mask, 3 rows per element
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
