"""Plausible ranges: values no biped walks with are refused at the loader (field, value, unit, the
value meant), ``unsafe`` lets them through, and every shipped scenario lies inside the ranges."""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import pytest

from vhwalkgen import plausible
from vhwalkgen.cli import main
from vhwalkgen.errors import ConfigError
from vhwalkgen.plausible import RANGES, ImplausibleValueError, Plausible
from vhwalkgen.scenario import Scenario, load_scenario, scenario_from_dict, shipped_scenarios, shipped_text

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


def set_line(text: str, key: str, value: str, table: str | None = None) -> str:
    """``text`` with the first ``key = ...`` line (inside ``[table]`` if given) set to ``value``."""
    start = 0 if table is None else text.index(f"[{table}]")
    pattern = re.compile(rf"^{re.escape(key)} = [^#\n]*", re.MULTILINE)
    match = pattern.search(text, start)
    assert match, key
    return text[: match.start()] + f"{key} = {value} " + text[match.end() :]


@pytest.fixture
def com_800(tmp_path: Path) -> Path:
    path = tmp_path / "com800.toml"
    path.write_text(set_line(shipped_text("flat"), "com_height", "800"))
    return path


@pytest.fixture
def step_25(tmp_path: Path) -> Path:
    path = tmp_path / "step25.toml"
    path.write_text(set_line(shipped_text("flat"), "step_length", "25", table="walk"))
    return path


@pytest.mark.parametrize("name", shipped_scenarios())
def test_every_shipped_scenario_is_plausible(name: str) -> None:
    plausible.check(tomllib.loads(shipped_text(name)))  # the file as written
    scenario = load_scenario(name)  # the checked loader accepts it
    plausible.check(scenario.to_dict())  # and the scenario as run


def test_the_defaults_and_the_sizes_of_real_bipeds_are_plausible() -> None:
    plausible.check(Scenario().to_dict())
    child = {"com_height": 0.25, "walk": {"step_length": 0.05, "step_width": 0.06, "single_support": 0.3}}
    adult = {"com_height": 1.2, "walk": {"step_length": 0.8, "step_width": 0.35, "single_support": 1.5}}
    backwards = {"walk": {"step_length": -0.3}, "gravity": 1.62}  # and on the Moon
    for data in (child, adult, backwards):
        scenario_from_dict(data)


def assert_refused(code: int, out: str, err: str, *needles: str) -> str:
    assert code == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])
    return lines[0]


