"""Scene overhead: step/reset time of each TransMask scene against its raw simulator env.

Usage:
    uv run python benchmarks/scene_overhead.py --simulator metaworld [--episodes 100]
    uv run python benchmarks/scene_overhead.py --simulator robosuite [--episodes 100]

For every Meta-World task it measures, in the same run and in alternating rounds:
- step and reset time of the scene with 4 distractors (and with none, which separates the scene
  code's cost from the distractors' physics) (``MetaWorldScene``, unwrapped, and as made
  by ``gymnasium.make``) against Meta-World's own env (``metaworld.MT1`` task set);
- the time of a table-texture swap (``set_table``);
- the scripted expert's success rate on the ID and OOD splits (``--episodes`` per task and split).

For every robosuite task (``--simulator robosuite``), likewise: step time of ``RobosuiteScene``
(4 and 0 distractors, and via ``gymnasium.make``) against robosuite's own env of the same task
(``Lift`` for Push; Panda, OSC_POSE, no distractors, ``hard_reset=False``); reset time soft
(the scene's way) and hard (robosuite's default, the model rebuilt), for both; texture swap time;
expert success on ID and OOD. Goal there: scene step <= 1.10x raw.

Goals: scene step <= 1.25x raw, texture swap <= 1 ms. Results go to
``benchmarks/out/scene_overhead.json`` under the simulator's key (merged, written atomically).
Add another simulator as a ``bench_<simulator>(args)`` function and an entry in ``BENCHES``.
"""

from __future__ import annotations

import argparse
import platform
import warnings
from collections.abc import Callable, Sequence
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

import transmask_gym
from benchmarks._timing import Timing, interleaved, summarize, time_call, write_results

OUT = Path(__file__).parent / "out" / "scene_overhead.json"
METAWORLD_TASKS = ("pick-place-v3", "push-v3", "dial-turn-v3")
STEP_GOAL = 1.25
SWAP_GOAL_MS = 1.0


def step_batch(env: Any, actions: np.ndarray) -> list[float]:
    """Resets ``env`` (untimed) and times one step per action."""
    env.reset()
    return [time_call(partial(env.step, action)) for action in actions]


def reset_batch(env: Any, count: int, seed: int | None = None) -> list[float]:
    """Times ``count`` resets."""
    if seed is None:
        return [time_call(env.reset) for _ in range(count)]
    return [time_call(partial(env.reset, seed=seed + i)) for i in range(count)]


def expert_success(scene_id: str, split: str, episodes: int, seed: int) -> dict[str, float]:
    """Success rate of the scene's expert over ``episodes`` episodes (500 steps at most)."""
    import gymnasium

    env = gymnasium.make(scene_id, split=split)
    expert = transmask_gym.make_expert(env)
    successes, lengths = [], []
    for episode in range(episodes):
        obs, _ = env.reset(seed=seed + episode)
        expert.reset()
        success, steps = False, 0
        while True:
            obs, _, terminated, truncated, info = env.step(expert(obs))
            steps += 1
            if info["success"]:
                success = True
                break
            if terminated or truncated:
                break
        successes.append(success)
        lengths.append(steps)
    env.close()
    return {
        "success_rate": float(np.mean(successes)),
        "episodes": episodes,
        "mean_steps": float(np.mean(lengths)),
    }


def expert_rates(scene_id: str, episodes: int) -> dict[str, dict[str, float]]:
    """The expert's success on ID and OOD, each split with its own seed range."""
    return {
        split: expert_success(scene_id, split, episodes, seed)
        for split, seed in (("id", 0), ("ood", 100_000))
    }


def bench_tasks(
    tasks: Sequence[str],
    action_dim: int,
    args: argparse.Namespace,
    bench_task: Callable[[str, argparse.Namespace, np.ndarray], dict[str, Any]],
    report: Callable[[str, dict[str, Any]], None],
) -> dict[str, Any]:
    """Runs ``bench_task`` for every task with the same seeded random actions, printing each."""
    rng = np.random.default_rng(0)
    results: dict[str, Any] = {}
    for task in tasks:
        actions = rng.uniform(-1.0, 1.0, size=(args.steps_per_round, action_dim))
        results[task] = bench_task(task, args, actions.astype(np.float32))
        report(task, results[task])
    return results


def make_raw_metaworld(task: str) -> Any:
    """Meta-World's own env for ``task``, with a task from its MT1 benchmark set."""
    import metaworld

    benchmark = metaworld.MT1(task, seed=0)
    env = benchmark.train_classes[task]()
    env.set_task(benchmark.train_tasks[0])
    return env


