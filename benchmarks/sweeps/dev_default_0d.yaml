# The default mask re-checked on dev tasks without distractors (issue 26, item 2): the twin of
# dev_default.yaml with nothing to remove. A mask earns its place under distractors, but it must
# not cost the policy where the target's region widens and there is nothing to drop: that is
# where the paper's softmax mask and the square sparsemax mask lost to plain BC when the default
# was chosen (docs/design/choosing-the-default.md), and the reason it has 3 rows per element.
# The decision rule that reads this store with dev_default's is in that page.
#
# (The default re-checked is transmask-sparsemax-3rows, run as `transmask` before the rule
# replaced it; see dev_default.yaml.)
#
#   transmask-gym sweep benchmarks/sweeps/dev_default_0d.yaml --budget 2h  # resumable
#
# Size: 6 tasks x 4 methods x 3 seeds = 72 cells, two splits each (oracle, the ceiling and not a
# candidate, is left out to save a quarter of the cells).
name: dev_default_0d
grid:
  scenes:
    - TransMask/metaworld-push-back-v0
    - TransMask/metaworld-plate-slide-back-side-v0
    - TransMask/metaworld-push-wall-v0
    - TransMask/metaworld-stick-push-v0
    - TransMask/metaworld-button-press-v0
    - TransMask/metaworld-drawer-close-v0
  methods: [bc, transmask-softmax, transmask-sparsemax-3rows, transmask-sparsemax-l2]
  heads: [mlp]
  n_demos: [100]
  seeds: [0, 1, 2]
settings:
  epochs: 300
  n_rollouts: 100
  splits: [id, ood-target]
  scene_kwargs:
    distractors: 0
    obs_mode: privileged
  experiment:
    batch_size: 64
    lr: 0.0001
