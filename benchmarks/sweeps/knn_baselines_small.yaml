# VINN and CLASS against BC at a size this 2-core CPU affords: Meta-World pick-place, privileged
# and visual states, ID / OOD. VINN, CLASS (kNN) and CLASS-MLP (the MLP head on CLASS's frozen
# encoder) collect their demos half on the ID table (wood) and half on the OOD table (marble), as
# in the paper (their methods' default table_mix); the report marks those rows "trained on both
# tables". In the visual state the demos keep their camera frames (store_images), so VINN
# pre-trains byol-pytorch on the images and acts on the scene's features of its own trunk.
#
#   nice -n 10 transmask-gym sweep benchmarks/sweeps/knn_baselines_small.yaml \
#       --out results/knn_baselines_small --report
name: knn_baselines_small
grid:
  scenes: [TransMask/metaworld-pick-place-v0]
  states: [privileged, visual]
  methods: [bc, vinn, class, class-mlp]
  heads: [mlp]
  n_demos: [10]
  seeds: [0]
settings:
  epochs: 50
  n_rollouts: 10
  splits: [id, ood]
  scene_kwargs:
    distractors: 4
    image_size: 32
    max_episode_steps: 150
  experiment:
    n_envs: 2
    store_images: true
  method_kwargs:
    vinn: {epochs: 10, batch_size: 64}
    class: {steps: 300, batch_size: 160}
    class-mlp: {steps: 300, batch_size: 160}
