"""Scenarios: the shipped files and their documented values, the dict round trip, one ConfigError
naming the field for each kind of bad file, and the generator configuration a run uses."""

from __future__ import annotations

import copy
import dataclasses
import json
import re
import sys
from importlib import resources
from pathlib import Path

import pytest

from vhwalkgen import GeneratorConfig
from vhwalkgen.errors import ConfigError
from vhwalkgen.footsteps.plan import Footstep
from vhwalkgen.mpc.weights import Weights
from vhwalkgen.scenario import Scenario, load_scenario, scenario_from_dict, shipped_scenarios
from vhwalkgen.sim.loop import run_config
from vhwalkgen.sim.plant import Impulse
from vhwalkgen.terrain.flat import FlatTerrain
from vhwalkgen.terrain.sinusoid import SineTerrain

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

SHIPPED = ["flat", "paper-sim1", "paper-sim2"]


def shipped_text(name: str) -> str:
    return resources.files("vhwalkgen.scenarios").joinpath(f"{name}.toml").read_text()


def test_shipped_names() -> None:
    names = shipped_scenarios()
    assert set(SHIPPED) <= set(names)
    assert names == sorted(names)


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_scenarios_have_the_documented_values(name: str) -> None:
    sc = load_scenario(name)
    g = sc.generator
    assert sc.name == name
    assert sc.duration == 15.0 and sc.tick == 0.005 and sc.com_height == 0.8
    assert sc.paper_faithful is False
    assert sc.ticks == 3000
    # Table I weights: R, alpha, beta, gamma = 1e-6, 5, 1e3, 1e2 on every axis
    assert g.weights == Weights(jerk=1e-6, velocity=5.0, com=1000.0, foot=100.0)
    assert g.weights.axis(2) == (1e-6, 5.0, 1000.0, 100.0)
    # horizon: N = 16 steps of 0.1 s, M = 5 phases; 2 SQP iterations
    assert (g.steps, g.dt, g.phases) == (16, 0.1, 5)
    assert g.sqp.max_iterations == 2
    assert g.backend == "daqp"
    assert g.gravity == 9.81
    bound = 0.04 if name == "paper-sim2" else 0.1
    assert g.bounds.zmp_x == (-bound, bound) and g.bounds.zmp_y == (-bound, bound)
    assert g.bounds.foot_distance_x == (-0.6, 0.6) and g.bounds.foot_distance_y == (0.1, 0.4)
    assert g.bounds.min_zdd_plus_g == pytest.approx(0.1 * 9.81)
    if name == "flat":
        assert g.terrain == FlatTerrain(0.0)
    else:
        assert isinstance(g.terrain, SineTerrain)
        assert (g.terrain.amplitude, g.terrain.wavenumber, g.terrain.offset) == (0.3, 1.0, 0.0)
    # the gait of docs/method.md section 7
    w = sc.walk
    assert (w.steps, w.step_length, w.step_width) == (13, 0.25, 0.2)
    assert (w.single_support, w.double_support, w.initial_double_support) == (0.8, 0.2, 1.0)
    assert w.first_swing == "left" and w.start_x == 0.0
    assert sc.footsteps == () and sc.disturbances == ()
    plan = sc.footstep_plan()
    assert len(plan.phases) == 27 and plan.duration == pytest.approx(13.8)


@pytest.mark.parametrize("name", SHIPPED)
def test_loading_by_path_equals_loading_by_name(name: str, tmp_path: Path) -> None:
    path = tmp_path / "copy.toml"
    path.write_text(shipped_text(name))
    assert load_scenario(path) == load_scenario(name)
    assert load_scenario(str(path)) == load_scenario(name)


