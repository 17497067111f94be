# A fair baseline on robosuite Lift: every method gets the same validation search (learning rate
# x epochs), scored on 20 % of the ID training demonstrations held out from training; the
# evaluation splits never steer it (transmask_gym/training/tune.py). The chosen lr and epochs of
# every cell are in its result.json ("tuning"), the report's cells keep them.
#
# Without distractors the mask has nothing to remove, so BC and TransMASK should match in ID.
# Measured (seeds 0-2, mean; 2873 s summed over the 9 cells, ~27 min with 2 workers on 2 cores):
# ID / ood-target bc 0.88 / 0.77 (lr 1e-3, 100 epochs on every seed), transmask-softmax
# 0.81 / 0.54, transmask 0.85 / 0.53. At the fixed lr 1e-4 x 200 epochs BC had 0.05 / 0.17.
#   transmask-gym sweep benchmarks/sweeps/lift_fair.yaml --out results/lift_fair
#   transmask-gym report results/lift_fair
# Cost: one search run per learning rate (300 epochs on 80 of the 100 demos, scored at 100 and
# 300 on the way) plus the final training. The timings below were measured when the search
# still trained each (lr, epochs) point from scratch (6 runs), about a fifth more training.
name: lift_fair
grid:
  scenes: [TransMask/robosuite-lift-v0]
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
    tune_lr: [0.0001, 0.0003, 0.001]
    tune_epochs: [100, 300]
    tune_holdout: 0.2
