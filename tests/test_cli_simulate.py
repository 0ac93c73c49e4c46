"""``vhwalkgen simulate`` and ``vhwalkgen plot`` through ``vhwalkgen.cli.main``; short runs only.

The run folder is checked from its files (CSV parsed with the csv module, eq. 2 recomputed here),
and once by the independent checker ../shared/tools/check_trajectory.py (beside the checkout).
"""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from vhwalkgen.cli import main

G = 9.81
CHECKER = Path(__file__).resolve().parents[2] / "shared" / "tools" / "check_trajectory.py"
PNG = b"\x89PNG\r\n\x1a\n"
FIGURES = ("fig2_feet.png", "fig3_tracking.png", "top_view.png")

#: the columns issue 3 asks for, at least
ISSUE_COLUMNS = (
    "t com_x com_y com_z com_vx com_vy com_vz com_ax com_ay com_az zmp_x zmp_y support support_x support_y "
    "support_z left_x left_y left_z right_x right_y right_z status iterations build_ms solve_ms"
).split()


def read_csv(path: Path) -> tuple[list[str], dict[str, np.ndarray]]:
    with open(path, newline="") as handle:
        reader = csv.reader(handle)
        header = next(reader)
        rows = list(reader)
    columns: dict[str, np.ndarray] = {}
    for k, name in enumerate(header):
        values = [r[k] for r in rows]
        try:
            columns[name] = np.array([float(x) for x in values])
        except ValueError:
            columns[name] = np.array(values)
    return header, columns