def custom_scenario() -> Scenario:
    """Every loadable field away from its default."""
    base = load_scenario("paper-sim2")
    sqp = dataclasses.replace(
        base.generator.sqp,
        max_iterations=3,
        line_search=False,
        step_tolerance=1e-7,
        violation_tolerance=1e-6,
        max_backtracks=4,
        extra_iterations=2,
        sample_tolerance=1e-3,
    )
    bounds = dataclasses.replace(
        base.generator.bounds, com_height=None, max_zdd_plus_g=25.0, zmp_y=(-0.03, 0.05)
    )
    return base.replace(
        name="custom",
        description="everything changed",
        duration=3.5,
        tick=0.01,
        com_height=0.75,
        paper_faithful=True,
        steps=12,
        dt=0.12,
        phases=6,
        gravity=9.8,
        weights=Weights(jerk=(1e-6, 2e-6, 3e-6), velocity=4.0, com=900.0, foot=(100.0, 90.0, 80.0)),
        bounds=bounds,
        terrain=SineTerrain(0.2, 0.5, 0.1),
        sqp=sqp,
        backend="quadprog",
        walk=dataclasses.replace(base.walk, steps=4, step_length=0.2, first_swing="right", start_x=0.3),
        footsteps=(Footstep("right", 0.5, -0.1, 0.7, 0.3), Footstep("left", 0.7, 0.1)),
        disturbances=(Impulse(1.0, (0.1, -0.05, 0.0)),),
    )


@pytest.mark.parametrize("scenario", [*SHIPPED, "custom"])
def test_to_dict_round_trip(scenario: str) -> None:
    sc = custom_scenario() if scenario == "custom" else load_scenario(scenario)
    data = sc.to_dict()
    kept = copy.deepcopy(data)
    back = scenario_from_dict(data)
    assert back == sc
    assert data == kept  # the loader does not consume its input
    assert scenario_from_dict(data) == sc  # so it can be read twice
    # through JSON as in summary.json (None for "no band" survives too)
    assert scenario_from_dict(json.loads(json.dumps(data))) == sc
    assert back.to_dict() == data


def test_custom_round_trip_keeps_every_sqp_setting() -> None:
    back = scenario_from_dict(custom_scenario().to_dict())
    s = back.generator.sqp
    assert (s.max_iterations, s.line_search, s.max_backtracks, s.extra_iterations) == (3, False, 4, 2)
    assert (s.step_tolerance, s.violation_tolerance, s.sample_tolerance) == (1e-7, 1e-6, 1e-3)
    assert back.generator.backend == "quadprog"


def test_shipped_file_is_the_to_dict_of_its_scenario() -> None:
    """Each table of the file reads back as the scenario writes it (no key silently ignored)."""
    for name in SHIPPED:
        data = tomllib.loads(shipped_text(name))
        written = load_scenario(name).to_dict()
        for table in ("horizon", "walk"):
            assert {k: written[table][k] for k in data[table]} == data[table]
        for key, value in data["bounds"].items():
            assert written["bounds"][key] == value
        for key, value in data["sqp"].items():
            assert written["sqp"][key] == value


# --------------------------------------------------------------------------------------------
# bad files: one ConfigError naming the field
# --------------------------------------------------------------------------------------------


def line(key: str, value: str):
    """Set ``key`` (the first line starting with ``key =``) to the TOML text ``value``."""

    def edit(text: str) -> str:
        pattern = re.compile(rf"^{re.escape(key)} = [^#\n]*", re.MULTILINE)
        assert pattern.search(text), key
        return pattern.sub(f"{key} = {value} ", text, count=1)

    return edit


def rename(key: str, new: str):
    def edit(text: str) -> str:
        pattern = re.compile(rf"^{re.escape(key)} = ", re.MULTILINE)
        assert pattern.search(text), key
        return pattern.sub(f"{new} = ", text, count=1)

    return edit


def append(block: str):
    return lambda text: text + "\n" + block + "\n"


def table_as_value(table: str, value: str):
    """Drop the ``[table]`` section and set ``table = value`` at the top level instead."""

    def edit(text: str) -> str:
        cut = re.sub(rf"^\[{table}\][^\n]*\n(?:[^\[\n][^\n]*\n)*", "", text, count=1, flags=re.MULTILINE)
        assert cut != text
        return f"{table} = {value}\n" + cut

    return edit


def section(table: str, edit):
    """Apply ``edit`` inside ``[table]`` only (keys such as ``steps`` and ``com_height`` repeat)."""

    def apply(text: str) -> str:
        match = re.search(rf"^\[{table}\][^\n]*\n(?:[^\[][^\n]*\n?)*", text, flags=re.MULTILINE)
        assert match, table
        return text[: match.start()] + edit(match.group(0)) + text[match.end() :]

    return apply


TWO_STEPS = '[[footsteps]]\nside = "left"\nx = 0.25\ny = 0.1\n[[footsteps]]\nside = "up"\nx = 0.5\ny = -0.1'

