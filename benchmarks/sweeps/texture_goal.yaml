# The texture claim's goal (issue 31, item 3) at the pilots' size, on the held-out tasks: trained
# on one table (the paper's protocol), is the default TransMASK on the visual state still at 80 %
# of its ID success on tables it never saw (`ood-texture-unseen`: held-out tables that no preset
# or training mix draws from), where plain BC keeps less than half of its own?
#
# The image penalty that the default pays (TransMaskConfig.image_penalty = 1) was chosen in the
# pilots on the dev tasks pick-place and push (benchmarks/texture_pilot.py, the same sizes:
# 30 demos, 150 epochs, 20 rollouts, a 150-step horizon, seed 0; docs/design/texture.md). Here
# it is checked where it was not chosen: robosuite Lift (dev, robosuite's first look), then the
# test tasks of transmask_gym/scenes/benchmark_split.py, Meta-World pick-place-wall and
# sweep-into, robosuite Stack, then Meta-World coffee-push and bin-picking. robosuite Push is
# not here: within 150 steps its scripted expert succeeded on only 0.85 / 0.70 of the id /
# unseen-table episodes (it needs up to 289 steps), so it runs at its own horizon in
# texture_goal_robosuite.yaml, with the robosuite sizes. With 20
# rollouts a split, two standard errors of a difference are about 0.3: this tells a collapse
# from none, not a few points.
#
# Methods: bc, the default, the paper's softmax mask (the default without the image penalty:
# what the penalty changes) and oracle (the relevant boxes and the robot only: the ceiling of a
# perfect mask); 3 seeds. The 3-row sparsemax mask (the default when seed 0 first ran) is out
# of the grid since the switch; its seed-0 records stay in the store, outside the tables. The
# full protocol (100 demos, 50 rollouts, the boxes state) is texture_visual.yaml: about an hour
# a cell on one CPU core.
#
#   transmask-gym sweep benchmarks/sweeps/texture_goal.yaml --budget 2h   # resumable
name: texture_goal
grid:
  scenes:
    - TransMask/robosuite-lift-v0
    - TransMask/metaworld-pick-place-wall-v0
    - TransMask/metaworld-sweep-into-v0
    - TransMask/robosuite-stack-v0
    # Two more held-out object tasks: at 30 demos plain BC reached only 0.1 on pick-place-wall's
    # id split, too few successes to judge a share kept.
    - TransMask/metaworld-coffee-push-v0
    - TransMask/metaworld-bin-picking-v0
  states: [visual]
  methods: [bc, transmask, transmask-softmax, oracle]
  heads: [mlp]
  n_demos: [30]
  seeds: [0, 1, 2]
settings:
  epochs: 150
  n_rollouts: 20
  splits: [id, ood-texture-unseen]
  scene_kwargs:
    distractors: 4
    image_size: 84
    max_episode_steps: 150
  experiment:
    batch_size: 64
    lr: 0.0001
