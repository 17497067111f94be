# BC-DP vs TransMASK-DP next to the MLP head on Meta-World pick-place, at a size one shared
# 2-core CPU affords in well under an hour: 20 demonstrations, 100 epochs, 20 rollouts per split,
# one seed, 4 distractors. The dp head runs with its CPU defaults (DiffusionConfig: U-Net
# (64, 128), T_o 2 / T_p 16 / T_a 8, DDIM 10 steps, EMA). Not the paper's size: a smoke-level
# comparison, not a result.
#
#   transmask-gym sweep benchmarks/sweeps/dp_small.yaml --out results/dp_small --workers 4
#   transmask-gym report results/dp_small
name: dp_small
grid:
  scenes: [TransMask/metaworld-pick-place-v0]
  methods: [bc, transmask]
  heads: [mlp, dp]
  n_demos: [20]
  seeds: [0]
settings:
  epochs: 100
  n_rollouts: 20
  splits: [id, ood]
  scene_kwargs:
    distractors: 4
    obs_mode: privileged
  experiment:
    batch_size: 64
    lr: 0.0001
    n_envs: 4
