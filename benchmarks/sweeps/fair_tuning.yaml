# Does TransMASK's gain survive a fair baseline? (issue 11, item 5.) Every method gets the same
# validation search (learning rate x epochs), scored on 20 % of the ID training demonstrations
# held out from training; the evaluation splits never steer it. With the paper's fixed optimiser
# (lr 1e-4, 200 epochs) plain BC underfits robosuite Lift (ID 0.01-0.11, training loss 0.019-0.022);
# the search picks lr 1e-3 and BC reaches 0.78-0.92 (benchmarks/sweeps/lift_fair.yaml).
#
#   transmask-gym sweep benchmarks/sweeps/fair_tuning.yaml --out results/fair_tuning
#   transmask-gym sweep benchmarks/sweeps/fair_tuning.yaml --out results/fair_tuning_0d \
#     --set settings.scene_kwargs.distractors=0 'settings.splits=[id, ood-target]'
#   transmask-gym sweep benchmarks/sweeps/fair_tuning.yaml --out results/fair_tuning_lift \
#     --set 'grid.scenes=[TransMask/robosuite-lift-v0]'
#   transmask-gym report results/fair_tuning
# Cost: one search run per learning rate (300 epochs on 80 of the 100 demos, scored at 100 and
# 300 on the way) plus the final training. The timings below were measured when the search
# still trained each (lr, epochs) point from scratch (6 runs), about a fifth more training.
# Measured (seeds 0-2, mean over the three tasks; 18 cells, 7739 s summed, 69 min with 2
# workers on 2 cores), ID / ood-distractors / ood-target: bc 0.91 / 0.85 / 0.54, transmask
# 0.96 / 0.96 / 0.66 (AnovaRM p = 0.052 / 0.054 / 0.002). Lift (6 cells, 5152 s summed):
# bc 0.76 / 0.46 / 0.43, transmask 0.86 / 0.80 / 0.55. With column_scale="count" (an option;
# --set 'grid.methods=[transmask-sparsemax-l2]' 'settings.method_kwargs={transmask-sparsemax-l2:
# {rows_per_element: 3, column_scale: count}}') the 4 tasks average 0.93 / 0.92 / 0.56 against
# bc's 0.87 / 0.75 / 0.52 (12 cells, 6661 s summed, 56 min with 2 workers), and without
# distractors 0.74 against bc's 0.71 on ood-target (README, "Choosing the default mask").
# The transmask numbers above are from before its columns were phased-count scaled (the
# default since): with column_scale: phased-count the 4 tasks average 0.96 / 0.97 / 0.67, and
# 0.66 on ood-target without distractors on pick-place and Lift (bc 0.73).
name: fair_tuning
grid:
  scenes:
    - TransMask/metaworld-pick-place-v0
    - TransMask/metaworld-push-v0
    - TransMask/metaworld-dial-turn-v0
  methods: [bc, transmask-sparsemax-3rows]
  heads: [mlp]
  n_demos: [100]
  seeds: [0, 1, 2]
settings:
  epochs: 300          # replaced by the search's choice
  n_rollouts: 100
  splits: [id, ood-distractors, ood-target]
  scene_kwargs:
    distractors: 4
    obs_mode: privileged
  experiment:
    batch_size: 64
    lr: 0.0001         # replaced by the search's choice
    expert_ceiling: false
    tune_lr: [0.0001, 0.0003, 0.001]
    tune_epochs: [100, 300]
    tune_holdout: 0.2
