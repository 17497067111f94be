# Issue 14's comparison as a sweep: SAC with plain flatten, a fresh TransMask, and TransMask
# warm-started (frozen) from the BC cell of the same seed, on Meta-World reach with 4 distractors.
# Success vs environment steps on ID and OOD, 3 seeds (the settings of
# benchmarks/rl_reach_curves.py, sized for a 2-core CPU). Run:
#   transmask-gym sweep benchmarks/sweeps/rl_reach.yaml --out results/rl_reach --report
# Smaller: --set rl.settings.total_steps=2000 'rl.seeds=[0]' 'grid.seeds=[0]'
name: rl_reach
grid:
  scenes: [TransMask/metaworld-reach-v0]
  methods: [transmask]          # the BC cells the warm start reads (reported as BC cells too)
  heads: [mlp]
  n_demos: [20]
  seeds: [0, 1, 2]
settings:
  epochs: 100
  n_rollouts: 20
  splits: [id, ood]
  scene_kwargs:
    distractors: 4
rl:
  algorithms: [sac]
  seeds: [0, 1, 2]
  methods:
    flatten: {extractor: flatten}
    transmask: {extractor: transmask-softmax}   # a fresh mask for RL: the dense softmax start
    transmask-bc-frozen:
      extractor: transmask
      mask: frozen
      warm_start: {method: transmask}   # the BC cell of the same scene and seed
  settings:
    total_steps: 8000
    eval_every: 2000
    max_episode_steps: 60
    lr: 0.001
    learning_starts: 1000
    net_arch: [64, 64]
    batch_size: 128
    algo_kwargs: {gamma: 0.9}
    standardize_steps: 500
  evaluation:
    n_envs: 2
