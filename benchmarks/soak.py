"""Soak run: ten minutes of simulated walking (120,000 ticks) in one process.

Checks that nothing grows or drifts over a long run: the process's resident memory, the Python
heap (tracemalloc), and the tick time (median per 10 s window). Writes ``soak.csv`` (one row per
window) and ``soak.md`` (the verdict) into the output folder.

    python benchmarks/soak.py --out benchmarks/results/soak [--minutes 10] [--scenario flat]

With an online velocity scenario (``--scenario joystick``) its commands repeat every
``REPEAT`` seconds for the whole run, through the online planner (replanning, forgetting old steps).
"""

from __future__ import annotations

import argparse
import dataclasses
import csv
import resource
import time
import tracemalloc
from pathlib import Path

import numpy as np

from vhwalkgen.scenario import load_scenario
from vhwalkgen.sim.run import simulate

REPEAT = 22.0  # [s] period of an online scenario's repeated commands


def main() -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--minutes", type=float, default=10.0, help="simulated time [min]")
    parser.add_argument("--scenario", default="flat")
    args = parser.parse_args()
    base = load_scenario(args.scenario)
    duration = 60.0 * args.minutes
    cycle = base.walk.single_support + base.walk.double_support
    steps = int((duration - base.walk.initial_double_support) / cycle) - 2
    if base.velocity is not None and base.velocity.online:
        segments = [
            (k * REPEAT + t, *rest)
            for k in range(int(duration // REPEAT) + 1)
            for (t, *rest) in base.velocity.segments
            if k * REPEAT + t < duration
        ]
        velocity = dataclasses.replace(base.velocity, segments=tuple(segments), duration=duration)
        scenario = base.replace(duration=duration, velocity=velocity)
    else:
        scenario = base.replace(duration=duration, walk=dataclasses.replace(base.walk, steps=steps))
    window_ticks = int(round(10.0 / scenario.tick))
    rows: list[dict[str, float]] = []
    tracemalloc.start()
    start = time.perf_counter()
    marks = {"tick": 0, "t": start}

    def progress(done: int) -> None:
        if done % window_ticks:
            return
        heap, _ = tracemalloc.get_traced_memory()
        rows.append(
            {
                "ticks": done,
                "wall_s": time.perf_counter() - start,
                "rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
                "heap_mib": heap / 2**20,
                "window_ms_per_tick": 1e3 * (time.perf_counter() - marks["t"]) / (done - marks["tick"]),
            }
        )
        marks["tick"], marks["t"] = done, time.perf_counter()

    result = simulate(scenario, progress=progress)
    tick_ms = result.log["build_ms"] + result.log["solve_ms"]
    windows = np.array_split(tick_ms, max(len(rows), 1))
    for row, chunk in zip(rows, windows):
        row["median_tick_ms"] = float(np.median(chunk))
    args.out.mkdir(parents=True, exist_ok=True)
    with open(args.out / "soak.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    first, last = rows[len(rows) // 10], rows[-1]
    medians = np.array([r["median_tick_ms"] for r in rows])
    slope = np.polyfit(np.arange(len(medians)), medians, 1)[0] * len(medians)
    summary = result.summary
    lines = [
        f"# Soak run: {args.minutes:g} min of simulated walking ({summary['ticks']} ticks, {steps} steps)",
        "",
        f"- wall time: {time.perf_counter() - start:.0f} s; statuses: {summary['status_counts']}",
        f"- ZMP worst excursion: {1e3 * summary['zmp_excursion']['worst_m']:.3f} mm",
        f"- resident memory (max RSS): {first['rss_mib']:.1f} MiB at 10 % of the run, {last['rss_mib']:.1f} MiB at the end",
        f"- Python heap: {first['heap_mib']:.2f} MiB at 10 %, {last['heap_mib']:.2f} MiB at the end (the log itself is preallocated)",
        f"- median tick per 10 s window: first {medians[0]:.3f} ms, last {medians[-1]:.3f} ms, "
        f"fitted change over the run {slope:+.3f} ms",
        "",
    ]
    (args.out / "soak.md").write_text("\n".join(lines))
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
