"""Compiling is never a tick: a first run on a fresh machine compiles before its loop and says so once."""

from __future__ import annotations

import csv
import os
import subprocess
import sys

import pytest

from vhwalkgen._compiled import COMPILING_MESSAGE


def _simulate(out, cache, quiet=True):
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    command = [sys.executable, "-m", "vhwalkgen.cli", "simulate", "paper-sim1", "--duration", "1"]
    command += ["--no-plot", "--out", str(out)] + (["--quiet"] if quiet else [])
    return subprocess.run(command, env=env, capture_output=True, text=True, timeout=300, check=True)


def _tick_ms(folder):
    with open(folder / "trajectory.csv") as f:
        return [float(r["build_ms"]) + float(r["solve_ms"]) for r in csv.DictReader(f)]


@pytest.mark.slow
def test_an_empty_kernel_cache_compiles_before_the_first_tick(tmp_path):
    cache = tmp_path / "numba-cache"
    first = _simulate(tmp_path / "first", cache, quiet=False)
    assert first.stderr.count(COMPILING_MESSAGE) == 1
    # said before the progress bar starts, on a line of its own (not inside the bar's line)
    assert COMPILING_MESSAGE in [line.strip() for line in first.stderr.splitlines()], first.stderr
    ticks = _tick_ms(tmp_path / "first")
    assert len(ticks) == 200
    # Compiling took seconds; host noise alone reaches tens of ms here, a compilation never less than ~1 s.
    assert max(ticks) < 200.0
    assert any(cache.rglob("*.nbi"))  # the kernels were cached in the folder given
    again = _simulate(tmp_path / "again", cache)
    assert COMPILING_MESSAGE not in again.stderr  # loaded from the cache: nothing to say
    # (looser: this run only checks the silence; a compilation would still show as seconds)
    assert max(_tick_ms(tmp_path / "again")) < 1000.0
