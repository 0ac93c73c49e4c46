"""The benchmark machinery (``vhwalkgen bench``): what it measures must be the right thing.

No timing is asserted anywhere (the machine is shared); these check that the replayed, finite-
difference and peer solves solve the problems they claim to, and that the report gets written.
"""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from vhwalkgen.benchmark.closed_loop import time_closed_loop
from vhwalkgen.benchmark.convergence import compare_convergence, converged_settings
from vhwalkgen.benchmark.finite_difference import use_finite_differences
from vhwalkgen.benchmark.replay import replay
from vhwalkgen.benchmark.stats import fit_growth, summarise
from vhwalkgen.generator import WalkingGenerator
from vhwalkgen.scenario import load_scenario
from vhwalkgen.sim.loop import run_config

# The developers' tools of the checkout (compare.py, instructions.py) are imported from there.
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))


@pytest.fixture(scope="module")
def walk():
    scenario = load_scenario("paper-sim1").replace(duration=0.6)
    return scenario, time_closed_loop(scenario, record=True)


def test_recording_keeps_every_generator_call(walk):
    scenario, timing = walk
    assert len(timing.ticks) == scenario.ticks == len(timing.tick)
    assert timing.ticks[0].start is None and all(t.start is not None for t in timing.ticks[1:])
    assert np.all(timing.qp <= timing.tick)


def test_replay_reproduces_the_walk(walk):
    scenario, timing = walk
    again = replay(run_config(scenario), timing.ticks)
    assert np.array_equal(again.objective, timing.objective)
    assert np.array_equal(again.max_violation, timing.max_violation)


def test_finite_difference_jacobian_matches_the_analytic_one(walk):
    scenario, timing = walk
    tick = timing.ticks[40]
    generator = WalkingGenerator(run_config(scenario))
    cons = generator.constraints
    cons.set_tick(tick.horizon)
    chi = timing.ticks[41].start
    cons.evaluate(chi)
    cons.linearize()
    rows = np.r_[np.arange(*cons.blocks["zmp"]), np.arange(*cons.blocks["terrain"])]
    analytic, bound = cons.A[rows].copy(), cons.upper[rows].copy()
    use_finite_differences(generator)
    cons.evaluate(chi)
    cons.linearize()
    scale = max(1.0, float(np.max(np.abs(analytic))))
    assert np.max(np.abs(cons.A[rows] - analytic)) < 1e-5 * scale
    assert np.max(np.abs(cons.upper[rows] - bound)) < 1e-5 * scale
    # ... and in the factored form the QP is given (M = A R^-1), the same rows.
    assert cons.M is not None and cons.factor is not None
    np.testing.assert_allclose(cons.M[rows], cons.factor.transform_rows(cons.A[rows]), rtol=1e-12, atol=1e-12)


def test_finite_difference_solves_are_the_analytic_ones(walk):
    """The benchmark's finite-difference variant solves the same QPs: the same plans."""
    scenario, timing = walk
    config = run_config(scenario)
    analytic = replay(config, timing.ticks[:40], keep_decisions=True)
    numeric = replay(config, timing.ticks[:40], prepare=use_finite_differences, keep_decisions=True)
    assert numeric.ok.all() and analytic.ok.all()
    assert np.max(np.abs(numeric.objective - analytic.objective) / np.abs(analytic.objective)) < 1e-6
    assert numeric.decisions is not None and analytic.decisions is not None
    assert np.max(np.abs(numeric.decisions - analytic.decisions)) < 1e-2


