# Does the mask cost extrapolation? Pick-place without distractors (the mask has nothing to
# remove), where ood-target only widens the target's and the goal's region. Small on purpose
# (the size used in the issue 11 investigation): 50 demos, 150 epochs, 30 rollouts per split.
#   transmask-gym sweep benchmarks/sweeps/extrapolation_0d.yaml --out results/extrapolation_0d
#   transmask-gym report results/extrapolation_0d
name: extrapolation_0d
grid:
  scenes: [TransMask/metaworld-pick-place-v0]
  methods: [bc, transmask-softmax, transmask-l2, transmask-sparsemax, transmask-sparsemax-3rows]
  heads: [mlp]
  n_demos: [50]
  seeds: [0, 1]
settings:
  epochs: 150
  n_rollouts: 30
  splits: [id, ood-target]
  scene_kwargs:
    distractors: 0
    obs_mode: privileged
  experiment:
    expert_ceiling: false
