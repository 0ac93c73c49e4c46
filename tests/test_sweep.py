"""Sweeps (vhwalkgen.sweep, `vhwalkgen sweep`): the cells of a grid, the same on a local Ray as
serially, resumed where they stopped; and the engine behind `vhwalkgen push-map`."""

from __future__ import annotations

import csv

import pytest

from vhwalkgen.cli import main
from vhwalkgen.errors import ConfigError
from vhwalkgen.parallel import run_tasks
from vhwalkgen.sweep import TIMING_COLUMNS, run_sweep, spec_from_dict

#: four 1.2 s walks (the first step lifts off at 1.0 s), one of them pushed
SPEC = {
    "scenario": "paper-sim1",
    "duration": 1.2,
    "grid": {"weights.jerk": [1e-6, 1e-5], "terrain.amplitude": [0.0, 0.3]},
}


def _rows(path):
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))


def _deterministic(rows):
    return [{k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in rows]


def _square(x):
    return x * x


def test_spec_cells_grid_and_random_samples():
    spec = spec_from_dict(
        {
            "scenario": "flat",
            "grid": {"horizon.steps": [12, 16]},
            "random": {"samples": 3, "seed": 1, "ranges": {"weights.com": [100.0, 1000.0]}},
        }
    )
    assert len(spec.cells) == 6 and spec.keys == ("horizon.steps", "weights.com")
    again = spec_from_dict(
        {
            "scenario": "flat",
            "grid": {"horizon.steps": [12, 16]},
            "random": {"samples": 3, "seed": 1, "ranges": {"weights.com": [100.0, 1000.0]}},
        }
    )
    assert again.cells == spec.cells  # seeded
    assert all(100.0 <= c["weights.com"] <= 1000.0 for c in spec.cells)
    with pytest.raises(ConfigError):
        spec_from_dict({"grid": {"weights.jerk": []}})
    with pytest.raises(ConfigError):
        spec_from_dict({"grids": {}})
    with pytest.raises(ConfigError):
        spec_from_dict({"grid": {"push.size": [1.0]}})


def test_serial_engine_keeps_order_and_reports_each_result():
    seen = []
    assert run_tasks(_square, [3, 1, 2], engine="serial", on_result=lambda i, r: seen.append((i, r))) == [
        9,
        1,
        4,
    ]
    assert seen == [(0, 9), (1, 1), (2, 4)]
    with pytest.raises(ConfigError):
        run_tasks(_square, [1], engine="spark")


def test_sweep_resumes_and_runs_only_missing_cells(tmp_path):
    small = {**SPEC, "grid": {"weights.jerk": [1e-6, 1e-5]}}
    rows, ran = run_sweep(spec_from_dict(small), tmp_path, engine="serial", plot=False)
    assert ran == 2 and len(rows) == 2
    grown = {**SPEC, "grid": {"weights.jerk": [1e-6, 1e-5, 1e-4]}}
    rows, ran = run_sweep(spec_from_dict(grown), tmp_path, engine="serial", plot=False)
    assert ran == 1 and [int(r["cell"]) for r in rows] == [0, 1, 2]
    before = _rows(tmp_path / "sweep.csv")
    # an interrupted sweep: a row lost; only that cell runs again, and the result is the same
    with open(tmp_path / "sweep.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(before[0]))
        writer.writeheader()
        writer.writerows([before[0], before[2]])
    rows, ran = run_sweep(spec_from_dict(grown), tmp_path, engine="serial", plot=False)
    assert ran == 1
    assert _deterministic(_rows(tmp_path / "sweep.csv")) == _deterministic(before)
    assert all(r["outcome"] == "completed" for r in before)


def test_sweep_on_a_local_ray_equals_the_serial_run(tmp_path):
    pytest.importorskip("ray")
    spec = spec_from_dict(SPEC)
    run_sweep(spec, tmp_path / "serial", engine="serial", plot=False)
    run_sweep(spec, tmp_path / "ray", engine="ray", num_cpus=2, plot=True)
    serial, distributed = _rows(tmp_path / "serial" / "sweep.csv"), _rows(tmp_path / "ray" / "sweep.csv")
    assert len(serial) == 4
    assert _deterministic(serial) == _deterministic(distributed)
    assert (tmp_path / "ray" / "sweep.png").stat().st_size > 0


def test_sweep_command_with_a_push(tmp_path):
    spec = tmp_path / "spec.toml"
    spec.write_text(
        'scenario = "paper-sim1"\nduration = 1.2\n[grid]\n"push.time" = [1.1]\n'
        '"push.direction_deg" = [90.0]\n"push.velocity_change" = [0.05]\n'
    )
    code = main(["sweep", str(spec), "--out", str(tmp_path / "out"), "--engine", "serial", "--quiet"])
    assert code == 0
    (row,) = _rows(tmp_path / "out" / "sweep.csv")
    assert row["push.velocity_change"] == "0.05" and row["recovered"] in ("True", "False")
    assert (tmp_path / "out" / "sweep.png").is_file()
    # again: nothing to run
    assert main(["sweep", str(spec), "--out", str(tmp_path / "out"), "--engine", "serial", "--quiet"]) == 0


def test_push_map_resumes_from_an_interrupted_map(tmp_path):
    """A bisection recorded by an interrupted map is kept with --resume, not run again."""
    out = tmp_path / "push"
    out.mkdir()
    (out / ".push_map_tasks.partial.tmp").write_text("90.0,2.5,reactive,0.123,1,0.0\n90.0,2.5,frozen,0.0")
    args = ["push-map", "flat", "--directions", "90", "--push-times", "2.5", "--iterations", "1"]
    assert (
        main([*args, "--mode", "reactive", "--engine", "serial", "--quiet", "--resume", "--out", str(out)])
        == 0
    )
    (row,) = _rows(out / "push_map.csv")
    assert float(row["max_dv_reactive"]) == 0.123  # kept (a bisection step gives 0 or 0.75)
    assert float(row["impulse_reactive_Ns"]) == pytest.approx(0.123 * 39.0)
    assert not (out / ".push_map_tasks.partial.tmp").exists()
    (task,) = _rows(out / "push_map_tasks.csv")
    assert task["mode"] == "reactive" and float(task["max_dv"]) == 0.123