def test_nonlinear_values_are_the_evaluated_rows(walk):
    scenario, timing = walk
    generator = WalkingGenerator(run_config(scenario))
    cons = generator.constraints
    cons.set_tick(timing.ticks[30].horizon)
    chi = timing.ticks[31].start
    cons.evaluate(chi)
    values = cons.nonlinear_values(chi)
    S = cons.moment.shape[1]
    zmp = values[: 4 * S].reshape(2, 2, S)
    low = np.array([b[0] for b in generator.config.bounds.zmp])[:, None]
    high = np.array([b[1] for b in generator.config.bounds.zmp])[:, None]
    assert np.allclose(zmp[:, 0], cons.moment - high * cons._b, atol=1e-14)
    assert np.allclose(zmp[:, 1], low * cons._b - cons.moment, atol=1e-14)
    assert np.allclose(values[4 * S :], cons._foot[2] - cons._height, atol=1e-14)
    W = cons.support_centre_map()
    M = generator.layout.phases
    for axis in range(3):
        first = generator.layout.foot_offset + axis * 2 * M
        assert np.allclose(W @ chi[first : first + 2 * M], cons.centre[axis], atol=1e-14)


def test_converged_solves_meet_the_tolerance_and_the_kkt_conditions(walk):
    scenario, timing = walk
    generator = WalkingGenerator(run_config(scenario))
    picks = [timing.ticks[i] for i in (5, 60, 110)]
    realtime = replay(run_config(scenario), timing.ticks)
    result = compare_convergence(
        generator, picks, realtime.objective[[5, 60, 110]], realtime.max_violation[[5, 60, 110]]
    )
    assert np.all(result.converged)
    assert np.all(result.primal <= 1e-6)
    assert np.all(result.stationarity <= 1e-4)
    assert np.all(result.objective_gap >= -1e-6)  # 2 iterations cannot beat the optimum (beyond tolerance)
    assert converged_settings(generator.config.sqp).step_tolerance == 1e-6


def test_ipopt_reaches_the_converged_objective(walk):
    pytest.importorskip("casadi")
    from vhwalkgen.benchmark.peers import IpoptPeer

    scenario, timing = walk
    config = run_config(scenario)
    tick = timing.ticks[70]
    ours = WalkingGenerator(config).solve(
        tick.horizon, start=tick.start, settings=converged_settings(config.sqp, 1e-9)
    )
    peer = IpoptPeer(WalkingGenerator(config), tolerance=1e-9)
    result = peer.solve(tick.horizon, tick.start)
    assert result.success
    assert result.max_violation < 1e-7
    assert abs(result.objective - ours.objective) <= 1e-6 * abs(ours.objective)


def test_statistics_and_growth():
    s = summarise([1.0, 2.0, 3.0, np.nan])
    assert (s.median, s.worst, s.size) == (2.0, 3.0, 3)
    g = fit_growth([8, 16, 32, 64], [2 * n**3 for n in (8, 16, 32, 64)])
    assert abs(g.exponent - 3.0) < 1e-9 and abs(g(10) - 2000.0) < 1e-6
    assert np.isnan(summarise([]).median)


