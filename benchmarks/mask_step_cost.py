"""The mask's own cost: one optimiser step and each of its operations, against no mask.

Usage:
    uv run python benchmarks/mask_step_cost.py [--sizes 42 256 1024] [--rounds 5] [--label after]

For each state size n (batch 64, MLP head 256 x 256 -> 4 actions, MSE, Adam, one torch thread)
it times, in alternating rounds so that load from other processes hits all alike:
- one optimiser step with no mask (SB3's ``FlattenExtractor``); plain trainable ``n x n`` and
  ``3n x n`` linear layers (``linear-n``, ``linear-3n``: the floor of any dense mask of that
  shape, its Adam update over the matrix and the head's wider input included); the default mask
  (``TransMaskConfig.default()``: the paper's square softmax mask, whose image penalty does
  nothing on this state); the square sparsemax mask with unit-L2 rows
  (``transmask-sparsemax-l2``, a candidate of the dev-task re-check); and the default before
  that re-check (``TransMaskConfig.sparsemax_3rows()``: sparsemax, 3 rows per element, unit-L2
  rows, phased column scale); and the ratio of each to no mask;
- each operation of the forward and backward pass of the default and of the previous default:
  the row normaliser (``TransMask.mask``, and for comparison the ``entmax`` package's sort-based
  sparsemax and softmax on the same logits), the product with the state (for the previous
  default also with the L2 row scale, with the phased column scale and with both), the
  standardisation (running statistics, forward only: nothing upstream needs its gradient), the
  MLP head on ``z``, and, for the sparsemax mask where the package has the sparse path
  (``transmask_gym.masking.sparse_product``), its support search and its product on the support
  (forced on, whatever the size), all at the mask's state after the warm-up steps
  (``mask_density``: the fraction of the previous default's entries that are nonzero).
Every time is reported twice: wall clock and the thread's CPU time (``time.thread_time``; on a
shared machine the CPU time is the steadier figure, and the ratios use it).

The same script runs on the version before the fast mask (``PYTHONPATH`` to an export of the
previous commit's ``transmask_gym``): there the row and column scales are ``m x n`` divisions
inside ``TransMask._scaled``, timed alone (the product is its own line); here they are ``(m,)``
/ ``(n,)`` factors applied to ``z`` and ``s`` inside one fused product, timed with it. The
script times whichever the installed extractor has. Results:
``benchmarks/results/speed/mask_step_cost.json``, one section per ``--label`` (written atomically).

With ``--demo-epochs N`` it also times the README demo's training (BC and TransMASK, the demo's
data and trainer) for ``N`` epochs; ``--sizes`` with no value skips the step timings.
"""

from __future__ import annotations

import argparse
import platform
import time
import warnings
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from entmax import sparsemax as entmax_sparsemax
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor, FlattenExtractor
from torch import nn

from benchmarks._timing import summarize, write_results
from transmask_gym import TransMask, TransMaskConfig

OUT = Path(__file__).parent / "results" / "speed" / "mask_step_cost.json"
BATCH = 64
HIDDEN = 256
ACTIONS = 4
STEP_KINDS = (
    "flatten",
    "linear-n",
    "linear-3n",
    "default",
    "square-sparsemax-l2",
    "sparsemax-3rows",
)
PROFILED = ("default", "sparsemax-3rows")
"""The masks whose operations are timed one by one."""
MASK_CONFIGS: dict[str, TransMaskConfig] = {
    "default": TransMaskConfig.default(),
    "square-sparsemax-l2": TransMaskConfig(
        normalization="sparsemax", row_scale="l2", rows_per_element=1, column_scale="none"
    ),
    "sparsemax-3rows": TransMaskConfig.sparsemax_3rows(),
}
Clocked = dict[str, list[float]]


def _space(n: int) -> gym.spaces.Box:
    return gym.spaces.Box(-np.inf, np.inf, (n,), np.float32)