def bench_metaworld_task(
    task: str, args: argparse.Namespace, actions: np.ndarray
) -> dict[str, Any]:
    """Step, reset and texture-swap timings and expert success of one Meta-World scene."""
    import gymnasium

    from transmask_gym.scenes.metaworld.scene import MetaWorldScene
    from transmask_gym.scenes.metaworld.tasks import METAWORLD_TABLES

    scene_id = f"TransMask/metaworld-{task.removesuffix('-v3')}-v0"
    raw = make_raw_metaworld(task)
    scene = MetaWorldScene(task, distractors=4)
    bare = MetaWorldScene(task, distractors=0)  # separates the code's cost from the physics'
    made = gymnasium.make(scene_id, distractors=4)
    for env in (scene, bare, made):
        env.reset(seed=0)
    steps = interleaved(
        args.rounds,
        {
            "raw": partial(step_batch, raw, actions),
            "scene": partial(step_batch, scene, actions),
            "scene_gymnasium_make": partial(step_batch, made, actions),
            "scene_0_distractors": partial(step_batch, bare, actions),
        },
    )
    resets = interleaved(
        args.rounds,
        {
            "raw": partial(reset_batch, raw, args.resets_per_round),
            "scene": partial(reset_batch, scene, args.resets_per_round),
            "scene_0_distractors": partial(reset_batch, bare, args.resets_per_round),
        },
    )
    tables = list(METAWORLD_TABLES) * 500
    swap = summarize([time_call(partial(scene.set_table, table)) for table in tables])
    result = {
        "step": {name: timing.to_dict() for name, timing in steps.items()},
        "reset": {name: timing.to_dict() for name, timing in resets.items()},
        "step_ratio": ratio(steps["scene"], steps["raw"]),
        "step_ratio_gymnasium_make": ratio(steps["scene_gymnasium_make"], steps["raw"]),
        "step_ratio_0_distractors": ratio(steps["scene_0_distractors"], steps["raw"]),
        "reset_ratio": ratio(resets["scene"], resets["raw"]),
        "texture_swap": swap.to_dict(),
        "expert": expert_rates(scene_id, args.episodes),
    }
    for env in (raw, scene, bare, made):
        env.close()
    return result


def bench_metaworld(args: argparse.Namespace) -> dict[str, Any]:
    """Times every Meta-World scene against the raw env and measures expert success."""
    results = bench_tasks(METAWORLD_TASKS, 4, args, bench_metaworld_task, print_task)
    return {
        "baseline": "Meta-World's own env class (metaworld.MT1 task), same process, interleaved",
        "goals": {"step_ratio": STEP_GOAL, "texture_swap_ms": SWAP_GOAL_MS},
        "machine": platform.platform(),
        "tasks": results,
    }


ROBOSUITE_TASKS = ("Lift", "Stack", "Push")
ROBOSUITE_STEP_GOAL = 1.10


def make_raw_robosuite(task: str, hard_reset: bool) -> Any:
    """robosuite's own env for ``task`` (Push: ``Lift``, whose model it extends), no distractors.

    Same robot, controller, control rate and observables as the scene; no cameras.
    """
    import robosuite

    from transmask_gym.scenes.robosuite.scene import osc_pose_config

    return robosuite.make(
        "Lift" if task == "Push" else task,
        robots="Panda",
        controller_configs=osc_pose_config(),
        has_renderer=False,
        has_offscreen_renderer=False,
        use_camera_obs=False,
        use_object_obs=True,
        reward_shaping=True,
        ignore_done=True,
        hard_reset=hard_reset,
        control_freq=20,
        seed=0,
    )


