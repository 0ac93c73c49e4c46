"""The fall criterion (``sim/verdict.py``): each check on synthetic logs, failing on its own; the
verdict of ``vhwalkgen simulate`` from the outside (exit status, ``summary.json``, the printed
lines) on a push it cannot survive and one it can; every shipped scenario completes in both modes.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from vhwalkgen.cli import main
from vhwalkgen.scenario import load_scenario, shipped_scenarios
from vhwalkgen.sim.log import TrajectoryLog
from vhwalkgen.sim.run import simulate
from vhwalkgen.sim.verdict import (
    CRITERIA,
    FALL_TOLERANCES,
    FallMonitor,
    Verdict,
    fall_checks,
    fall_verdict,
    outside_support,
)

G = 9.81
TICK = 0.005
FEET_LIMITS = ((-0.6, 0.6), (0.1, 0.4))


def standing(ticks: int = 200) -> TrajectoryLog:
    """At rest in double support: feet at y = +-0.1, the COM 0.8 m above their midpoint, box +-0.1."""
    log = TrajectoryLog(ticks)
    n = log.numeric
    n["t"][:] = TICK * np.arange(ticks)
    n["com_z"][:] = 0.8
    n["left_y"][:], n["right_y"][:] = 0.1, -0.1
    for axis in "xy":
        n[f"zmp_{axis}_min"][:], n[f"zmp_{axis}_max"][:] = -0.1, 0.1
    log.text["support"][:] = "double"
    log.text["status"][:] = "converged"
    log.text["solve_status"][:] = "converged"
    return log


def only_failure(log: TrajectoryLog, foot_distance=None) -> tuple[Verdict, set[str]]:
    """The verdict, and the set of checks that fail anywhere in the log."""
    checks = fall_checks(log, gravity=G, foot_distance=foot_distance)
    failing = {name for name, check in checks.items() if check.failed.any()}
    return fall_verdict(log, gravity=G, foot_distance=foot_distance), failing


def test_standing_still_completes():
    verdict, failing = only_failure(standing(), foot_distance=FEET_LIMITS)
    assert verdict == Verdict("completed") and verdict.line() == "completed" and not failing
    assert verdict.time is None and verdict.criterion == ""


def test_exhausted_fallback_fails_at_its_first_tick():
    log = standing()
    log.text["status"][40:45] = "fallback"  # 25 ms of fallback first: not long enough on its own
    log.text["status"][45:50] = "fallback_exhausted"
    verdict, failing = only_failure(log)
    assert failing == {"fallback_exhausted"}
    assert verdict.fell and verdict.criterion == "fallback_exhausted"
    assert verdict.time == pytest.approx(45 * TICK)


def test_failed_solves_fail_only_beyond_their_stretch():
    assert FALL_TOLERANCES.failed_solves_s == 0.25
    log = standing()
    log.text["status"][20:70] = "fallback"  # 50 ticks: exactly 0.25 s
    log.text["status"][100:150] = "qp_failure"
    verdict, failing = only_failure(log)
    assert verdict.outcome == "completed" and not failing
    log.text["status"][150] = "infeasible"  # 51 ticks in a row
    verdict, failing = only_failure(log)
    assert failing == {"failed_solves"}
    assert verdict.time == pytest.approx(150 * TICK)
    assert verdict.reason == "no fresh plan for 0.255 s (limit 0.25 s)"
    # A relaxed plan (soft constraints) or the iteration cap is a fresh plan.
    log.text["status"][100:151] = "relaxed"
    assert only_failure(log)[0].outcome == "completed"


def zmp_out(log: TrajectoryLog, rows: slice, beyond: float) -> None:
    """A forward COM acceleration that puts the ZMP of eq. 2 ``beyond`` [m] behind the box (x < -0.1)."""
    # x_zmp = x - h / (z'' + g) * x''  ->  x'' = (0.1 + beyond) * g / h
    log.numeric["com_ax"][rows] = (0.1 + beyond) * G / 0.8


def test_zmp_outside_the_polygon_fails_only_when_it_stays_out():
    assert (FALL_TOLERANCES.zmp_m, FALL_TOLERANCES.zmp_s) == (0.02, 0.3)
    log = standing()
    zmp_out(log, slice(10, 70), 0.03)  # 60 ticks = 0.3 s at 30 mm: a brief tip
    zmp_out(log, slice(80, 200), 0.015)  # long, but within 20 mm
    verdict, failing = only_failure(log)
    assert verdict.outcome == "completed" and not failing
    zmp_out(log, slice(10, 71), 0.03)  # 61 ticks
    verdict, failing = only_failure(log)
    assert failing == {"zmp"}
    assert verdict.time == pytest.approx(70 * TICK)
    assert "for 0.305 s" in verdict.reason and "30.0 mm now" in verdict.reason


def test_zmp_undefined_without_load_fails_at_once():
    log = standing()
    log.numeric["com_az"][33] = -G - 0.5  # z'' + g < 0: the feet would pull
    verdict, failing = only_failure(log)
    assert failing == {"zmp"} and verdict.time == pytest.approx(33 * TICK)
    assert "undefined" in verdict.reason


def test_com_height_band():
    assert FALL_TOLERANCES.com_height_m == (0.5, 1.1)
    log = standing()
    log.numeric["com_z"][50:60] = 1.09
    log.numeric["com_z"][60:70] = 0.51
    assert only_failure(log)[0].outcome == "completed"
    log.numeric["com_z"][65] = 0.49
    verdict, failing = only_failure(log)
    assert failing == {"com_height"} and verdict.time == pytest.approx(65 * TICK)
    assert verdict.reason == "COM 0.490 m above its support (band [0.5, 1.1] m)"


def test_com_height_band_scales_with_the_scenarios_nominal_height():
    from types import SimpleNamespace

    from vhwalkgen.sim.verdict import tolerances_for

    assert tolerances_for(SimpleNamespace(com_height=0.8)).com_height_m == (0.5, 1.1)
    small = tolerances_for(SimpleNamespace(com_height=0.4))  # a child-size humanoid
    assert small.com_height_m == pytest.approx((0.25, 0.55))
    log = standing()
    log.numeric["com_z"][:] = 0.4
    assert fall_verdict(log, tolerances=small).outcome == "completed"
    assert fall_verdict(log).criterion == "com_height"  # (the 0.8 m robot's band)


def test_dcm_beyond_both_feet():
    assert FALL_TOLERANCES.dcm_m == 0.25
    omega = np.sqrt(G / 0.8)
    log = standing()
    # xi_x = v / omega: 0.1 (box edge) + 0.24 -> inside the limit; the velocity alone moves no ZMP.
    log.numeric["com_vx"][40:60] = (0.1 + 0.24) * omega
    assert only_failure(log)[0].outcome == "completed"
    log.numeric["com_vy"][50] = -(0.2 + 0.26) * omega  # beyond the right foot's box by 0.26 m in y
    log.numeric["com_vx"][50] = 0.0
    verdict, failing = only_failure(log)
    assert failing == {"dcm"} and verdict.time == pytest.approx(50 * TICK)
    assert verdict.reason.startswith("divergent component of motion 0.260 m outside both feet's boxes")


def test_feet_beyond_their_distance_limits_in_double_support():
    log = standing()
    log.numeric["left_y"][120:], log.numeric["right_y"][120:] = 0.2004, -0.2004  # 0.4008 apart: within 1 mm
    assert only_failure(log, foot_distance=FEET_LIMITS)[0].outcome == "completed"
    log.numeric["left_y"][150:], log.numeric["right_y"][150:] = 0.21, -0.21  # 0.42 > 0.4 + 1 mm
    verdict, failing = only_failure(log, foot_distance=FEET_LIMITS)
    assert failing == {"feet_distance"} and verdict.time == pytest.approx(150 * TICK)
    assert only_failure(log)[0].outcome == "completed"  # not checked without the limits
    log.text["support"][150:] = "left"  # in single support the check does not apply
    log.numeric["support_y"][150:] = log.numeric["com_y"][150:] = 0.21
    assert only_failure(log, foot_distance=FEET_LIMITS)[0].outcome == "completed"


def test_earliest_failure_wins_and_since_skips_the_ticks_before():
    log = standing()
    log.numeric["com_z"][30] = 1.2  # height first
    log.text["status"][60:] = "fallback_exhausted"
    verdict = fall_verdict(log)
    assert (verdict.criterion, verdict.time) == ("com_height", pytest.approx(30 * TICK))
    verdict = fall_verdict(log, since=0.2)
    assert (verdict.criterion, verdict.time) == ("fallback_exhausted", pytest.approx(60 * TICK))
    assert fall_verdict(log, since=0.5).fell  # still exhausted
    log.text["status"][60:] = "converged"
    assert not fall_verdict(log, since=0.2).fell


def test_support_polygon_distances():
    log = standing(3)
    n = log.numeric
    # tick 0: double support, the box swept from one foot to the other: x in +-0.1, y in +-0.2.
    # tick 1: right stance at (0, -0.1), left foot in the air at (0.25, 0.1).
    log.text["support"][1] = "right"
    n["support_y"][1], n["left_x"][1] = -0.1, 0.25
    # tick 2: a box turned by 90 deg, 0.2 long and 0.1 wide: x in +-0.05, y in +-0.1 in the world.
    log.text["support"][2] = "left"
    n["support_yaw"][2] = np.pi / 2
    n["zmp_y_min"][2], n["zmp_y_max"][2] = -0.05, 0.05
    point = np.array([[0.13, 0.3, 0.08], [0.24, 0.05, 0.0]])
    distance = outside_support(log, point)
    np.testing.assert_allclose(distance, [np.hypot(0.03, 0.04), np.hypot(0.2, 0.05), 0.03], atol=1e-9)
    hull = outside_support(log, point, feet_hull=True)
    assert hull[1] == pytest.approx(0.0, abs=1e-9)  # beside the foot in the air
    assert hull[0] == pytest.approx(distance[0], abs=1e-9)


def test_monitor_stops_a_run_within_its_period_of_the_fall():
    scenario = load_scenario("flat")
    log = standing(300)
    log.text["status"][30:101] = "fallback"  # 71 ticks: too long from tick 80 on, seen across two looks
    monitor = FallMonitor(scenario, every=20)
    stops = [i for i in range(300) if monitor(i, log)]
    assert stops[0] == 99
    assert fall_verdict(log).time == pytest.approx(80 * TICK)
    quiet = FallMonitor(scenario, since=0.6)  # the same failure before `since`: never stops
    assert not any(quiet(i, log) for i in range(300))


def test_verdict_round_trips_through_a_summary():
    fell = Verdict("fell", "dcm", 3.61, "divergent component of motion ...")
    summary = {"outcome": "fell", "fall": fell.to_dict()}
    assert Verdict.of_summary(json.loads(json.dumps(summary))) == fell
    assert Verdict.of_summary({"outcome": "completed"}) == Verdict("completed")
    assert Verdict.of_summary({}) is None
    assert set(CRITERIA) >= {"fallback_exhausted", "failed_solves", "zmp", "com_height", "dcm"}


# --- from the outside: `vhwalkgen simulate` on a pushed paper-sim1 -----------------------------


def pushed_scenario(tmp_path: Path, dv_y: float) -> Path:
    """paper-sim1 as shipped, plus a sideways push at 3.5 s (during the right foot's stance)."""
    from importlib import resources

    text = resources.files("vhwalkgen.scenarios").joinpath("paper-sim1.toml").read_text()
    text += f"\n[[disturbance]]\ntime = 3.5\nvelocity_change = [0.0, {dv_y}, 0.0]\n"
    path = tmp_path / f"push-{dv_y}.toml"
    path.write_text(text)
    return path


def dcm_from_csv(log: TrajectoryLog) -> np.ndarray:
    with np.errstate(invalid="ignore"):  # the COM below its support after a fall: nan
        omega = np.sqrt(G / (log["com_z"] - log["support_z"]))
    return np.stack([log["com_x"] + log["com_vx"] / omega, log["com_y"] + log["com_vy"] / omega])


@pytest.mark.slow
def test_a_big_sideways_push_is_a_fall(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run"
    args = ["simulate", str(pushed_scenario(tmp_path, 1.5)), "--duration", "5.5", "--no-plot", "--quiet"]
    code = main([*args, "--out", str(out)])
    captured = capsys.readouterr()
    assert code == 1
    summary = json.loads((out / "summary.json").read_text())
    assert summary["outcome"] == "fell"
    fall = summary["fall"]
    assert set(fall) == {"criterion", "time", "reason"}
    # The divergent component of motion jumps by 1.5 / omega = 0.43 m: it leaves the feet at once.
    assert fall["criterion"] == "dcm" and 3.5 < fall["time"] < 3.7
    line = f"fell at {fall['time']:.3f} s (dcm): {fall['reason']}"
    assert captured.out.strip().splitlines()[-1] == f"verdict: {line}"
    assert captured.err.strip().splitlines() == [line]
    # From the files: the trajectory gives the same verdict, and it is a fall indeed.
    log = TrajectoryLog.read_csv(out / "trajectory.csv")
    again = fall_verdict(log, gravity=G, foot_distance=FEET_LIMITS)
    assert (again.criterion, again.time, again.reason) == (fall["criterion"], fall["time"], fall["reason"])
    t = log["t"]
    i = int(np.searchsorted(t, fall["time"]))
    xi = dcm_from_csv(log)
    feet_y = np.maximum(log["left_y"], log["right_y"])
    assert xi[1][i] - feet_y[i] - 0.1 > 0.2  # beyond the leftmost box's edge, sideways
    before = t < 3.5
    assert np.all(np.abs(xi[1][before]) < 0.2)  # between the feet until the push
    height = log["com_z"] - log["support_z"]
    assert height.min() < 0.5 or np.abs(log["com_y"]).max() > 1.0  # it did not walk on
    worst = summary["fall_checks"]["worst"]["dcm"]
    assert worst["worst_m"] > 0.25  # the largest defined DCM excursion (a finite number)
    defined = np.isfinite(xi).all(axis=0)
    assert worst["undefined_ticks"] == int(np.count_nonzero(~defined)) > 0  # the fallen COM: no DCM


def test_a_small_push_completes(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from vhwalkgen.viz.figures import RunMarks

    out = tmp_path / "run"
    args = ["simulate", str(pushed_scenario(tmp_path, 0.1)), "--duration", "5.5", "--quiet"]
    code = main([*args, "--out", str(out)])
    captured = capsys.readouterr()
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["outcome"] == "completed" and "fall" not in summary
    assert captured.out.strip().splitlines()[-1] == "verdict: completed"
    assert captured.err == ""
    worst = summary["fall_checks"]["worst"]
    assert worst["dcm"]["worst_m"] < 0.05 and worst["zmp"]["worst_m"] < 1e-6
    assert 0.7 < worst["com_height"]["min_m"] < worst["com_height"]["max_m"] < 0.9
    log = TrajectoryLog.read_csv(out / "trajectory.csv")
    xi = dcm_from_csv(log)
    assert np.all(np.abs(xi[1] - 0.5 * (log["left_y"] + log["right_y"])) < 0.2)
    # The figures were drawn with the push and the verdict.
    for name in ("fig2_feet.png", "fig3_tracking.png", "top_view.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    marks = RunMarks.of_summary(summary)
    assert marks.verdict == "completed" and marks.fall_time is None
    assert [(p.start, p.direction, p.label) for p in marks.pushes] == [
        (3.5, (0.0, 1.0), "push 0.1 m/s at 3.50 s")
    ]


# --- every shipped scenario, both modes ----------------------------------------------------------

#: Full runs of shipped scenarios that other tests already make, and assert "completed" on:
#: test_closed_loop (paper-sim1, paper-sim2 in both modes; flat), test_terrain_walks (stairs,
#: heightmap), test_turning (turn-in-place, joystick), test_velocity_command (start-stop).
ASSERTED_ELSEWHERE = {
    ("paper-sim1", False),
    ("paper-sim1", True),
    ("paper-sim2", False),
    ("paper-sim2", True),
    ("flat", False),
    ("stairs", False),
    ("heightmap", False),
    ("turn-in-place", False),
    ("joystick", False),
    ("start-stop", False),
}
REST = [
    (name, faithful)
    for name in shipped_scenarios()
    for faithful in (False, True)
    if (name, faithful) not in ASSERTED_ELSEWHERE
]


@pytest.mark.slow
@pytest.mark.parametrize(("name", "faithful"), REST)
def test_every_other_shipped_scenario_completes(name: str, faithful: bool) -> None:
    result = simulate(load_scenario(name).replace(paper_faithful=faithful))
    assert result.summary["outcome"] == "completed", result.summary.get("fall")
    assert "fall" not in result.summary
