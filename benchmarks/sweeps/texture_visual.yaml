# The texture protocol (issue 31): the table is the only factor. Each cell trains on one table
# (the ID table, the paper's protocol) and is tested on `id`, on `ood-texture` (the OOD table:
# Meta-World marble, robosuite ceramic) and on `ood-texture-unseen` (held-out tables that no
# preset or training mix draws from: Meta-World's generated gen-8 ... gen-11, robosuite's
# red-wood, wood-tiles, yellow-plaster, light-gray-floor-tile, brass-ambra, clay; one per reset).
# The same file trains on the simulator's table mix with
#   --set name=texture_visual_mix 'settings.experiment.table_mix=[mix]'
# (Meta-World: wood, granite, darkwood, gen-0 ... gen-7; robosuite: nine textures; see
# transmask_gym/data/table_mix.py); benchmarks/queue.yaml runs both, each in its own store.
#
# States: `visual` (boxes + ResNet-18 features of both cameras; the features see the table) and
# `boxes` (segmentation boxes + robot: the texture-blind reference). `oracle` keeps only the
# relevant boxes and the robot: the ceiling of a perfect mask.
#
# Scenes, per transmask_gym/scenes/benchmark_split.py: dev tasks Meta-World pick-place and push,
# robosuite Lift (choose settings on these only); test tasks Meta-World pick-place-wall and
# sweep-into, robosuite Stack and Push (only reported).
#
# Image encoder weights: ImageNet when torchvision's cache holds them (nothing is downloaded),
# else a seeded random init (recorded as weights_used in every result).
#
# Size: 7 scenes x 2 states x 4 methods x 3 seeds = 168 cells per table setting (336 with the
# mix). A visual cell (100 demos, 3 x 50 rollouts of up to 150 steps) is about an hour on one
# CPU core at ~70 ms a visual step; use a GPU machine (MUJOCO_GL=egl) where one is free.
#
#   transmask-gym sweep benchmarks/sweeps/texture_visual.yaml --budget 2h   # resumable
#   transmask-gym sweep benchmarks/sweeps/texture_visual.yaml --budget 2h \
#       --set name=texture_visual_mix 'settings.experiment.table_mix=[mix]'
name: texture_visual
grid:
  scenes:
    - TransMask/metaworld-pick-place-v0
    - TransMask/metaworld-push-v0
    - TransMask/robosuite-lift-v0
    - TransMask/metaworld-pick-place-wall-v0
    - TransMask/metaworld-sweep-into-v0
    - TransMask/robosuite-stack-v0
    - TransMask/robosuite-push-v0
  states: [visual, boxes]
  methods: [bc, transmask-softmax, transmask, oracle]
  heads: [mlp]
  n_demos: [100]
  seeds: [0, 1, 2]
settings:
  epochs: 200
  n_rollouts: 50
  splits: [id, ood-texture, ood-texture-unseen]
  scene_kwargs:
    distractors: 4
    image_size: 84
    max_episode_steps: 150
  experiment:
    batch_size: 64
    lr: 0.0001
