"""The constraint rows' two paths side by side: Numba kernels against NumPy, in one process.

Two closed loops of the same scenario, one per path (``VHWALKGEN_NUMBA=0`` while the NumPy one is
built), tick by tick in alternating order, so that both see the same host. Prints the median
whole tick, QP and outside-QP time of each after a warm-up, their ratios, and how far apart the
two walks end (COM state). Needs Numba (the ``fast`` extra).

    python benchmarks/kernels.py [--scenario paper-sim1] [--ticks 3000] [--steps N] [--warmup 100]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from vhwalkgen.mpc import kernels
from vhwalkgen.scenario import load_scenario
from vhwalkgen.sim.run import closed_loop


def _loop(scenario, compiled: bool):
    saved = os.environ.get("VHWALKGEN_NUMBA")
    os.environ["VHWALKGEN_NUMBA"] = "1" if compiled else "0"
    try:
        controller, plant = closed_loop(scenario)
    finally:
        if saved is None:
            del os.environ["VHWALKGEN_NUMBA"]
        else:
            os.environ["VHWALKGEN_NUMBA"] = saved
    assert controller.generator.constraints.compiled is compiled
    return controller, plant


def main() -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scenario", default="paper-sim1")
    parser.add_argument("--ticks", type=int, default=3000)
    parser.add_argument("--warmup", type=int, default=100)
    parser.add_argument("--steps", type=int, default=None, help="preview steps N (default: the scenario's)")
    args = parser.parse_args()
    if not kernels.available():
        parser.error("numba is not installed (pip install vhwalkgen[fast])")
    scenario = load_scenario(args.scenario)
    if args.steps is not None:
        from vhwalkgen.benchmark.scaling import _walking, phases_needed

        scenario = _walking(scenario).replace(steps=args.steps)
        scenario = scenario.replace(phases=phases_needed(scenario))
    loops = {"numpy": _loop(scenario, False), "numba": _loop(scenario, True)}
    count = min(args.ticks, scenario.ticks)
    wall = {name: np.zeros(count) for name in loops}
    qp = {name: np.zeros(count) for name in loops}
    for i in range(count):
        for name in ("numpy", "numba") if i % 2 else ("numba", "numpy"):
            controller, plant = loops[name]
            t0 = time.perf_counter()
            outcome = controller.tick(i * scenario.tick, plant.state)
            wall[name][i] = 1e3 * (time.perf_counter() - t0)
            plant.advance(outcome.jerk)
            qp[name][i] = outcome.plan.qp_ms
    kept = slice(min(args.warmup, count // 2), None)
    load = " ".join(f"{x:.2f}" for x in os.getloadavg()) if hasattr(os, "getloadavg") else "n/a"
    print(f"{args.scenario}, N = {scenario.generator.steps}, {count - kept.start} ticks (load {load})")
    print("path    tick median  p99      QP median  outside QP")
    medians = {}
    for name in loops:
        tick, inner = wall[name][kept], qp[name][kept]
        medians[name] = (np.median(tick), np.median(inner), np.median(tick - inner))
        print(
            f"{name:6}  {medians[name][0]:.3f} ms    {np.percentile(tick, 99):.3f}    "
            f"{medians[name][1]:.3f} ms   {medians[name][2]:.3f} ms"
        )
    ratios = [medians["numpy"][k] / medians["numba"][k] for k in range(3)]
    print(f"ratio   {ratios[0]:.2f}x                  {ratios[1]:.2f}x      {ratios[2]:.2f}x")
    difference = np.abs(loops["numpy"][1].state - loops["numba"][1].state).max()
    print(f"COM state difference at the end: {difference:.1e}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