def run_cli(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(args)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def is_png(path: Path) -> bool:
    return path.is_file() and path.stat().st_size > 1000 and path.read_bytes()[:8] == PNG


@pytest.fixture(scope="module")
def flat_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("flat") / "run"
    assert main(["simulate", "flat", "--duration", "2", "--out", str(out), "--quiet"]) == 0
    return out


@pytest.fixture(scope="module")
def sim1_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("sim1") / "run"
    assert main(["simulate", "paper-sim1", "--duration", "4", "--out", str(out), "--quiet", "--no-plot"]) == 0
    return out


def test_simulate_writes_the_trajectory(flat_run: Path) -> None:
    header, d = read_csv(flat_run / "trajectory.csv")
    missing = [c for c in ISSUE_COLUMNS if c not in header]
    assert not missing
    assert len(header) == len(set(header))
    ticks = 400  # 2 s of 5 ms ticks
    assert d["t"].size == ticks
    np.testing.assert_allclose(d["t"], 0.005 * np.arange(ticks), atol=1e-12, rtol=0)
    assert set(d["support"]) <= {"left", "right", "double"}
    assert {"double", "right"} <= set(d["support"])  # 1 s standing, then the right foot supports
    assert np.all(d["support"][d["t"] < 1.0 - 1e-9] == "double")
    assert np.all(d["support"][(d["t"] > 1.0 + 1e-9) & (d["t"] < 1.8 - 1e-9)] == "right")
    assert set(d["status"]) <= {"converged", "iteration_limit", "qp_failure", "infeasible", "fallback"}
    assert np.all((d["iterations"] >= 1) & (d["iterations"] <= 2 + 10))
    assert np.all(d["build_ms"] > 0) and np.all(d["solve_ms"] > 0)
    # eq. 2 from the logged state gives the logged ZMP
    lever = (d["com_z"] - d["support_z"]) / (d["com_az"] + G)
    for axis in "xy":
        np.testing.assert_allclose(
            d[f"zmp_{axis}"], d[f"com_{axis}"] - lever * d[f"com_a{axis}"], atol=1e-12, rtol=0
        )
    # the walk starts at rest, standing 0.8 m over the midpoint of the feet on the flat floor
    np.testing.assert_allclose([d["com_x"][0], d["com_y"][0], d["com_z"][0]], [0.0, 0.0, 0.8], atol=1e-15)
    np.testing.assert_array_equal(d["left_z"][d["support"] != "right"], 0.0)
    # and it moved: the first step is under way at 2 s (the left foot landed at 1.8 s)
    assert d["left_x"][-1] > 0.2 and d["com_x"][-1] > 0.05


def test_simulate_writes_the_summary(flat_run: Path) -> None:
    s = json.loads((flat_run / "summary.json").read_text())
    for key in ("scenario", "versions", "timing", "zmp_excursion", "status_counts"):
        assert key in s
    assert s["scenario"]["name"] == "flat" and s["scenario"]["duration"] == 2.0
    assert s["scenario"]["terrain"] == {"kind": "flat", "height": 0.0}
    assert s["scenario"]["paper_faithful"] is False
    assert s["outcome"] == "completed" and "fall" not in s  # the verdict (tests/test_verdict.py)
    assert {"vhwalkgen", "python", "numpy", "scipy", "daqp"} <= set(s["versions"])
    for part in ("tick", "build", "solve", "qp"):
        t = s["timing"][part]
        assert 0 < t["min_ms"] <= t["median_ms"] <= t["max_ms"] and t["min_ms"] <= t["mean_ms"] <= t["max_ms"]
    _, d = read_csv(flat_run / "trajectory.csv")
    total = d["build_ms"] + d["solve_ms"]
    assert s["timing"]["tick"]["mean_ms"] == pytest.approx(total.mean(), rel=1e-9)
    assert s["timing"]["tick"]["max_ms"] == pytest.approx(total.max(), rel=1e-9)
    # status counts are the CSV's
    assert sum(s["status_counts"].values()) == d["t"].size
    values, counts = np.unique(d["status"], return_counts=True)
    assert s["status_counts"] == {str(v): int(c) for v, c in zip(values, counts, strict=True)}
    # the excursion statistics are the CSV's, recomputed from the box columns
    ex = np.zeros(d["t"].size)
    for axis in "xy":
        off = d[f"zmp_{axis}"] - d[f"support_{axis}"]
        ex = np.maximum(ex, np.maximum(off - d[f"zmp_{axis}_max"], d[f"zmp_{axis}_min"] - off))
    ex = np.maximum(ex, 0.0)
    exc = s["zmp_excursion"]
    assert exc["worst_m"] == pytest.approx(ex.max(), abs=1e-12)
    assert exc["worst_m"] <= 1e-3 and exc["ticks_out"] == int(np.sum(ex > 1e-3)) == 0
    assert exc["time_out_s"] == exc["longest_out_s"] == 0.0


def test_simulate_draws_the_figures(flat_run: Path) -> None:
    for name in FIGURES:
        assert is_png(flat_run / name), name


def test_no_plot_writes_no_figure(sim1_run: Path) -> None:
    assert (sim1_run / "trajectory.csv").is_file() and (sim1_run / "summary.json").is_file()
    assert not any(p.suffix == ".png" for p in sim1_run.iterdir())
    assert not any(p.name.endswith(".tmp") for p in sim1_run.iterdir())  # no half-written leftovers


def test_plot_redraws_a_run_folder(
    tmp_path: Path, sim1_run: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder = tmp_path / "copy"
    folder.mkdir()
    for name in ("trajectory.csv", "summary.json"):
        (folder / name).write_bytes((sim1_run / name).read_bytes())
    code, out, err = run_cli(["plot", str(folder)], capsys)
    assert code == 0, err
    for name in FIGURES:
        assert is_png(folder / name)
        assert str(folder / name) in out
    assert not (folder / "fig4_bounds.png").exists()


def test_plot_compare_writes_fig4(tmp_path: Path, sim1_run: Path, capsys: pytest.CaptureFixture[str]) -> None:
    tight = tmp_path / "tight"
    code, _, err = run_cli(
        ["simulate", "paper-sim2", "--duration", "1.5", "--out", str(tight), "--quiet", "--no-plot"], capsys
    )
    assert code == 0, err
    assert not any(p.suffix == ".png" for p in tight.iterdir())
    code, out, err = run_cli(["plot", str(tight), "--compare", str(sim1_run)], capsys)
    assert code == 0, err
    assert is_png(tight / "fig4_bounds.png")
    assert str(tight / "fig4_bounds.png") in out
    for name in FIGURES:
        assert is_png(tight / name)
    assert not any(p.suffix == ".png" for p in sim1_run.iterdir())  # the compared folder is only read


def assert_one_line_error(code: int, out: str, err: str, *needles: str) -> None:
    assert code == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("error: ")
    assert "Traceback" not in err
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])


def test_bad_scenario_name_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run"
    code, stdout, err = run_cli(["simulate", "paper-sim9", "--out", str(out), "--quiet"], capsys)
    assert_one_line_error(code, stdout, err, "scenario", "paper-sim9", "paper-sim1")
    assert not out.exists()


