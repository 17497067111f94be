# The privileged-state MLP columns of the paper's Table 1, on this project's MuJoCo scenes:
# three Meta-World tasks and three robosuite tasks, BC against TransMASK (the paper's softmax mask
# `transmask-softmax`, and this library's default `transmask`: 3 sparsemax rows per element at
# unit L2 norm), three seeds, 100 demonstrations, 100 evaluation rollouts per split (ID: wooden
# table, 0.1 m spawn disc; OOD: marble table, 0.2 m disc), 4 distractors.
#
# Epochs: the paper's code trains 500; 200 keeps the full grid (54 cells) within a day on CPU.
# Later methods (VAE, ...) and heads (diffusion) are new entries of `methods` / `heads`.
#
#   transmask-gym sweep benchmarks/sweeps/paper_privileged.yaml --out results/paper_privileged
#   transmask-gym report results/paper_privileged
#
# A smaller run of the same grid (one --set, several key=value pairs): --set 'grid.seeds=[0]' settings.epochs=20
name: paper_privileged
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
  splits: [id, ood]
  scene_kwargs:
    distractors: 4
    obs_mode: privileged
  experiment:
    batch_size: 64
    lr: 0.0001
