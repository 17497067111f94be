# paper_privileged.yaml with seeds sized to detect a 0.1 difference in OOD success, and every
# factor-wise split (transmask_gym/scenes/options.py factor_presets).
#
# Sizing (transmask_gym/sweep/power.py): the comparison is a paired t-test over (task, seed)
# subjects at p < 0.05, power 0.8. With the sd of the paired per-subject differences at 0.15
# (seen here: BC vs softmax TransMASK on pick-place without distractors, seeds 0-2, 0.38 / 0.16 /
# 0.14 apart; 100 rollouts add a binomial sd of about 0.07), subjects_needed(0.1, 0.15) = 20, so
# 6 tasks x 4 seeds = 24 subjects (MDD 0.090). paper_privileged.yaml's 3 seeds give 18 subjects,
# MDD 0.105. The report's power table gives the MDD from the sweep's own observed sd.
#
# dial-turn runs 3 distractors: 4 look-alike dials do not fit the 0.1 m ID disc (SpawnError).
#
#   transmask-gym sweep benchmarks/sweeps/paper_privileged_powered.yaml --out results/powered
#   transmask-gym report results/powered
# Duration, measured on 2 CPU cores with 2 workers (the cells ran two at a time, each cell's own
# wall time): Meta-World cells 429-871 s (mean 625 s, 26 cells of seeds 0-2); robosuite Lift
# cells 2541-4033 s (seed 0, the 3 methods; the cores partly shared with a test run).
# Evaluation dominates robosuite: 6 splits x 100 episodes plus the expert's, 30-50 ms a step, and
# a failing episode runs the whole horizon (Lift 200 steps, Push and Stack 300) where the
# demonstrations take 32 (Lift) to 77 (Push) steps. One seed (18 cells) is then roughly 0.8 h of
# Meta-World and 4.5 h or more of robosuite on such a machine; all 72 cells a day or more. Run it
# on more cores (--backend ray spreads the cells over a cluster) or by seed and scene
# (--set 'grid.seeds=[0]' 'grid.scenes=[...]'; cells are resumable).
# benchmarks/cell_phases.py measures the per-unit costs on the machine at hand and prints its
# own estimate of paper_privileged.yaml.
# Training budget: every method gets the same validation search (lr x epochs, scored on 20 % of
# the ID demonstrations held out from training; benchmarks/sweeps/fair_tuning.yaml). At the
# paper's fixed lr 1e-4 x 200 epochs plain BC underfits robosuite Lift (ID 0.05 against 0.88
# searched, lift_fair.yaml). The search costs about 4x a cell's training (fair_tuning: 430 s per
# Meta-World cell with 3 splits, against ~95 s at the fixed budget, measured when it trained all
# 6 points from scratch; it now trains one run per learning rate, about a fifth less training).
name: paper_privileged_powered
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
  seeds: [0, 1, 2, 3]
settings:
  epochs: 300          # replaced by the search's choice
  n_rollouts: 100
  splits: [id, ood, ood-texture, ood-distractors, ood-target, ood-lookalike]
  scene_kwargs:
    distractors: 4
    obs_mode: privileged
  scene_overrides:
    TransMask/metaworld-dial-turn-v0: {distractors: 3}
  experiment:
    batch_size: 64
    lr: 0.0001         # replaced by the search's choice
    tune_lr: [0.0001, 0.0003, 0.001]   # every method: the same validation search (fair_tuning.yaml)
    tune_epochs: [100, 300]
    tune_holdout: 0.2