def test_misspelt_robot_exits_2_before_the_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run"
    code, stdout, err = run_cli(["simulate", "flat", "--robot", "tlos", "--out", str(out)], capsys)
    assert_one_line_error(code, stdout, err, "robot", "tlos", "talos", "g1", "TOML")
    assert "tick/s" not in err  # refused before the progress bar
    assert not out.exists()


@pytest.mark.parametrize(
    ("text", "needles"),
    [
        ('duration = "long"\n', ("duration: got 'long'",)),
        ("[bounds]\nzmp_x = [0.1, -0.1]\n", ("bounds.zmp_x", "min <= max")),
        ('[sqp]\nbackend = "cplex"\n', ("sqp.backend", "cplex")),
        ('[terrain]\nkind = "moon"\n', ("terrain.kind",)),
        ("duration = \n", ("scenario", "valid TOML")),
        ("tick = 0.5\n", ("tick", "horizon.dt")),
        ('robot = "talos2"\n', ("robot: got 'talos2'", "talos")),
    ],
    ids=["wrong type", "min > max", "backend", "terrain", "syntax", "tick > dt", "robot"],
)
def test_bad_scenario_file_exits_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, needles: tuple[str, ...]
) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    out = tmp_path / "run"
    code, stdout, err = run_cli(["simulate", str(path), "--out", str(out), "--quiet"], capsys)
    assert_one_line_error(code, stdout, err, *needles)
    assert not out.exists()


def test_plot_of_a_folder_without_a_run_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, stdout, err = run_cli(["plot", str(tmp_path)], capsys)
    assert_one_line_error(code, stdout, err, "trajectory.csv")


def test_independent_checker_accepts_a_default_mode_run(sim1_run: Path) -> None:
    """../shared/tools/check_trajectory.py: eq. 2, the ZMP within 1 mm of the +-0.1 m box, the
    support centre between the feet, feet on the sine floor and still while in contact, COM height."""
    if not CHECKER.is_file():
        pytest.skip(f"{CHECKER} not present")
    s = json.loads((sim1_run / "summary.json").read_text())
    assert s["scenario"]["name"] == "paper-sim1" and s["scenario"]["paper_faithful"] is False
    assert s["ticks"] == 800
    result = subprocess.run(
        [
            sys.executable,
            str(CHECKER),
            str(sim1_run / "trajectory.csv"),
            "--bound",
            "0.1",
            "--terrain",
            "sine:0.3:1.0",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert "all checks hold" in result.stdout
    assert "FAIL" not in result.stdout


def test_independent_checker_accepts_a_turning_run(tmp_path: Path) -> None:
    """The same independent checks on a walk whose feet and ZMP boxes turn (its box check is the
    axis-aligned one, which holds here because the ZMP stays within +-0.1 m of the centre in both
    frames; tests/test_turning.py checks the turned box itself)."""
    if not CHECKER.is_file():
        pytest.skip(f"{CHECKER} not present")
    from vhwalkgen.scenario import load_scenario
    from vhwalkgen.sim.run import simulate

    log = simulate(load_scenario("turn-in-place").replace(duration=8.0)).log
    assert np.max(np.abs(log["support_yaw"])) > 1.0  # it did turn
    path = tmp_path / "trajectory.csv"
    log.write_csv(path)
    result = subprocess.run(
        [sys.executable, str(CHECKER), str(path), "--bound", "0.1", "--terrain", "flat:0.0"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert "all checks hold" in result.stdout


def test_push_map_command_writes_the_map(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """One cell, two bisection steps: the CSV has the documented columns and the polar plot is drawn."""
    out = tmp_path / "push"
    args = ["push-map", "flat", "--directions", "90", "--push-times", "2.5", "--iterations", "2"]
    code, stdout, _ = run_cli([*args, "--engine", "serial", "--quiet", "--out", str(out)], capsys)
    assert code == 0
    with open(out / "push_map.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == 1
    row = rows[0]
    modes = ("reactive", "adaptive", "frozen")
    assert list(row) == [
        "direction_deg",
        "push_time_s",
        *(f"max_dv_{m}" for m in modes),
        *(f"impulse_{m}_Ns" for m in modes),
        "lip_limit",
        "lip_limit_adapted",
    ]
    assert float(row["direction_deg"]) == 90.0 and float(row["push_time_s"]) == 2.5
    assert 0.0 < float(row["lip_limit"]) < 1.5
    assert float(row["max_dv_reactive"]) >= float(row["max_dv_frozen"])
    assert is_png(out / "push_map.png")
    assert "pendulum limit" in stdout
