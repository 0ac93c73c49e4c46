"""Cost per tick with and without step timing adaptation, side by side in one process.

Usage: ``python benchmarks/step_timing_cost.py [--reps 3]``. Runs 7 s of paper-sim1 unpushed and
pushed (270 deg, 0.35 m/s at 2.0 s: the fixed timing falls, the adapted one recovers) with the
timing fixed and adapted, interleaved, and prints the median, p99 and worst tick
(``build_ms + solve_ms`` of the log, the median over the repetitions), the ticks at which the
landing time moved (retimed) and the time of the DCM search itself (docs/push-recovery.md,
"Cost per tick").
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from vhwalkgen.scenario import load_scenario
from vhwalkgen.sim.plant import Impulse
from vhwalkgen.sim.run import simulate
from vhwalkgen.sim.timing import StepTiming, TimingSettings

SEARCH: list[float] = []
_LANDING = StepTiming.landing


def _timed(self, *args, **kwargs):
    start = time.perf_counter()
    out = _LANDING(self, *args, **kwargs)
    SEARCH.append(1e3 * (time.perf_counter() - start))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reps", type=int, default=3)
    reps = parser.parse_args().reps
    StepTiming.landing = _timed  # type: ignore[method-assign]
    base = load_scenario("paper-sim1").replace(duration=7.0)
    runs = {"unpushed": (), "pushed 270 deg 0.35 m/s at 2.0 s": (Impulse(2.0, (0.0, -0.35, 0.0)),)}
    stats: dict[tuple[str, bool], list[dict[str, float]]] = {}
    outcome: dict[tuple[str, bool], str] = {}
    for _ in range(reps):
        for label, pushes in runs.items():
            for adapt in (False, True):
                SEARCH.clear()
                result = simulate(base.replace(disturbances=pushes, timing=TimingSettings(adapt=adapt)))
                log = result.log
                tick = log["build_ms"] + log["solve_ms"]
                end, support = log["phase_end"], log["support"]
                moved = np.r_[False, (end[1:] != end[:-1]) & (support[1:] == support[:-1])]
                stats.setdefault((label, adapt), []).append(
                    {
                        "median": float(np.median(tick)),
                        "p99": float(np.percentile(tick, 99)),
                        "worst": float(tick.max()),
                        "retimed": float(moved.sum()),
                        "retimed_worst": float(tick[moved].max()) if moved.any() else float("nan"),
                        "search_us": 1e3 * float(np.median(SEARCH)) if SEARCH else float("nan"),
                    }
                )
                outcome[(label, adapt)] = result.summary["outcome"]
    for (label, adapt), rows in stats.items():
        m = {k: float(np.median([r[k] for r in rows])) for k in rows[0]}
        print(
            f"{label:34s} {'adapted' if adapt else 'fixed':8s} median {m['median']:.3f} ms"
            f"  p99 {m['p99']:.3f} ms  worst {m['worst']:.3f} ms  retimed ticks {m['retimed']:.0f}"
            f" (worst {m['retimed_worst']:.3f} ms)  search {m['search_us']:.1f} us  {outcome[(label, adapt)]}"
        )


if __name__ == "__main__":
    main()
