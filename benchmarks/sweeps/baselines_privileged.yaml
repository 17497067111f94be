# The privileged-state rows of the paper's Table 1 with the reference selectors beside them:
# BC, VAE, the oracle (the head sees only the relevant elements: the upper bound of a perfect
# mask), group lasso and stochastic gates (sparse feature selection), TransMASK (the default
# mask), on the three Meta-World tasks and robosuite Lift, MLP head, ID / OOD and the factor splits that
# move the distractors (ood-distractors) and the target (ood-target) alone. VINN, CLASS (kNN)
# and CLASS-MLP collect their demos half on the ID and half on the OOD table (their default
# table_mix, as in the paper; the report marks them "trained on both tables").
#
# Method options are per method (settings.method_kwargs); the values below are the registry's
# defaults, written out so the report's reader sees them.
#
#   transmask-gym sweep benchmarks/sweeps/baselines_privileged.yaml --out results/baselines
#   transmask-gym report results/baselines
#
# At the size a shared 2-core machine affords (2 scenes, 1 seed, 30 demos, 100 epochs, 20
# rollouts per split; one --set, several key=value pairs):
#   nice -n 10 transmask-gym sweep benchmarks/sweeps/baselines_privileged.yaml \
#     --out results/baselines_small --set \
#     'grid.scenes=[TransMask/metaworld-pick-place-v0, TransMask/robosuite-lift-v0]' \
#     'grid.seeds=[0]' 'grid.n_demos=[30]' settings.epochs=100 settings.n_rollouts=20 \
#     'settings.scene_overrides={}'
name: baselines_privileged
grid:
  scenes:
    - TransMask/metaworld-pick-place-v0
    - TransMask/metaworld-push-v0
    - TransMask/metaworld-dial-turn-v0
    - TransMask/robosuite-lift-v0
  methods: [bc, vae, oracle, group-lasso, stg, vinn, class, class-mlp, transmask]
  heads: [mlp]
  n_demos: [100]
  seeds: [0, 1, 2]
settings:
  epochs: 200
  n_rollouts: 100
  splits: [id, ood, ood-distractors, ood-target]
  scene_kwargs:
    distractors: 4
    obs_mode: privileged
  scene_overrides:
    TransMask/metaworld-dial-turn-v0: {distractors: 3}
  method_kwargs:
    vae: {latent_dim: 16, beta: 0.001}
    group-lasso: {strength: 0.001, groups: element}
    stg: {strength: 0.01, sigma: 0.5}
    vinn: {epochs: 50, k: 5, temperature: 1.0}
    class: {steps: 2000, quantile: 0.025, k: 64, temperature: 0.02}
    class-mlp: {steps: 2000, quantile: 0.025}
  experiment:
    batch_size: 64
    lr: 0.0001
