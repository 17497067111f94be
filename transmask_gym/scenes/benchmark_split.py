"""The benchmark's fixed split of the covered scenes into dev tasks and held-out test tasks.

- :data:`DEV_SCENES`: where defaults and every method's hyperparameters are chosen (the
  validation search, the mask's default, the distractor presets).
- :data:`TEST_SCENES`: only reported, with the hyperparameters chosen on the dev tasks fixed.
- :func:`scene_role`: ``"dev"`` or ``"test"`` for a scene id.

Why this split: every earlier choice of the default mask and of the training budget was made
on Meta-World pick-place, push and dial-turn and robosuite Lift, and push-back was probed while
deciding it, so those are dev tasks. The Meta-World test tasks are one per family for 16 of
MT50's families (the families differ in what the robot must read: an object, a handle, a
button, a goal), chosen before any of them was run with a learnt policy; the other covered
tasks are dev tasks too, so a search can range widely without touching a test task. robosuite's
Stack and Push are test tasks. The split is data: changing it changes what the test table
means, so it is versioned with the benchmark (``BENCHMARK_VERSION`` in
:mod:`transmask_gym.sweep.store`).

Example:
    >>> scene_role("TransMask/robosuite-lift-v0"), scene_role("TransMask/robosuite-stack-v0")
    ('dev', 'test')
    >>> len([s for s in TEST_SCENES if "metaworld" in s])
    16
"""

from __future__ import annotations

__all__ = ["DEV_SCENES", "TEST_SCENES", "scene_role"]

_TEST_METAWORLD = (
    "assembly",
    "basketball",
    "bin-picking",
    "box-close",
    "button-press-topdown",
    "coffee-push",
    "door-open",
    "drawer-open",
    "faucet-open",
    "hammer",
    "handle-press",
    "lever-pull",
    "peg-insert-side",
    "pick-place-wall",
    "shelf-place",
    "sweep-into",
)
_DEV_METAWORLD = (
    "pick-place",
    "push",
    "dial-turn",
    "push-back",
    "button-press",
    "button-press-topdown-wall",
    "button-press-wall",
    "coffee-button",
    "coffee-pull",
    "disassemble",
    "door-close",
    "door-lock",
    "door-unlock",
    "drawer-close",
    "faucet-close",
    "hand-insert",
    "handle-press-side",
    "handle-pull",
    "handle-pull-side",
    "peg-unplug-side",
    "pick-out-of-hole",
    "plate-slide",
    "plate-slide-back",
    "plate-slide-back-side",
    "plate-slide-side",
    "push-wall",
    "reach",
    "reach-wall",
    "stick-push",
    "sweep",
    "window-close",
    "window-open",
)

TEST_SCENES: tuple[str, ...] = (
    *(f"TransMask/metaworld-{task}-v0" for task in _TEST_METAWORLD),
    "TransMask/robosuite-stack-v0",
    "TransMask/robosuite-push-v0",
)
DEV_SCENES: tuple[str, ...] = (
    *(f"TransMask/metaworld-{task}-v0" for task in _DEV_METAWORLD),
    "TransMask/robosuite-lift-v0",
)


def scene_role(scene: str) -> str:
    """``"dev"`` or ``"test"``: the role of a covered scene in the benchmark.

    Raises:
        ValueError: For a scene that is in neither list (not covered, or a user's own scene).
    """
    if scene in TEST_SCENES:
        return "test"
    if scene in DEV_SCENES:
        return "dev"
    raise ValueError(
        f"{scene!r} is neither a dev nor a test scene of the benchmark "
        "(transmask_gym.scenes.benchmark_split lists both)."
    )
