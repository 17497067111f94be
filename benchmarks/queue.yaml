# The order in which the tracked results store is filled (issue 26, item 4), one entry per
# sweep: its file and optional --set overrides. `python benchmarks/run_queue.py --budget 2h` runs
# them in this order, each resuming from its store, until the budget is spent; commit
# benchmarks/results/ at every stop.
- file: benchmarks/sweeps/test_privileged.yaml
# The texture goal on the held-out tasks: bc and the default on every seed first, then robosuite
# at the paper's size, then the paper's mask and oracle beside them.
- file: benchmarks/sweeps/texture_goal.yaml
  set: ["grid.methods=[bc,transmask]"]
- file: benchmarks/sweeps/texture_goal_robosuite.yaml
# The visual state's training budget searched on robosuite's dev task: the fixed lr 1e-4 x 150
# epochs left plain BC at 0 on Stack and Push, and on the privileged Lift BC's search chose
# lr 1e-3 (lift_fair.yaml). The choice is to be fixed for the test tasks Stack and Push.
- file: benchmarks/sweeps/texture_goal_robosuite.yaml
  set: [name=texture_goal_robosuite_search, "grid.scenes=[TransMask/robosuite-lift-v0]", "settings.experiment.tune_lr=[0.0001,0.0003,0.001]", "settings.experiment.tune_epochs=[50,150]"]
- file: benchmarks/sweeps/texture_goal.yaml
# The same tasks trained on the table mix, and plain BC on the boxes state (no image features:
# the texture-blind reference), each in a store of its own.
- file: benchmarks/sweeps/texture_goal.yaml
  set: [name=texture_goal_mix, "grid.methods=[bc,transmask]", "settings.experiment.table_mix=[mix]"]
- file: benchmarks/sweeps/texture_goal.yaml
  set: [name=texture_goal_boxes, "grid.states=[boxes]", "grid.methods=[bc]"]
# The default re-checked on dev tasks (the test table showed it losing to BC once): its
# candidates, then 3 rows per element without the column scale in a store of its own.
- file: benchmarks/sweeps/dev_default.yaml
- file: benchmarks/sweeps/dev_default.yaml
  set: [name=dev_default_unscaled, "grid.methods=[transmask-sparsemax-3rows]", "settings.method_kwargs.transmask-sparsemax-3rows.column_scale=none"]
# The same candidates without distractors, where a mask has nothing to remove.
- file: benchmarks/sweeps/dev_default_0d.yaml
- file: benchmarks/sweeps/dev_default_0d.yaml
  set: [name=dev_default_0d_unscaled, "grid.methods=[transmask-sparsemax-3rows]", "settings.method_kwargs.transmask-sparsemax-3rows.column_scale=none"]
- file: benchmarks/sweeps/test_privileged_0d.yaml
- file: benchmarks/sweeps/paper_privileged_powered.yaml
# The texture claim's full protocol.
- file: benchmarks/sweeps/texture_visual.yaml
- file: benchmarks/sweeps/texture_visual.yaml
  set: [name=texture_visual_mix, "settings.experiment.table_mix=[mix]"]
