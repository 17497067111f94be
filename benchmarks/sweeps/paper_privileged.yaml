# The privileged-state MLP columns of the paper's Table 1, on this project's MuJoCo scenes:
# three Meta-World tasks and three robosuite tasks, BC against TransMASK (the paper's softmax mask
# `transmask-softmax`, and this library's default `transmask`: 3 sparsemax rows per element at
# unit L2 norm), three seeds, 100 demonstrations, 100 evaluation rollouts per split (ID: wooden
# table, 0.1 m spawn disc; OOD: marble table, 0.2 m disc), 4 distractors.
#
# Epochs: the paper's code trains 500; here the validation search picks 100 or 300 per cell.
# Later methods (VAE, ...) and heads (diffusion) are new entries of `methods` / `heads`.
#
#   transmask-gym sweep benchmarks/sweeps/paper_privileged.yaml --out results/paper_privileged
#   transmask-gym report results/paper_privileged
#
# A smaller run of the same grid (one --set, several key=value pairs): --set 'grid.seeds=[0]' settings.epochs=20
# Training budget: every method gets the same validation search (lr x epochs, scored on 20 % of
# the ID demonstrations held out from training; benchmarks/sweeps/fair_tuning.yaml). At the
# paper's fixed lr 1e-4 x 200 epochs plain BC underfits robosuite Lift (ID 0.05 against 0.88
# searched, lift_fair.yaml). The search costs about 4x a cell's training (fair_tuning: 430 s per
# Meta-World cell with 3 splits, against ~95 s at the fixed budget, measured when it trained all
# 6 points from scratch; it now trains one run per learning rate, about a fifth less training).
name: paper_privileged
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
  splits: [id, ood]
  scene_kwargs:
    distractors: 4
    obs_mode: privileged
  experiment:
    batch_size: 64
    lr: 0.0001         # replaced by the search's choice
    tune_lr: [0.0001, 0.0003, 0.001]   # every method: the same validation search (fair_tuning.yaml)
    tune_epochs: [100, 300]
    tune_holdout: 0.2
