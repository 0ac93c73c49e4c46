"""Instructions per closed-loop tick under valgrind's callgrind: a cost the host's noise cannot touch.

Two runs of ``simulate`` (logging included) with different numbers of ticks; the difference of
their instruction counts over the difference of ticks is the cost per tick, start-up excluded.
The worker uses only ``load_scenario`` and ``simulate``, so it also measures other source trees
(``pythonpath``), for before/after comparisons.

The kernels need Numba's cache filled for the CPU that valgrind presents (its cache entries are
keyed by CPU, and valgrind's is not the machine's): otherwise the first of the two runs compiles
every kernel and the second loads them, and the difference is meaningless (even negative). So a
one-tick run under valgrind comes first; it compiles and caches the kernels (several minutes the
first time on a machine, seconds after), and both counted runs then load them alike (two counts
agree to 0.1 %).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys

__all__ = ["valgrind_available", "instructions_per_tick"]

_WORKER = (
    "import sys\n"
    "from vhwalkgen.scenario import load_scenario\n"
    "from vhwalkgen.sim.run import simulate\n"
    "sc = load_scenario(sys.argv[1]).replace(paper_faithful=sys.argv[2] == 'paper')\n"
    "simulate(sc.replace(duration=int(sys.argv[3]) * sc.tick))\n"
)


def valgrind_available() -> bool:
    """Whether ``valgrind`` is on the PATH."""
    return shutil.which("valgrind") is not None


def _count(scenario: str, mode: str, ticks: int, pythonpath: str | None) -> int:
    env = dict(os.environ)
    env["VHWALKGEN_NUMBA"] = "1"  # (older trees measured with --against had a NumPy path behind it)
    # One BLAS thread: OpenBLAS's idle threads spin, and callgrind counts their spinning too.
    env["OPENBLAS_NUM_THREADS"] = env["OMP_NUM_THREADS"] = "1"
    if pythonpath:
        env["PYTHONPATH"] = pythonpath
    cmd = [
        "valgrind",
        "--tool=callgrind",
        "--callgrind-out-file=/dev/null",
        sys.executable,
        "-c",
        _WORKER,
        scenario,
        mode,
        str(ticks),
    ]
    out = subprocess.run(cmd, capture_output=True, text=True, env=env, check=True)
    match = re.search(r"Collected\s*:\s*(\d+)", out.stderr)
    if match is None:
        raise RuntimeError(f"no instruction count in valgrind's output:\n{out.stderr[-2000:]}")
    return int(match.group(1))


def instructions_per_tick(
    scenario: str = "paper-sim1",
    mode: str = "inside",
    ticks: tuple[int, int] = (20, 420),
    pythonpath: str | None = None,
) -> float:
    """Instructions per tick of ``scenario`` (``mode``: ``inside`` or ``paper``) [instructions].

    Raises:
        RuntimeError: valgrind missing or its output unreadable.
    """
    if not valgrind_available():
        raise RuntimeError("valgrind is not installed")
    _count(scenario, mode, 1, pythonpath)  # fills Numba's cache for valgrind's CPU
    low = _count(scenario, mode, ticks[0], pythonpath)
    high = _count(scenario, mode, ticks[1], pythonpath)
    return (high - low) / (ticks[1] - ticks[0])
