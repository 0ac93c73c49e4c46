"""Where the QP time goes inside DAQP: its Python model's ``update``, its ``solve``, and our wrapper.

Walks a scenario in closed loop with DAQP's ``Model.update`` and ``Model.solve`` timed, then, on
one least-distance QP from the middle of the walk, times ``update`` with and without the constraint
matrix (DAQP re-forms ``M = A R^-1`` whenever A is passed, even with the identity Hessian the
least-distance QPs have). Prints medians per QP [us].

    python benchmarks/daqp_split.py [--scenario paper-sim1] [--ticks 3000]
"""

from __future__ import annotations

import argparse
import time
import timeit

import daqp
import numpy as np

from vhwalkgen.qp import daqp_
from vhwalkgen.scenario import load_scenario
from vhwalkgen.sim.loop import closed_loop

_MODEL = daqp.Model


class _TimedModel:
    """``daqp.Model`` with its update and solve timed."""

    times: dict[str, list[float]] = {"update": [], "solve": []}

    def __init__(self) -> None:
        self._model = _MODEL()

    @property
    def settings(self):
        return self._model.settings

    @settings.setter
    def settings(self, value) -> None:
        self._model.settings = value

    def setup(self, *args):
        return self._model.setup(*args)

    def update(self, **kwargs):
        t0 = time.perf_counter()
        out = self._model.update(**kwargs)
        self.times["update"].append(time.perf_counter() - t0)
        return out

    def solve(self):
        t0 = time.perf_counter()
        out = self._model.solve()
        self.times["solve"].append(time.perf_counter() - t0)
        return out


def main() -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scenario", default="paper-sim1")
    parser.add_argument("--ticks", type=int, default=3000)
    args = parser.parse_args()
    scenario = load_scenario(args.scenario)
    recorded: list[tuple[np.ndarray, ...]] = []
    calls: list[float] = []
    solve = daqp_._Workspace.solve

    def timed_solve(self, g, A, lower, upper, equality):
        t0 = time.perf_counter()
        out = solve(self, g, A, lower, upper, equality)
        calls.append(time.perf_counter() - t0)
        if self._hessian is None and not recorded and len(calls) >= 1000 and out.status.name == "SOLVED":
            recorded.append(tuple(np.array(a, copy=True) for a in (g, A, lower, upper, equality)))
        return out

    daqp.Model = _TimedModel  # (the backend builds its models from the module)
    daqp_._Workspace.solve = timed_solve
    controller, plant = closed_loop(scenario)
    ticks = min(args.ticks, scenario.ticks)
    for i in range(ticks):
        plant.advance(controller.tick(i * scenario.tick, plant.state).jerk)
    update, inner = (1e6 * float(np.median(_TimedModel.times[k])) for k in ("update", "solve"))
    call = 1e6 * float(np.median(calls))
    print(f"{args.scenario}, {ticks} ticks, {len(calls)} QPs; medians per QP [us]:")
    print(f"  whole backend call {call:6.1f}")
    print(f"  DAQP update        {update:6.1f}   (data in, LDP re-formed)")
    print(f"  DAQP solve         {inner:6.1f}   (the active-set iterations)")
    print(f"  our wrapper        {call - update - inner:6.1f}   (clipping, pattern lookup, multipliers)")
    g, A, lower, upper, equality = recorded[0]
    up, lo = np.minimum(upper, daqp_._INF), np.maximum(lower, -daqp_._INF)
    model = _MODEL()
    model.setup(np.eye(A.shape[1]), g, A, up, lo, np.where(equality, 5, 0).astype(np.intc))
    model.solve()
    bounds = {"f": g, "bupper": up, "blower": lo}
    for label, kwargs in (("with A", {**bounds, "A": A}), ("without A", bounds)):
        best = min(timeit.repeat(lambda kwargs=kwargs: model.update(**kwargs), number=2000, repeat=5)) / 2000
        print(f"  update {label:9s}  {1e6 * best:6.1f}   (one {A.shape[0]} x {A.shape[1]} QP, tight loop)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
