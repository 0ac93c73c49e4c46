"""``vhwalkgen solve``: exit statuses, output, errors (through ``vhwalkgen.cli.main``)."""

from __future__ import annotations

import copy
import io
import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from vhwalkgen.cli import main

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "problem.json"
SOLUTION = ROOT / "examples" / "solution.json"

SOLUTION_KEYS = {"status", "iterations", "objective", "max_violation", "jerk", "com", "zmp", "feet"}


@pytest.fixture
def example() -> dict[str, Any]:
    data: dict[str, Any] = json.loads(EXAMPLE.read_text())
    return data


def write(path: Path, data: Any) -> Path:
    path.write_text(json.dumps(data))
    return path


def check_solution(data: dict[str, Any], steps: int = 16, phases: int = 5) -> None:
    assert SOLUTION_KEYS <= set(data)
    assert len(data["jerk"]) == steps and all(len(row) == 3 for row in data["jerk"])
    for key in ("position", "velocity", "acceleration"):
        assert len(data["com"][key]) == steps and all(len(row) == 3 for row in data["com"][key])
    assert len(data["zmp"]) == steps and all(len(row) == 2 for row in data["zmp"])
    for foot in ("left", "right"):
        assert len(data["feet"][foot]) == phases and all(len(row) == 3 for row in data["feet"][foot])


def assert_matches_reference(got: dict[str, Any], want: dict[str, Any]) -> None:
    """Regression within tolerances that survive another BLAS or platform."""
    assert got["status"] == want["status"] == "converged"
    assert got["objective"] == pytest.approx(want["objective"], rel=1e-8)
    jerk = np.array(want["jerk"])
    np.testing.assert_allclose(got["jerk"], jerk, rtol=0, atol=1e-6 * np.abs(jerk).max())
    for key in ("position", "velocity", "acceleration"):
        np.testing.assert_allclose(got["com"][key], want["com"][key], rtol=0, atol=1e-7)
    np.testing.assert_allclose(got["zmp"], want["zmp"], rtol=0, atol=1e-7)
    for foot in ("left", "right"):
        np.testing.assert_allclose(got["feet"][foot], want["feet"][foot], rtol=0, atol=1e-6)


def test_solve_to_a_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "solution.json"
    assert main(["solve", str(EXAMPLE), "-o", str(out)]) == 0
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.splitlines()
    assert len(lines) == 1 and "converged" in lines[0] and str(out) in lines[0]
    data = json.loads(out.read_text())
    check_solution(data)
    assert data["status"] == "converged"
    assert [p.name for p in tmp_path.iterdir()] == ["solution.json"]


def test_solve_to_stdout_matches_the_shipped_solution(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["solve", str(EXAMPLE)]) == 0
    captured = capsys.readouterr()
    assert captured.err == ""
    data = json.loads(captured.out)
    check_solution(data)
    assert_matches_reference(data, json.loads(SOLUTION.read_text()))


def test_shipped_solution_is_a_solution_file() -> None:
    data = json.loads(SOLUTION.read_text())
    check_solution(data)
    assert data["status"] == "converged" and data["max_violation"] <= 1e-9


