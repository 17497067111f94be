# Which row normaliser should the default TransMask use? (issue 11, item 6). The default must at
# least match BC on every factor split, `ood-target` and a scene without distractors included,
# and keep its gain on `ood-distractors`. The candidates: softmax (the paper's), sparsemax, and
# sparsemax with rows rescaled to unit L2 norm (`row_scale="l2"`, so a dense row does not shrink
# z), which this run chose: it is now `transmask` (the run itself named the softmax cells
# `transmask`, from before the change).
#
# Two Meta-World tasks x 3 seeds, 4 distractors, the three single-factor splits that separate
# distractor shift (`ood-distractors`) from extrapolation of the relevant objects (`ood-target`):
#   transmask-gym sweep benchmarks/sweeps/default_normaliser.yaml --out results/default_normaliser
# and the same without distractors (the mask has nothing to remove; `ood-target` only):
#   transmask-gym sweep benchmarks/sweeps/default_normaliser.yaml --out results/default_normaliser_0d \
#     --set settings.scene_kwargs.distractors=0 'settings.splits=[id, ood-target]'
#   transmask-gym report results/default_normaliser
# Size: 50 demos, 150 epochs, 50 rollouts per split (24 cells; ~35 min with 2 workers on 2 cores).
name: default_normaliser
grid:
  scenes:
    - TransMask/metaworld-pick-place-v0
    - TransMask/metaworld-push-v0
  methods: [bc, transmask-softmax, transmask-sparsemax, transmask-sparsemax-l2]
  heads: [mlp]
  n_demos: [50]
  seeds: [0, 1, 2]
settings:
  epochs: 150
  n_rollouts: 50
  splits: [id, ood-distractors, ood-target]
  scene_kwargs:
    distractors: 4
    obs_mode: privileged
  experiment:
    expert_ceiling: false
