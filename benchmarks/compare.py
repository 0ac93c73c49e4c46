"""Before/after: the same closed-loop walks timed for two source trees, side by side in one run.

Each tree runs in its own process (``PYTHONPATH`` pointing at its ``src``), alternately and
over several rounds, so both see the same host. The worker only uses ``load_scenario`` and
``simulate`` and times ``WalkingController.tick`` by wrapping it, so it runs on old revisions
too. :func:`export_revision` writes a git revision's ``src`` to a folder.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tarfile
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["export_revision", "compare_trees", "CASES"]

#: (scenario, mode) pairs compared by default.
CASES = (
    ("paper-sim1", "inside"),
    ("paper-sim1", "paper"),
    ("paper-sim2", "inside"),
    ("paper-sim2", "paper"),
    ("flat", "inside"),
)

_WORKER = r"""
import json, sys, time
import numpy as np
from vhwalkgen.scenario import load_scenario
from vhwalkgen.sim import controller as control
from vhwalkgen.sim.run import simulate
wall, cpu = [], []
tick = control.WalkingController.tick
def timed(self, t, state):
    c0, t0 = time.thread_time(), time.perf_counter()
    out = tick(self, t, state)
    wall.append(1e3 * (time.perf_counter() - t0)); cpu.append(1e3 * (time.thread_time() - c0))
    return out
control.WalkingController.tick = timed
sc = load_scenario(sys.argv[1]).replace(paper_faithful=sys.argv[2] == "paper", duration=float(sys.argv[3]))
log = simulate(sc).log
final = [float(log[c][-1]) for c in ("com_x", "com_y", "com_z", "com_vx", "com_vy", "com_vz")]
print(json.dumps({"tick": wall, "cpu": cpu, "qp": [float(x) for x in log["qp_ms"]], "final": final}))
"""


def export_revision(revision: str, repository: Path, folder: Path) -> Path:
    """Write ``revision``'s ``src`` into ``folder``; returns the ``src`` path to put on ``PYTHONPATH``."""
    with tempfile.TemporaryFile() as archive:
        subprocess.run(["git", "archive", revision, "src"], cwd=repository, stdout=archive, check=True)
        archive.seek(0)
        with tarfile.open(fileobj=archive) as tar:
            try:
                tar.extractall(folder, filter="data")
            except TypeError:  # Python without extraction filters (< 3.10.12)
                tar.extractall(folder)  # noqa: S202 - our own repository's archive
    return folder / "src"


def _run(src: Path, scenario: str, mode: str, duration: float) -> dict[str, Any]:
    env = dict(os.environ, PYTHONPATH=str(src))
    out = subprocess.run(
        [sys.executable, "-c", _WORKER, scenario, mode, str(duration)],
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    result: dict[str, Any] = json.loads(out.stdout.strip().splitlines()[-1])
    return result


def compare_trees(
    before: Path,
    after: Path,
    *,
    cases: Sequence[tuple[str, str]] = CASES,
    duration: float = 15.0,
    rounds: int = 3,
    progress: Callable[[str], None] | None = None,
) -> list[dict[str, Any]]:
    """One row per case of the walks of both trees.

    Each row holds the median, 99th percentile and worst tick before and after (medians over the
    rounds), the ratio of the medians, and how far apart the two walks end (COM state, max abs).
    """
    rows = []
    for scenario, mode in cases:
        runs: dict[str, list[dict[str, Any]]] = {"before": [], "after": []}
        for r in range(rounds):
            for label in ("before", "after") if r % 2 == 0 else ("after", "before"):
                if progress is not None:
                    progress(f"compare: {scenario} ({mode}) {label}, round {r + 1}/{rounds}")
                runs[label].append(_run(before if label == "before" else after, scenario, mode, duration))
        row: dict[str, Any] = {
            "scenario": scenario,
            "mode": "default" if mode == "inside" else "paper-faithful",
        }
        for label in ("before", "after"):
            for key in ("tick", "cpu", "qp"):
                for stat, fn in (
                    ("median", np.median),
                    ("p99", lambda x: np.percentile(x, 99)),
                    ("worst", np.max),
                ):
                    row[f"{label}_{key}_{stat}"] = float(np.median([fn(run[key]) for run in runs[label]]))
        row["ratio"] = row["before_tick_median"] / row["after_tick_median"]
        row["cpu_ratio"] = row["before_cpu_median"] / row["after_cpu_median"]
        row["final_state_difference"] = float(
            np.max(np.abs(np.array(runs["before"][0]["final"]) - np.array(runs["after"][0]["final"])))
        )
        rows.append(row)
    return rows
