# The default mask, re-checked on dev tasks (issue 26, item 2). On the held-out test tasks the
# default (then `transmask`, now `transmask-sparsemax-3rows`: 3 sparsemax rows per element,
# unit-L2 rows, phased column scale; its records were renamed when the rule replaced it) lost to
# plain BC on button-press-topdown `ood-target` (seed 0: 0.77 against 0.91) and its element AUROC
# stayed below 0.9 on three of the first five tasks; the protocol says a default is changed on
# dev tasks only. This sweep compares the candidates on six dev tasks not used when the default
# was chosen (pick-place, push, dial-turn and Lift were): four whose distractors confuse plain BC
# (benchmarks/results/confusion/: push-back, plate-slide-back-side, push-wall, stick-push) and two
# fixture tasks where they do not (button-press, the test task's family; drawer-close), at the
# test table's sizes and budget, so a candidate that wins here is run on the test tasks unchanged.
#
#   transmask-gym sweep benchmarks/sweeps/dev_default.yaml --budget 2h  # resumable
#   transmask-gym report benchmarks/results/dev_default
#
# Candidates: the default re-checked (transmask-sparsemax-3rows); the paper's softmax mask; the square sparsemax mask with unit-L2 rows
# (the default before 3 rows per element); 3 rows without the column scale is the twin in
# benchmarks/queue.yaml (method_kwargs, its own store). oracle is the ceiling of a perfect mask.
# Size: 6 tasks x 5 methods x 3 seeds = 90 cells, ~3.5 min each on one core.
name: dev_default
grid:
  scenes:
    - TransMask/metaworld-push-back-v0
    - TransMask/metaworld-plate-slide-back-side-v0
    - TransMask/metaworld-push-wall-v0
    - TransMask/metaworld-stick-push-v0
    - TransMask/metaworld-button-press-v0
    - TransMask/metaworld-drawer-close-v0
  methods: [bc, transmask-softmax, transmask-sparsemax-3rows, transmask-sparsemax-l2, oracle]
  heads: [mlp]
  n_demos: [100]
  seeds: [0, 1, 2]
settings:
  epochs: 300
  n_rollouts: 100
  splits: [id, ood-distractors, ood-target]
  scene_kwargs:
    distractors: 4
    obs_mode: privileged
    # The placement under which plain BC lost most to ood-distractors in the confusion records
    # (written out, not "preset", so that a later preset table leaves these cells' meaning alone).
    distractor_placement: near-target
  scene_overrides:
    TransMask/metaworld-plate-slide-back-side-v0: {distractor_placement: near-path}
    # The fixtures, which no placement confuses, take region as on the test table (near-target
    # would tie the distractors' starts to the fixture's: the confusion table's proxy R2).
    TransMask/metaworld-button-press-v0: {distractor_placement: region}
    TransMask/metaworld-drawer-close-v0: {distractor_placement: region}
  experiment:
    batch_size: 64
    lr: 0.0001