class _Linear(BaseFeaturesExtractor):
    """A plain trainable ``rows x n`` matrix: the floor of any dense mask of that shape."""

    def __init__(self, n: int, rows: int) -> None:
        super().__init__(_space(n), features_dim=rows)
        self.linear = nn.Linear(n, rows, bias=False)

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        return self.linear(observations)


def _extractor(kind: str, n: int) -> BaseFeaturesExtractor:
    torch.manual_seed(0)
    if kind == "flatten":
        return FlattenExtractor(_space(n))
    if kind.startswith("linear-"):
        return _Linear(n, n if kind == "linear-n" else 3 * n)
    return TransMask(_space(n), config=MASK_CONFIGS[kind])


def _timed(function: Callable[[], Any], calls: int, clocks: Clocked) -> None:
    for _ in range(calls):
        wall, cpu = time.perf_counter(), time.thread_time()
        function()
        clocks["cpu"].append(time.thread_time() - cpu)
        clocks["wall"].append(time.perf_counter() - wall)


class _StepWorkload:
    """A model (extractor + MLP head), its Adam optimiser and a fixed data set of batches."""

    def __init__(self, kind: str, n: int, warmup: int = 10) -> None:
        extractor = _extractor(kind, n)
        features = extractor.features_dim
        head = nn.Sequential(
            nn.Linear(features, HIDDEN),
            nn.ReLU(),
            nn.Linear(HIDDEN, HIDDEN),
            nn.ReLU(),
            nn.Linear(HIDDEN, ACTIONS),
        )
        self.model = nn.Sequential(extractor, head)
        self.optimizer = torch.optim.Adam(self.model.parameters(), lr=1e-3)
        generator = torch.Generator().manual_seed(n)
        self.states = torch.randn(16, BATCH, n, generator=generator) * 2 + 1
        self.actions = torch.tanh(self.states[..., :ACTIONS])
        self.batch = 0
        for _ in range(warmup):
            self.step()

    def step(self) -> None:
        index = self.batch % len(self.states)
        self.batch += 1
        self.optimizer.zero_grad()
        loss = (self.model(self.states[index]) - self.actions[index]).pow(2).mean()
        loss.backward()
        self.optimizer.step()


def _forward_backward(
    make: Callable[[], torch.Tensor], upstream: torch.Tensor
) -> Callable[[], Any]:
    return lambda: make().backward(upstream)


def _operations(n: int, workload: _StepWorkload) -> dict[str, Callable[[], Any]]:
    """A mask's operations at its state after the warm-up steps, with backward.

    ``workload`` is the mask's step workload (its extractor and head, after the warm-up steps:
    the rows have begun to settle, as in training).
    """
    extractor, head = workload.model[0], workload.model[1]
    assert isinstance(extractor, TransMask)
    generator = torch.Generator().manual_seed(n)
    states = torch.randn(BATCH, n, generator=generator) * 2 + 1
    with torch.no_grad():
        mask = extractor.mask().clone()
        features = extractor(states).clone()
    logits_leaf = extractor.mask_logits().detach().clone().requires_grad_()
    mask_leaf = mask.clone().requires_grad_()
    upstream_mask = torch.randn(mask.shape, generator=generator)
    upstream_z = torch.randn(BATCH, extractor.rows, generator=generator)
    upstream_head = torch.randn(BATCH, ACTIONS, generator=generator)
    operations: dict[str, Callable[[], Any]] = {
        "row normaliser (TransMask.mask)": lambda: extractor.mask().sum().backward(),
        "sparsemax, entmax package (sort)": _forward_backward(
            lambda: entmax_sparsemax(logits_leaf, dim=-1), upstream_mask
        ),
        "softmax (reference)": _forward_backward(
            lambda: torch.softmax(logits_leaf, dim=-1), upstream_mask
        ),
        "mask product z = s M^T": _forward_backward(
            lambda: nn.functional.linear(states, mask_leaf), upstream_z
        ),
        "standardisation (running, forward)": lambda: extractor.standardizer(states),
        "head (MLP on z)": _forward_backward(lambda: head(features), upstream_head),
    }
    if extractor.row_scale == "none" and extractor.column_scale == "none":
        return operations
    if hasattr(extractor, "_column_exponent"):  # factors applied to s and z, fused backward
        from transmask_gym.masking.scaled_product import scaled_product

        exponent = extractor._column_exponent(mask)
        for name, row, column in (
            ("mask product, L2 row scale", True, None),
            ("mask product, phased column scale", False, exponent),
            ("mask product, both scales", True, exponent),
        ):
            operations[name] = _forward_backward(
                partial(scaled_product, states, mask_leaf, row, column), upstream_z
            )
    else:  # the version before: m x n divisions inside _scaled, then the product
        operations["L2 row scale"] = _scaled_operation(extractor, mask_leaf, upstream_mask, "row")
        operations["phased column scale"] = _scaled_operation(
            extractor, mask_leaf, upstream_mask, "column"
        )
    operations.update(_support_operations(extractor, logits_leaf, states, upstream_z))
    return operations


