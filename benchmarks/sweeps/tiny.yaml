# The smallest real sweep: two cells (BC and TransMASK on Meta-World pick-place), used by
# tests/test_sweep.py. It checks the plumbing, not the method: 2 demos, 1 epoch, 2 rollouts.
name: tiny
grid:
  scenes: [TransMask/metaworld-pick-place-v0]
  methods: [bc, transmask]
  heads: [mlp]
  n_demos: [2]
  seeds: [0]
settings:
  epochs: 1
  n_rollouts: 2
  splits: [id, ood]
  scene_kwargs:
    distractors: 2
    obs_mode: privileged
  experiment:
    n_envs: 1
