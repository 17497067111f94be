# Does a start near z = s fix the square mask's extrapolation loss? (issue 11, item 6; a
# negative result, kept as the evidence). Without distractors the square sparsemax mask lost to
# plain BC on pick-place `ood-target` (0.47 vs 0.80 over seeds 0-2). Starting each row on its own
# element with slower logits (init_diagonal 0.9, logit_scale 3; `method_kwargs` of any TransMask
# method) matched BC there (0.86), but it also keeps the distractors' columns: with 4
# distractors (this file, pick-place, seeds 0-2) ID fell from 0.97 to 0.82 and `ood-distractors`
# from 0.99 to 0.82, near BC's 0.80 / 0.72. What fixed it is more rows (mask_rows.yaml).
#
# Both starts are written out, so this file means the same whatever the defaults are:
#   transmask-gym sweep benchmarks/sweeps/mask_start.yaml --out results/mask_start
#   transmask-gym report results/mask_start
# 18 cells; ~40 min with 2 workers on 2 cores.
name: mask_start
grid:
  scenes:
    - TransMask/metaworld-pick-place-v0
    - TransMask/metaworld-push-v0
  methods: [bc, transmask-sparsemax-l2, transmask-sparsemax-3rows]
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
    transmask-sparsemax-l2: {init_diagonal: 0.0, logit_scale: 30.0}  # the near-uniform start
    transmask-sparsemax-3rows: {init_diagonal: 0.9, logit_scale: 3.0, rows_per_element: 1}  # near z = s