def bench_robosuite_task(
    task: str, args: argparse.Namespace, actions: np.ndarray
) -> dict[str, Any]:
    """Step, reset (hard vs soft) and texture-swap timings and expert success of one scene."""
    import gymnasium

    from transmask_gym.scenes.robosuite.presets import TABLE_TEXTURES
    from transmask_gym.scenes.robosuite.scene import RobosuiteScene

    scene_id = f"TransMask/robosuite-{task.lower()}-v0"
    raw = make_raw_robosuite(task, hard_reset=False)
    raw_hard = make_raw_robosuite(task, hard_reset=True)  # robosuite's default
    endless = 10**9  # timed batches step past the task's horizon, like the raw env
    scene = RobosuiteScene(task, distractors=4, max_episode_steps=endless)
    bare = RobosuiteScene(task, distractors=0, max_episode_steps=endless)  # the raw env's objects
    made = gymnasium.make(scene_id, distractors=4, max_episode_steps=endless)
    scene_hard = RobosuiteScene(task, distractors=4, hard_reset=True)
    for env in (scene, bare, made, scene_hard):
        env.reset(seed=0)
    steps = interleaved(
        args.rounds,
        {
            "raw": partial(step_batch, raw, actions),
            "scene": partial(step_batch, scene, actions),
            "scene_gymnasium_make": partial(step_batch, made, actions),
            "scene_0_distractors": partial(step_batch, bare, actions),
        },
    )
    hard_count = max(1, args.resets_per_round // 10)  # a hard reset rebuilds the model (~1 s)
    resets = interleaved(
        args.rounds,
        {
            "raw_soft": partial(reset_batch, raw, args.resets_per_round),
            "raw_hard": partial(reset_batch, raw_hard, hard_count),
            "scene": partial(reset_batch, scene, args.resets_per_round, 0),
            "scene_0_distractors": partial(reset_batch, bare, args.resets_per_round, 0),
            "scene_hard": partial(reset_batch, scene_hard, hard_count, 0),
        },
    )
    tables = ("light-wood", "dark-wood", "ceramic")
    swapper = RobosuiteScene(task, distractors=0, table=tables)
    swapper.reset(seed=0)
    swap = summarize([time_call(partial(swapper.set_table, t)) for t in tables * 500])
    result = {
        "step": {name: timing.to_dict() for name, timing in steps.items()},
        "reset": {name: timing.to_dict() for name, timing in resets.items()},
        "step_ratio": ratio(steps["scene"], steps["raw"]),
        "step_ratio_gymnasium_make": ratio(steps["scene_gymnasium_make"], steps["raw"]),
        "step_ratio_0_distractors": ratio(steps["scene_0_distractors"], steps["raw"]),
        "reset_ratio": ratio(resets["scene"], resets["raw_soft"]),
        "reset_hard_over_soft": ratio(resets["scene_hard"], resets["scene"]),
        "texture_swap": swap.to_dict(),
        "table_textures_available": len(TABLE_TEXTURES),
        "expert": expert_rates(scene_id, args.episodes),
    }
    for env in (raw, raw_hard, scene, bare, made, scene_hard, swapper):
        env.close()
    return result


def bench_robosuite(args: argparse.Namespace) -> dict[str, Any]:
    """Times every robosuite scene against robosuite's own env and measures expert success."""
    results = bench_tasks(ROBOSUITE_TASKS, 7, args, bench_robosuite_task, print_robosuite_task)
    return {
        "baseline": "robosuite's own env (Lift / Stack; Lift for Push), Panda, OSC_POSE, "
        "hard_reset=False, no cameras, same process, interleaved",
        "goals": {"step_ratio": ROBOSUITE_STEP_GOAL, "texture_swap_ms": SWAP_GOAL_MS},
        "machine": platform.platform(),
        "tasks": results,
    }


def print_robosuite_task(task: str, result: dict[str, Any]) -> None:
    step, reset, expert = result["step"], result["reset"], result["expert"]
    print(
        f"{task:6s} step {step['scene']['median_ms']:.3f} ms vs raw {step['raw']['median_ms']:.3f}"
        f" ms = {result['step_ratio']:.2f}x (goal <= {ROBOSUITE_STEP_GOAL}x; via gymnasium.make "
        f"{result['step_ratio_gymnasium_make']:.2f}x; 0 distractors "
        f"{result['step_ratio_0_distractors']:.2f}x) | reset soft {reset['scene']['median_ms']:.2f}"
        f" ms (raw soft {reset['raw_soft']['median_ms']:.2f} ms), hard "
        f"{reset['scene_hard']['median_ms']:.0f} ms (raw hard {reset['raw_hard']['median_ms']:.0f}"
        f" ms) | texture swap {result['texture_swap']['median_ms'] * 1e3:.1f} us | expert ID "
        f"{expert['id']['success_rate']:.2f}, OOD {expert['ood']['success_rate']:.2f} "
        f"({expert['id']['episodes']} episodes)"
    )


def ratio(scene: Timing, raw: Timing) -> float:
    """Median time of the scene over the raw env's."""
    return scene.median_ms / raw.median_ms


def print_task(task: str, result: dict[str, Any]) -> None:
    step, reset = result["step"], result["reset"]
    expert = result["expert"]
    print(
        f"{task:14s} step {step['scene']['median_ms']:.3f} ms vs raw {step['raw']['median_ms']:.3f}"
        f" ms = {result['step_ratio']:.2f}x (goal <= {STEP_GOAL}x; via gymnasium.make "
        f"{result['step_ratio_gymnasium_make']:.2f}x; 0 distractors "
        f"{result['step_ratio_0_distractors']:.2f}x) | reset {reset['scene']['median_ms']:.2f} ms"
        f" vs {reset['raw']['median_ms']:.2f} ms = {result['reset_ratio']:.2f}x | texture swap "
        f"{result['texture_swap']['median_ms'] * 1e3:.1f} us (goal <= {SWAP_GOAL_MS} ms) | expert"
        f" ID {expert['id']['success_rate']:.2f}, OOD {expert['ood']['success_rate']:.2f} "
        f"({expert['id']['episodes']} episodes)"
    )


BENCHES: dict[str, Callable[[argparse.Namespace], dict[str, Any]]] = {
    "metaworld": bench_metaworld,
    "robosuite": bench_robosuite,
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--simulator", choices=[*BENCHES, "all"], default="all")
    parser.add_argument("--episodes", type=int, default=100, help="expert episodes per split")
    parser.add_argument("--rounds", type=int, default=5, help="alternating timing rounds")
    parser.add_argument("--steps-per-round", type=int, default=400)
    parser.add_argument("--resets-per-round", type=int, default=20)
    args = parser.parse_args()
    if args.episodes < 1:
        parser.error("--episodes must be at least 1")
    warnings.filterwarnings("ignore", message=r"Constant\(s\) may be too high")
    names = list(BENCHES) if args.simulator == "all" else [args.simulator]
    for name in names:
        write_results(OUT, name, BENCHES[name](args))
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