@pytest.mark.parametrize("k", [1, 2])
def test_iterations_cap(k: int, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["solve", str(EXAMPLE), "--iterations", str(k)]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["iterations"] <= k and len(data["stats"]) == data["iterations"]
    assert data["status"] == "iteration_limit"


def test_backend_option(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["solve", str(EXAMPLE), "--backend", "quadprog"]) == 0
    data = json.loads(capsys.readouterr().out)
    reference = json.loads(SOLUTION.read_text())
    assert data["status"] == "converged"
    assert data["objective"] == pytest.approx(reference["objective"], rel=1e-8)


def test_stdin_and_dash_output(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setattr(sys, "stdin", io.StringIO(EXAMPLE.read_text()))
    assert main(["solve", "-", "-o", "-", "--iterations", "2"]) == 0
    assert json.loads(capsys.readouterr().out)["iterations"] <= 2


def test_output_is_replaced_atomically(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "solution.json"
    out.write_text("previous content")
    assert main(["solve", str(EXAMPLE), "-o", str(out), "--iterations", "2"]) == 0
    assert json.loads(out.read_text())["iterations"] <= 2
    assert sorted(p.name for p in tmp_path.iterdir()) == ["solution.json"]


BAD_FILES = [
    (("phases", 2, "support"), "lft", "phases[2].support"),
    (("horizon", "dt"), 0.0, "horizon.dt"),
    (("com_initial", "z"), [0.8, 0.0], "com_initial.z"),
    (("com_reference", 15), None, "com_reference"),  # None: delete
    (("zmp_bounds", "x"), [0.1, -0.1], "zmp_bounds.x"),
    (("gravity",), float("nan"), "gravity"),
    (("terrain", "kind"), "hills", "terrain.kind"),
]


@pytest.mark.parametrize(("path", "value", "field"), BAD_FILES, ids=[b[2] for b in BAD_FILES])
def test_bad_file_exits_2_with_one_line(
    tmp_path: Path,
    example: dict[str, Any],
    capsys: pytest.CaptureFixture[str],
    path: Any,
    value: Any,
    field: str,
) -> None:
    bad = copy.deepcopy(example)
    node = bad
    for key in path[:-1]:
        node = node[key]
    if value is None:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    problem = write(tmp_path / "bad.json", bad)
    out = tmp_path / "solution.json"
    out.write_text("untouched")
    assert main(["solve", str(problem), "-o", str(out)]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith(f"error: {field}: got ")
    assert "Traceback" not in captured.err
    assert out.read_text() == "untouched"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.json", "solution.json"]


def test_missing_file_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["solve", str(tmp_path / "absent.json")]) == 2
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1 and "absent.json" in lines[0] and "No such file" in lines[0]
    assert captured.out == ""


def test_invalid_json_exits_2_naming_file_and_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    problem = tmp_path / "broken.json"
    problem.write_text(EXAMPLE.read_text().replace('"gravity": 9.81,', '"gravity": 9.81'))
    assert main(["solve", str(problem)]) == 2
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {problem} line 7: ")


def test_non_object_json_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    problem = write(tmp_path / "list.json", [1, 2])
    assert main(["solve", str(problem)]) == 2
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1 and "JSON object" in lines[0]


def test_infeasible_horizon_exits_1_with_the_status(
    tmp_path: Path, example: dict[str, Any], capsys: pytest.CaptureFixture[str]
) -> None:
    example["foot_distance"]["y"] = [0.3, 0.4]  # the committed feet are 0.2 m apart
    problem = write(tmp_path / "infeasible.json", example)
    out = tmp_path / "solution.json"
    assert main(["solve", str(problem), "-o", str(out)]) == 1
    data = json.loads(out.read_text())
    assert data["status"] == "infeasible"
    check_solution(data)
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 2 and err[1].startswith("error: ") and "infeasible" in err[1]
    # to stdout: the solution is still printed, the error line goes to stderr
    assert main(["solve", str(problem)]) == 1
    captured = capsys.readouterr()
    assert json.loads(captured.out)["status"] == "infeasible"
    assert len(captured.err.splitlines()) == 1 and "Traceback" not in captured.err


@pytest.mark.parametrize("args", [["--iterations", "0"], ["--iterations", "two"], ["--backend", "cplex"]])
def test_bad_options_exit_2(args: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["solve", str(EXAMPLE), *args]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and "Traceback" not in captured.err


def test_unwritable_output_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["solve", str(EXAMPLE), "-o", str(tmp_path / "no" / "folder.json"), "--iterations", "1"]) == 2
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: output file: ")


def test_console_script(tmp_path: Path) -> None:
    script = Path(sys.executable).with_name("vhwalkgen")
    if not script.exists():
        pytest.skip("console script not installed next to the interpreter")
    env = dict(os.environ, PYTHONWARNINGS="ignore")
    done = subprocess.run(
        [str(script), "solve", str(EXAMPLE), "--iterations", "2"],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["iterations"] <= 2
    bad = tmp_path / "bad.json"
    bad.write_text(EXAMPLE.read_text().replace('"support": "double"', '"support": "dbl"', 1))
    done = subprocess.run(
        [str(script), "solve", str(bad)], capture_output=True, text=True, env=env, timeout=120
    )
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [
        'error: phases[1].support: got \'dbl\'; expected one of "left", "right" or "double"'
    ]


def test_missing_backend_exits_2(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    import vhwalkgen.generator
    from vhwalkgen.errors import SolverError

    def unavailable(name: str) -> None:
        raise SolverError(f"qp backend {name!r} is not installed; pip install vhwalkgen[{name}]")

    monkeypatch.setattr(vhwalkgen.generator, "make_backend", unavailable)
    assert main(["solve", str(EXAMPLE), "--backend", "proxsuite"]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.splitlines() == [
        "error: qp backend 'proxsuite' is not installed; pip install vhwalkgen[proxsuite]"
    ]