def test_a_tiny_suite_writes_its_report(tmp_path):
    from vhwalkgen.benchmark.report import write_report
    from vhwalkgen.benchmark.suite import ROBOT, ROBOT_CASES, TIMING_CASES, BenchSettings, run_benchmarks

    settings = BenchSettings(
        duration=0.15,
        loop_rounds=2,
        backend_ticks=10,
        fd_ticks=3,
        ipopt_horizons=2,
        slsqp_horizons=0,
        convergence_horizons=3,
        preview_sizes=(8, 16),
        preview_ticks=lambda N: (3, 1),
        step_counts=(2, 3),
        step_ticks=(3, 1),
    )
    result = run_benchmarks(settings)
    # (valgrind takes minutes: its section is filled in by hand, to check how it is reported)
    result.sections["instructions"] = [
        {"scenario": "paper-sim1", "mode": "default", "instructions_per_tick": 2.4e6},
        {"scenario": "paper-sim2", "mode": "paper-faithful", "instructions_per_tick": 2.1e6},
    ]
    paths = write_report(result, tmp_path, "vhwalkgen bench (test)")
    text = paths[0].read_text()
    assert "| paper-sim1 | default | 2.40 M |" in text
    assert "| paper-sim2 | paper-faithful | 2.10 M |" in text
    csv_text = paths[1].read_text()
    assert "instructions,paper-sim1 default,instructions_per_tick,2400000.0" in csv_text
    for heading in (
        "Targets of issue 4",
        "Per control tick",
        "QP backends",
        "finite-difference",
        "other tools",
        "Converged against 2 iterations",
        "Scaling",
        "speed-ups, side by side",
    ):
        assert heading in text
    modes = [r["mode"] for r in result.sections["ticks"] if r["scenario"] == "paper-sim1"]
    point_mass = [m for m in modes if ROBOT not in m]
    assert point_mass[-3:] == [label for label, _adapt, _pushed in TIMING_CASES]  # step timing rows
    robot_rows = [r for r in result.sections["ticks"] if ROBOT in r["mode"]]
    wholebody = result.sections["wholebody"]
    if importlib.util.find_spec("pinocchio") is None:
        assert not robot_rows and wholebody[0]["scenario"].startswith("not run")
    else:  # each robot walk with and without its reach rows, and the IK's time beside it
        assert [(r["scenario"], r["mode"].split(", ")[-1]) for r in robot_rows] == [
            (name, variant)
            for name in ROBOT_CASES
            for variant in ("reach on", "reach off", "double-support box")
        ]
        assert [r["scenario"] for r in wholebody] == list(ROBOT_CASES)
        for row in wholebody:
            assert row["ticks"] == 30 and 0 < row["ik_median"] <= row["ik_p99"] <= row["ik_worst"]
        assert "The whole-body IK beside the tick" in text
    for row in result.sections["ticks"]:  # the floor is each tick's fastest round: never above
        assert row["rounds"] == 2 and row["floor_worst"] <= row["cpu_worst"] + 1e-9
        assert row["floor_median"] <= row["cpu_median"] + 1e-9
    structure = result.sections["structure"]
    assert [r["variant"].split(":")[0] for r in structure[:2]] == ["default", "feet not eliminated"]
    assert len(structure) == 5 and structure[0]["ratio_to_default"] == 1.0
    for row in structure[1:3]:  # the same plans with each speed-up off
        assert row["ok"] == row["horizons"] == 3
        assert row["decision_diff_max"] <= 1e-6
    assert all(r["call_median"] > 0 for r in structure)
    assert "commit" in result.environment and "numpy" in result.environment
    assert paths[1].read_text().startswith("section,case,metric,value")
    assert len(paths[2].read_text().splitlines()) == 1 + 5 * 30  # five walks of 0.15 s (raw ticks)


def test_instruction_count_is_the_difference_of_two_runs(monkeypatch):
    """The per-tick count from two valgrind runs, after a run that fills Numba's cache."""
    import instructions  # (benchmarks/, a developer tool of the checkout)

    calls = []

    def fake_run(cmd, capture_output, text, env, check):  # a run costs 1e9 + 3e6 per tick
        ticks = int(cmd[-1])
        calls.append((ticks, env["VHWALKGEN_NUMBA"], env["OPENBLAS_NUM_THREADS"]))
        return subprocess.CompletedProcess(cmd, 0, "", f"==1== Collected : {10**9 + 3 * 10**6 * ticks}\n")

    monkeypatch.setattr(instructions, "valgrind_available", lambda: True)
    monkeypatch.setattr(instructions.subprocess, "run", fake_run)
    count = instructions.instructions_per_tick("paper-sim1", "inside", ticks=(20, 220))
    assert count == 3e6
    assert calls == [(1, "1", "1"), (20, "1", "1"), (220, "1", "1")]


def test_before_after_comparison_runs_both_trees():
    from compare import compare_trees  # (benchmarks/)

    import vhwalkgen

    here = Path(vhwalkgen.__file__).resolve().parents[1]
    (row,) = compare_trees(here, here, cases=[("flat", "inside")], duration=0.1, rounds=1)
    assert row["final_state_difference"] == 0.0  # the same code walks the same walk
    assert row["before_tick_median"] > 0 and row["after_tick_median"] > 0 and np.isfinite(row["ratio"])