# (id, edit of paper-sim1.toml, field named by the error)
MUTATIONS = [
    ("unknown top-level key", lambda t: "durations = 3.0\n" + t, "durations"),
    ("unknown horizon key", section("horizon", rename("steps", "step")), "horizon.step"),
    ("unknown bounds key", section("bounds", rename("zmp_y", "zmp_z")), "bounds.zmp_z"),
    ("unknown walk key", section("walk", rename("step_width", "stride")), "walk.stride"),
    ("unknown sqp key", section("sqp", rename("max_iterations", "iterations")), "sqp.iterations"),
    ("unknown weights key", section("weights", rename("jerk", "snap")), "weights.snap"),
    ("unknown terrain key", section("terrain", rename("amplitude", "height")), "terrain.height"),
    ("duration as text", line("duration", '"15"'), "duration"),
    ("steps not whole", section("horizon", line("steps", "16.5")), "horizon.steps"),
    ("dt as text", section("horizon", line("dt", '"0.1"')), "horizon.dt"),
    ("phases zero", section("horizon", line("phases", "0")), "horizon.phases"),
    ("weight as text", section("weights", line("com", '"1000"')), "weights.com"),
    ("bound as text", section("bounds", line("zmp_x", '"0.1"')), "bounds.zmp_x"),
    ("paper_faithful as text", line("paper_faithful", '"false"'), "paper_faithful"),
    ("line_search as text", section("sqp", line("line_search", '"false"')), "sqp.line_search"),
    ("iterations as text", section("sqp", line("max_iterations", '"2"')), "sqp.max_iterations"),
    ("walk steps as text", section("walk", line("steps", '"13"')), "walk.steps"),
    ("table as a number", table_as_value("horizon", "3"), "horizon"),
    ("negative duration", line("duration", "-1.0"), "duration"),
    ("zero duration", line("duration", "0.0"), "duration"),
    ("negative single support", section("walk", line("single_support", "-0.8")), "walk.single_support"),
    ("zero double support", section("walk", line("double_support", "0.0")), "walk.double_support"),
    ("tick > dt", line("tick", "0.2"), "tick"),
    ("negative tick", line("tick", "-0.005"), "tick"),
    ("zmp min > max", section("bounds", line("zmp_x", "[0.1, -0.1]")), "bounds.zmp_x"),
    (
        "foot distance min > max",
        section("bounds", line("foot_distance_y", "[0.4, 0.1]")),
        "bounds.foot_distance_y",
    ),
    ("com height band min > max", section("bounds", line("com_height", "[1.0, 0.6]")), "bounds.com_height"),
    ("zmp box not around the centre", section("bounds", line("zmp_y", "[0.01, 0.1]")), "bounds.zmp_y"),
    ("contact margin", section("bounds", line("min_zdd_plus_g", "-1.0")), "bounds.min_zdd_plus_g"),
    ("unknown backend", section("sqp", line("backend", '"gurobi"')), "sqp.backend"),
    ("bad terrain kind", section("terrain", line("kind", '"hills"')), "terrain.kind"),
    ("terrain amplitude as text", section("terrain", line("amplitude", '"0.3"')), "terrain.amplitude"),
    ("bad first swing", section("walk", line("first_swing", '"both"')), "walk.first_swing"),
    ("footstep side", append(TWO_STEPS), "footsteps[1].side"),
    (
        "footstep timing",
        append('[[footsteps]]\nside = "left"\nx = 0.25\ny = 0.1\nsingle_support = -0.8'),
        "footsteps[0].single_support",
    ),
    (
        "disturbance time",
        append("[[disturbance]]\ntime = -1.0\nvelocity_change = [0.1, 0.0, 0.0]"),
        "disturbance[0].time",
    ),
    (
        "disturbance shape",
        append("[[disturbance]]\ntime = 1.0\nvelocity_change = [0.1, 0.0]"),
        "disturbance[0].velocity_change",
    ),
]


@pytest.mark.parametrize(("edit", "field"), [m[1:] for m in MUTATIONS], ids=[m[0] for m in MUTATIONS])
def test_bad_scenario_file_names_the_field(tmp_path: Path, edit, field: str) -> None:
    text = shipped_text("paper-sim1")
    changed = edit(text)
    assert changed != text
    path = tmp_path / "bad.toml"
    path.write_text(changed)
    with pytest.raises(ConfigError) as caught:
        load_scenario(path)
    error = caught.value
    assert error.field == field, str(error)
    message = str(error)
    assert message.startswith(f"{field}: got ") and "expected" in message and "\n" not in message


