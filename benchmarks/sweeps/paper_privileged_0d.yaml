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
# Training budget: every method gets the same validation search (lr x epochs, scored on 20 % of
# the ID demonstrations held out from training; benchmarks/sweeps/fair_tuning.yaml). At the
# paper's fixed lr 1e-4 x 200 epochs plain BC underfits robosuite Lift (ID 0.05 against 0.88
# searched, lift_fair.yaml). The search costs about 4x a cell's training (fair_tuning: 430 s per
# Meta-World cell with 3 splits, against ~95 s at the fixed budget, measured when it trained all
# 6 points from scratch; it now trains one run per learning rate, about a fifth less training).
name: paper_privileged_0d
grid:
  scenes:
    - TransMask/metaworld-pick-place-v0
    - TransMask/metaworld-push-v0
    - TransMask/metaworld-dial-turn-v0
    - TransMask/robosuite-lift-v0
    - TransMask/robosuite-push-v0
    - TransMask/robosuite-stack-v0
  methods: [bc, transmask, transmask-sparsemax-3rows]
  heads: [mlp]
  n_demos: [100]
  seeds: [0, 1, 2]
settings:
  epochs: 300          # replaced by the search's choice
  n_rollouts: 100
  splits: [id, ood-target]
  scene_kwargs:
    distractors: 0
    obs_mode: privileged
  experiment:
    batch_size: 64
    lr: 0.0001         # replaced by the search's choice
    tune_lr: [0.0001, 0.0003, 0.001]   # every method: the same validation search (fair_tuning.yaml)
    tune_epochs: [100, 300]
    tune_holdout: 0.2
