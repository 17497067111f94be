# The image columns of the paper's Table 1 (MLP head), on this project's MuJoCo scenes: the same
# grid as paper_privileged.yaml with a `states` axis, so one report shows Table 1 by state
# (privileged / boxes / visual). `visual` is s = [phi_env, phi_ego, phi_seg, x]: ResNet-18
# features of the static and the wrist camera (64 per camera after a fixed projection), the
# segmentation boxes of every object in both cameras, and the robot state; `boxes` is
# [phi_seg, x]. The OOD split swaps the table texture, which the image features now see.
#
# Image encoder weights: ImageNet when torchvision's cache holds them (nothing is downloaded),
# else a seeded random init (recorded as weights_used in every result).
#
# Cost on a 2-core CPU: a visual step is ~60-130 ms (two RGB renders, two segmentation renders,
# ResNet-18 on two 84x84 images), so one visual cell of 100 demos x 100 rollouts x 2 splits is
# hours; use a GPU machine (MUJOCO_GL=egl, image device cuda) or a smaller run:
#
#   transmask-gym sweep benchmarks/sweeps/paper_visual.yaml --out results/paper_visual
#   transmask-gym report results/paper_visual
#
# The small run measured for issue 10 (pick-place only, 20 demos, 100 epochs, 20 rollouts, a
# 150-step horizon; the expert needs ~50):
#   --set 'grid.scenes=[TransMask/metaworld-pick-place-v0]' 'grid.n_demos=[20]' 'grid.seeds=[0]'
#         settings.epochs=100 settings.n_rollouts=20 settings.scene_kwargs.max_episode_steps=150
name: paper_visual
grid:
  scenes:
    - TransMask/metaworld-pick-place-v0
    - TransMask/metaworld-push-v0
    - TransMask/metaworld-dial-turn-v0
    - TransMask/robosuite-lift-v0
    - TransMask/robosuite-push-v0
    - TransMask/robosuite-stack-v0
  states: [privileged, boxes, visual]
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
    image_size: 84
  experiment:
    batch_size: 64
    lr: 0.0001