def _support_operations(
    extractor: TransMask, logits: torch.Tensor, states: torch.Tensor, upstream: torch.Tensor
) -> dict[str, Callable[[], Any]]:
    """The sparse path's operations (where the installed package has it), forced on."""
    try:
        from transmask_gym.masking.sparse_product import find_support, sparse_scaled_product
    except ImportError:  # the version before
        return {}
    hint = extractor._threshold_hint
    support = find_support(logits, hint, min_size=0, max_density=1.0)
    if support is None:
        return {}
    exponent = extractor._column_exponent_of_row_max(support.row_max())
    return {
        "support search (find_support)": partial(
            find_support, logits, hint, min_size=0, max_density=1.0
        ),
        "support product, both scales (sparse path)": _forward_backward(
            partial(sparse_scaled_product, states, logits, support, True, exponent), upstream
        ),
    }


def _scaled_operation(
    extractor: TransMask, mask: torch.Tensor, upstream: torch.Tensor, which: str
) -> Callable[[], Any]:
    row_scale, column_scale = extractor.row_scale, extractor.column_scale

    def run() -> None:
        extractor.row_scale = row_scale if which == "row" else "none"
        extractor.column_scale = column_scale if which == "column" else "none"
        try:
            extractor._scaled(mask).backward(upstream)
        finally:
            extractor.row_scale, extractor.column_scale = row_scale, column_scale

    return run


def _rounds(
    rounds: int, calls: int, operations: dict[str, Callable[[], Any]]
) -> dict[str, dict[str, Any]]:
    clocks: dict[str, Clocked] = {name: {"wall": [], "cpu": []} for name in operations}
    for _ in range(rounds):
        for name, operation in operations.items():
            _timed(operation, calls, clocks[name])
    return {
        name: {clock: summarize(values).to_dict() for clock, values in by_clock.items()}
        for name, by_clock in clocks.items()
    }


def bench(sizes: list[int], rounds: int) -> dict[str, Any]:
    """Per-step and per-operation timings at each size (see the module docstring)."""
    torch.set_num_threads(1)
    results: dict[str, Any] = {
        "machine": platform.platform(),
        "torch": torch.__version__,
        "torch_threads": 1,
        "batch": BATCH,
        "head": [HIDDEN, HIDDEN],
        "rounds": rounds,
        "clock_of_ratios": "cpu",
        "sizes": {},
    }
    for n in sizes:
        calls = 20 if n <= 256 else 3
        workloads = {kind: _StepWorkload(kind, n) for kind in STEP_KINDS}
        steps = _rounds(rounds, calls, {kind: w.step for kind, w in workloads.items()})
        operations = {
            kind: _rounds(rounds, calls, _operations(n, workloads[kind])) for kind in PROFILED
        }
        flat = {clock: steps["flatten"][clock]["median_ms"] for clock in ("cpu", "wall")}
        ratios = {
            kind: {clock: steps[kind][clock]["median_ms"] / flat[clock] for clock in flat}
            for kind in STEP_KINDS
        }
        with torch.no_grad():
            density = float((workloads["sparsemax-3rows"].model[0].mask() > 0).float().mean())
        results["sizes"][str(n)] = {
            "mask_density": density,
            "step_ms": steps,
            "step_ratio_to_no_mask": ratios,
            "operation_ms": operations,
        }
        print(f"n = {n}: one optimiser step, median ms (thread CPU / wall), x no mask (CPU)")
        print(f"  previous default's mask density after the warm-up: {density:.3f}")
        for kind in STEP_KINDS:
            cpu, wall = (steps[kind][clock]["median_ms"] for clock in ("cpu", "wall"))
            print(f"  {kind:<20}{cpu:9.3f}{wall:9.3f}{ratios[kind]['cpu']:8.2f}x")
        for kind, timings in operations.items():
            print(f"  operations of {kind} (forward + backward), median ms (CPU / wall)")
            for name, timing in timings.items():
                cpu, wall = timing["cpu"]["median_ms"], timing["wall"]["median_ms"]
                print(f"    {name:<44}{cpu:9.3f}{wall:9.3f}")
    return results