def test_edits_of_the_file_are_seen() -> None:
    """The helpers above really edit what they claim (a valid edit loads with the new value)."""
    text = shipped_text("paper-sim1")
    data = tomllib.loads(section("horizon", line("steps", "12"))(text))
    assert data["horizon"]["steps"] == 12 and data["walk"]["steps"] == 13
    data = tomllib.loads(section("bounds", line("com_height", "[0.7, 0.9]"))(text))
    assert data["bounds"]["com_height"] == [0.7, 0.9] and data["com_height"] == 0.8


def test_line_search_is_read_as_written() -> None:
    data = tomllib.loads(shipped_text("paper-sim1"))
    assert load_scenario("paper-sim1").generator.sqp.line_search is True
    data["sqp"]["line_search"] = False
    assert scenario_from_dict(data).generator.sqp.line_search is False


def test_unreadable_scenarios(tmp_path: Path) -> None:
    with pytest.raises(ConfigError) as caught:
        load_scenario("paper-sim3")
    assert caught.value.field == "scenario" and "paper-sim1" in caught.value.allowed
    path = tmp_path / "broken.toml"
    path.write_text("duration = \n")
    with pytest.raises(ConfigError) as caught:
        load_scenario(path)
    assert caught.value.field == "scenario" and "valid TOML" in caught.value.allowed
    with pytest.raises(ConfigError) as caught:
        scenario_from_dict([1, 2])
    assert caught.value.field == "scenario"


def test_defaults_fill_an_almost_empty_file(tmp_path: Path) -> None:
    path = tmp_path / "mini.toml"
    path.write_text('name = "mini"\nduration = 2.0\n')
    sc = load_scenario(path)
    assert sc.name == "mini" and sc.duration == 2.0 and sc.tick == 0.005
    assert (sc.generator.steps, sc.generator.dt, sc.generator.phases) == (16, 0.1, 5)
    assert sc.generator.terrain == FlatTerrain(0.0)
    assert sc.generator.backend == "daqp" and sc.generator.sqp.line_search is True  # the library's default
    assert sc.generator.sqp.soft_constraints is True and sc.generator == GeneratorConfig()


# --------------------------------------------------------------------------------------------
# run_config
# --------------------------------------------------------------------------------------------


def test_run_config_paper_faithful_is_the_paper_constraint_set() -> None:
    sc = load_scenario("paper-sim1").replace(
        paper_faithful=True,
        capture_height=0.8,
        sqp=dataclasses.replace(load_scenario("paper-sim1").generator.sqp, extra_iterations=3),
    )
    sc = sc.replace(bounds=dataclasses.replace(sc.generator.bounds, max_zdd_plus_g=30.0))
    assert sc.generator.bounds.com_height == (0.6, 1.0) and sc.generator.sqp.line_search is True
    config = run_config(sc)
    assert config.bounds.com_height is None
    assert config.bounds.max_zdd_plus_g is None
    assert config.sqp.line_search is False and config.sqp.extra_iterations == 0
    assert config.zmp_sample_times == ()
    assert config.capture_height is None
    # everything else as the scenario says
    assert config.bounds.zmp == sc.generator.bounds.zmp
    assert config.bounds.min_zdd_plus_g == sc.generator.bounds.min_zdd_plus_g
    assert config.sqp.max_iterations == 2
    for name in ("steps", "dt", "phases", "gravity", "weights", "terrain", "backend", "constant_height"):
        assert getattr(config, name) == getattr(sc.generator, name)
    assert sc.generator.bounds.com_height == (0.6, 1.0)  # the scenario itself is unchanged


@pytest.mark.parametrize("tick", [0.005, 0.01])
def test_run_config_default_adds_the_next_tick_sample(tick: float) -> None:
    sc = load_scenario("paper-sim2").replace(tick=tick)
    assert sc.generator.zmp_sample_times == ()
    config = run_config(sc)
    assert config.zmp_sample_times == (tick,)
    assert dataclasses.replace(config, zmp_sample_times=()) == sc.generator
    assert config.bounds.com_height == (0.6, 1.0) and config.sqp.line_search is True
