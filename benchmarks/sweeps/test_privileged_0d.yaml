# The held-out test table (issue 26): the 16 Meta-World test tasks of
# transmask_gym/scenes/benchmark_split.py, privileged state, MLP head, 100 demos, 3 seeds.
# Test tasks are only reported: no validation search runs here. Every method trains at the
# budget chosen on the dev tasks (ExperimentConfig's defaults: lr 1e-4, 300 epochs, batch 64),
# the same for every method. tests/test_benchmark_split.py checks that this file names only test
# scenes and searches nothing.
#
#   transmask-gym sweep benchmarks/sweeps/test_privileged_0d.yaml --budget 2h  # resumable
#   python benchmarks/update_tables.py  # README + docs tables
#
# Records accumulate in benchmarks/results/test_privileged_0d/ (tracked); commit them at every stop.
# Size: 192 cells (the store says how many are done and their cell-hours).
name: test_privileged_0d
grid:
  scenes:
    - TransMask/metaworld-assembly-v0
    - TransMask/metaworld-basketball-v0
    - TransMask/metaworld-bin-picking-v0
    - TransMask/metaworld-box-close-v0
    - TransMask/metaworld-button-press-topdown-v0
    - TransMask/metaworld-coffee-push-v0
    - TransMask/metaworld-door-open-v0
    - TransMask/metaworld-drawer-open-v0
    - TransMask/metaworld-faucet-open-v0
    - TransMask/metaworld-hammer-v0
    - TransMask/metaworld-handle-press-v0
    - TransMask/metaworld-lever-pull-v0
    - TransMask/metaworld-peg-insert-side-v0
    - TransMask/metaworld-pick-place-wall-v0
    - TransMask/metaworld-shelf-place-v0
    - TransMask/metaworld-sweep-into-v0
  # transmask: the default the dev-task re-check chose, the paper's softmax mask (on this state
  # the same cells as transmask-softmax, whose records it took over); transmask-sparsemax-3rows:
  # the default it replaced (its records ran as transmask). The winner runs here unchanged.
  methods: [bc, transmask, transmask-sparsemax-3rows, oracle]
  heads: [mlp]
  n_demos: [100]
  seeds: [0, 1, 2]
settings:
  epochs: 300
  n_rollouts: 100
  splits: [id, ood-target]
  scene_kwargs:
    distractors: 0
    obs_mode: privileged
  experiment:
    batch_size: 64
    lr: 0.0001
