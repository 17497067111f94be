# The 0-distractor row of the per-factor paper table: paper_privileged_powered.yaml's scenes,
# methods and sizes without distractors. With nothing to remove, a mask can only cost: this row
# checks that the default TransMASK matches BC where the relevant objects' region widens
# (ood-target). The other factors are left out: ood-distractors and ood-lookalike move nothing
# without distractors, and the table's texture does not reach the privileged state (ood-texture
# is ID on other episodes; the combined ood is then ood-target).
#
#   transmask-gym sweep benchmarks/sweeps/paper_privileged_0d.yaml --out results/paper_privileged_0d
#   transmask-gym report results/paper_privileged_0d
# One seed (--set 'grid.seeds=[0]'): 18 cells.
name: paper_privileged_0d
grid:
  scenes:
    - TransMask/metaworld-pick-place-v0
    - TransMask/metaworld-push-v0
    - TransMask/metaworld-dial-turn-v0
    - TransMask/robosuite-lift-v0
    - TransMask/robosuite-push-v0
    - TransMask/robosuite-stack-v0
  methods: [bc, transmask-softmax, transmask]
  heads: [mlp]
  n_demos: [100]
  seeds: [0, 1, 2]
settings:
  epochs: 200
  n_rollouts: 100
  splits: [id, ood-target]
  scene_kwargs:
    distractors: 0
    obs_mode: privileged
  experiment:
    batch_size: 64
    lr: 0.0001