def demo_training(epochs: int, rounds: int) -> dict[str, Any]:
    """Training time of BC and TransMASK (the default mask) at the README demo's size.

    The demo's data (Meta-World pick-place, 4 distractors, 50 demonstrations, seed 0) and its
    trainer (:func:`~transmask_gym.training.train_policy`: MLP head, batch 64), ``epochs`` of
    its 300 epochs; only ``train_policy`` is timed, after an untimed one-epoch warm-up.
    """
    from transmask_gym.data import CollectConfig, load_or_collect
    from transmask_gym.training import TrainConfig, train_policy

    demos, _ = load_or_collect(
        CollectConfig(
            scene="TransMask/metaworld-pick-place-v0",
            n_demos=50,
            seed=0,
            distractors=4,
            progress=False,
        )
    )

    def train(method: str, method_epochs: int) -> None:
        train_policy(
            TrainConfig(method=method, epochs=method_epochs, train_seed=0, progress=False), demos
        )

    train("bc", 1)
    train("transmask", 1)
    timings = _rounds(rounds, 1, {m: partial(train, m, epochs) for m in ("bc", "transmask")})
    ratio = {
        clock: timings["transmask"][clock]["median_ms"] / timings["bc"][clock]["median_ms"]
        for clock in ("cpu", "wall")
    }
    print(f"demo size, {demos.n_transitions} transitions, {epochs} epochs (CPU / wall s):")
    for method, timing in timings.items():
        cpu, wall = (timing[clock]["median_ms"] / 1e3 for clock in ("cpu", "wall"))
        print(f"  {method:<10}{cpu:9.2f}{wall:9.2f}")
    print(f"  TransMASK / BC: {ratio['cpu']:.2f}x CPU, {ratio['wall']:.2f}x wall")
    return {
        "n_transitions": demos.n_transitions,
        "epochs": epochs,
        "rounds": rounds,
        "seconds": timings,
        "ratio_transmask_to_bc": ratio,
    }


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--sizes", type=int, nargs="*", default=[42, 256, 1024])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument(
        "--label", default="after", help="JSON section name (e.g. before / after the change)"
    )
    parser.add_argument(
        "--demo-epochs",
        type=int,
        default=0,
        help="also time BC and TransMASK training at the demo's size for this many epochs",
    )
    parser.add_argument("--demo-rounds", type=int, default=1)
    parser.add_argument("--out", type=Path, default=OUT, help="JSON file (default: %(default)s)")
    args = parser.parse_args()
    warnings.filterwarnings("ignore", category=UserWarning)
    torch.set_num_threads(1)
    results = bench(args.sizes, args.rounds) if args.sizes else {}
    if args.demo_epochs > 0:
        results["demo_training"] = demo_training(args.demo_epochs, args.demo_rounds)
    write_results(args.out, args.label, results)
    print(f"wrote {args.out} [{args.label}]")


if __name__ == "__main__":
    main()