def test_com_height_in_millimetres_is_refused(
    com_800: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    code = main(["simulate", str(com_800), "--out", str(out), "--quiet"])
    captured = capsys.readouterr()
    line = assert_refused(code, captured.out, captured.err)
    assert line == (
        "error: com_height: got 800; expected metres (0.2-3), a humanoid's COM height above its feet: "
        "did you mean 0.8 (mm typed as m)? (--unsafe, or unsafe=True in Python, runs it anyway)"
    )
    assert not out.exists()


def test_step_length_in_millimetres_or_centimetres_is_refused(
    step_25: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    code = main(["simulate", str(step_25), "--out", str(out), "--quiet"])
    captured = capsys.readouterr()
    assert_refused(
        code,
        captured.out,
        captured.err,
        "error: walk.step_length: got 25; expected metres (-1 to 1.5)",
        "did you mean 0.025 (mm typed as m) or 0.25 (cm typed as m)?",
    )
    assert not out.exists()


@pytest.mark.parametrize(
    ("fixture", "field", "value"), [("com_800", "com_height", 800), ("step_25", "walk", 25)]
)
def test_unsafe_runs_them_anyway(
    fixture: str, field: str, value: int, tmp_path: Path, request: pytest.FixtureRequest
) -> None:
    path = request.getfixturevalue(fixture)
    out = tmp_path / "run"
    args = ["simulate", str(path), "--out", str(out), "--quiet", "--no-plot", "--duration", "0.05"]
    code = main([*args, "--unsafe"])
    summary = json.loads((out / "summary.json").read_text())
    ran = summary["scenario"][field]
    assert (ran if field == "com_height" else ran["step_length"]) == value
    assert summary["ticks"] == 10
    assert code == (1 if summary["outcome"] == "fell" else 0)  # run as asked, and judged


def test_python_loaders_take_unsafe(com_800: Path) -> None:
    with pytest.raises(ImplausibleValueError) as caught:
        load_scenario(com_800)
    error = caught.value
    assert isinstance(error, ConfigError)
    assert (error.field, error.value, error.suggestions) == ("com_height", 800, [(0.8, "mm typed as m")])
    assert error.range is RANGES["com_height"]
    assert load_scenario(com_800, unsafe=True).com_height == 800
    data = tomllib.loads(com_800.read_text())
    with pytest.raises(ImplausibleValueError):
        scenario_from_dict(data)
    assert scenario_from_dict(data, unsafe=True).com_height == 800


CASES = [
    # (edit of the flat scenario's data, field, start of the message, the value meant or None)
    (
        ("horizon", "dt", 100),
        "horizon.dt",
        "horizon.dt: got 100; expected seconds (0.005-1)",
        "0.1 (ms typed as s)",
    ),
    (
        ("walk", "single_support", 800),
        "walk.single_support",
        "got 800; expected seconds",
        "0.8 (ms typed as s)",
    ),
    (
        ("walk", "step_width", 200),
        "walk.step_width",
        "got 200; expected metres (0.03-1)",
        "0.2 (mm typed as m)",
    ),
    (("bounds", "zmp_x", [-100, 100]), "bounds.zmp_x", "got [-100, 100]; expected metres", "[-0.1, 0.1] (mm"),
    (("weights", "com", 1e8), "weights.com", "got 100000000.0; expected (a goal weight) (0-1e+06)", None),
    (
        ("terrain", "height", 800),
        "terrain.height",
        "got 800; expected metres (-10 to 10)",
        "0.8 (mm typed as m)",
    ),
    (("", "duration", 15000), "duration", "got 15000; expected seconds (0.001-3600)", "15.0 (ms typed as s)"),
    (("horizon", "steps", 1600), "horizon.steps", "got 1600; expected preview steps (1-200)", None),
]


@pytest.mark.parametrize(("edit", "field", "message", "meant"), CASES, ids=[c[1] for c in CASES])
def test_each_kind_of_value_is_ranged(edit: tuple, field: str, message: str, meant: str | None) -> None:
    data = tomllib.loads(shipped_text("flat"))
    table, key, value = edit
    (data if table == "" else data[table])[key] = value
    with pytest.raises(ImplausibleValueError) as caught:
        scenario_from_dict(data)
    text = str(caught.value)
    assert caught.value.field == field
    assert text.startswith(field + ": ") and message in text
    if meant is None:
        assert "did you mean" not in text
    else:
        assert f"did you mean {meant}" in text
    scenario_from_dict(data, unsafe=True)  # the hard checks accept it


def test_terrain_pushes_and_velocity_commands_are_ranged() -> None:
    def refused(data: dict) -> ImplausibleValueError:
        with pytest.raises(ImplausibleValueError) as caught:
            scenario_from_dict(data)
        return caught.value

    error = refused({"terrain": {"kind": "slope", "grade": 10}})
    assert error.field == "terrain.grade" and "did you mean 0.1 (percent typed as a fraction)" in str(error)
    error = refused({"terrain": {"kind": "sine", "amplitude": 300}})
    assert error.field == "terrain.amplitude" and error.suggestions == [(0.3, "mm typed as m")]
    push = {"time": 1.0, "impulse": [15.0, 0.0, 0.0], "mass": 58000}
    error = refused({"disturbance": [{"time": 1.0, "velocity_change": [0.1, 0, 0]}, push]})
    assert error.field == "disturbance[1].mass" and error.suggestions == [(58.0, "g typed as kg")]
    error = refused({"velocity": {"segments": [[0.0, 0.0, 0.0, 0.0], [1.0, 300, 0.0, 0.0]]}})
    assert error.field == "velocity.segments[1][1]"
    assert "expected m/s (-2 to 3)" in str(error) and (0.3, "mm/s typed as m/s") in error.suggestions
    steps = [
        {"side": "left", "x": 0.25, "y": 0.1},
        {"side": "right", "x": 0.5, "y": -0.1, "single_support": 700},
    ]
    error = refused({"footsteps": steps})
    assert error.field == "footsteps[1].single_support" and error.suggestions == [(0.7, "ms typed as s")]


def test_range_text_and_membership() -> None:
    r = Plausible(0.2, 3.0, "metres", "x")
    assert (r.span, Plausible(-1.0, 1.5, "m", "x").span) == ("0.2-3", "-1 to 1.5")
    assert r.contains(0.2) and r.contains(3.0) and not r.contains(3.0001) and not r.contains(0.1999)
    plausible.check_value("x", "text", r)  # not a number: left to the hard checks
    plausible.check_value("x", [0.5, 2.5], r)
    with pytest.raises(ImplausibleValueError):
        plausible.check_value("x", [0.5, 3.5], r)


def test_every_range_key_is_a_scenario_key() -> None:
    """No range for a key the loader does not know (it would never be checked)."""
    from vhwalkgen.scenario import accepted_keys

    keys = accepted_keys()
    for key in RANGES:
        name = re.sub(r"(\[\d*\])+$", "", key)
        table, _, leaf = name.rpartition(".")
        if table == "terrain":
            assert any(leaf in keys[t] for t in keys if t.startswith("terrain.")), key
        else:
            assert leaf in keys[table], key
        r = RANGES[key]
        assert r.low < r.high and r.unit and r.hint
        for factor, slip in r.slips:
            assert factor > 1 and " typed as " in slip


def test_timing_keys_are_ranged() -> None:
    """The ``[timing]`` table's durations, dead band and weights have ranges like the gait's."""
    error = None
    for key, value, meant in (
        ("min_single_support", 400, 0.4),
        ("max_single_support", 1000, 1.0),
        ("min_double_support", 100, 0.1),
        ("freeze", 100, 0.1),
        ("threshold", 10, 0.01),
    ):
        table = {"adapt": True, key: value}
        if key == "min_single_support":  # the hard check wants max >= min: both slipped
            table["max_single_support"] = 1000
        with pytest.raises(ImplausibleValueError) as caught:
            scenario_from_dict({"timing": table})
        error = caught.value
        assert error.field == f"timing.{key}" and error.value == value
        assert error.range is RANGES[f"timing.{key}"]
        assert error.suggestions == [(meant, "ms typed as s")]
    with pytest.raises(ImplausibleValueError) as caught:
        scenario_from_dict({"timing": {"deadband": 30}})
    assert caught.value.field == "timing.deadband" and (0.03, "mm typed as m") in caught.value.suggestions
    with pytest.raises(ImplausibleValueError) as caught:
        scenario_from_dict({"timing": {"offset_weight": 1e7}})
    assert caught.value.field == "timing.offset_weight" and not caught.value.suggestions
    assert scenario_from_dict({"timing": {"deadband": 30}}, unsafe=True).timing.deadband == 30
    # the defaults and a plausible table pass
    assert scenario_from_dict({"timing": {"adapt": True, "min_single_support": 0.3}}).timing.adapt
