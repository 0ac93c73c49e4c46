"""The single-horizon problem file: reading, validation, round trip, the shipped example."""

from __future__ import annotations

import copy
import dataclasses
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from vhwalkgen import (
    ConfigError,
    FlatTerrain,
    SineTerrain,
    SolveStatus,
    SQPSettings,
    Support,
    WalkingGenerator,
)
from vhwalkgen.io import (
    example_problem_dict,
    example_problem_path,
    load_example_problem,
    parse_json,
    problem_from_dict,
    problem_to_dict,
    read_problem,
    solution_to_dict,
    write_json_atomic,
)
from vhwalkgen.mpc.families.reach import LegReach

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "problem.json"
SOLUTION = ROOT / "examples" / "solution.json"
DELETE = object()


@pytest.fixture
def example() -> dict[str, Any]:
    data: dict[str, Any] = json.loads(EXAMPLE.read_text())
    return data


def mutate(data: dict[str, Any], path: tuple[Any, ...], value: Any) -> dict[str, Any]:
    out = copy.deepcopy(data)
    node = out
    for key in path[:-1]:
        node = node[key]
    if value is DELETE:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return out


# --------------------------------------------------------------------------------------------
# the shipped example


def test_packaged_example_is_the_examples_file() -> None:
    assert json.loads(example_problem_path().read_text()) == json.loads(EXAMPLE.read_text())
    assert example_problem_dict() == json.loads(EXAMPLE.read_text())


def test_example_is_the_papers_setting(example: dict[str, Any]) -> None:
    config, horizon = load_example_problem()
    assert (config.steps, config.dt) == (16, 0.1)
    assert config.weights.axis(0) == config.weights.axis(2) == (1e-6, 5.0, 1e3, 1e2)  # Table I
    assert config.bounds.zmp == ((-0.1, 0.1), (-0.1, 0.1))
    assert config.terrain == SineTerrain(0.3, 1.0)
    assert config.sqp == SQPSettings.converged()
    refs = horizon.foot_reference
    # feet at y = +-0.1, references on the terrain, 0.25 m steps
    assert np.all(refs[:, 0, 1] == 0.1) and np.all(refs[:, 1, 1] == -0.1)
    np.testing.assert_allclose(refs[:, :, 2], config.terrain.height(refs[:, :, 0], refs[:, :, 1]), atol=1e-15)
    landed = sorted({float(x) for x in refs[:, :, 0].ravel()})
    np.testing.assert_allclose(np.diff(landed), 0.25)
    # COM reference = support centre of the foot references, 0.8 m above it
    w = np.array([s.centre_weights for s in horizon.support])[horizon.preview_phase]
    centre = np.einsum("js,jsa->ja", w, refs[horizon.preview_phase])
    np.testing.assert_allclose(horizon.com_reference, centre + [0, 0, 0.8], atol=1e-15)
    # gait: 0.8 s single support (8 steps), 0.2 s double (2 steps); the first phase is under way
    counts = np.bincount(horizon.preview_phase, minlength=horizon.phases)
    for k, (support, count) in enumerate(zip(horizon.support, counts, strict=True)):
        full = 2 if support is Support.DOUBLE else 8
        assert count <= full
        if 0 < k < horizon.phases - 1:
            assert count == full
    np.testing.assert_array_equal(horizon.feet_committed, refs[0, :, :2])


def test_example_converges_and_matches_the_shipped_solution() -> None:
    config, horizon = load_example_problem()
    plan = WalkingGenerator(config).solve(horizon)
    assert plan.status is SolveStatus.CONVERGED
    assert plan.max_violation <= 1e-9
    assert_matches_reference(solution_to_dict(plan), json.loads(SOLUTION.read_text()))


def assert_matches_reference(got: dict[str, Any], want: dict[str, Any]) -> None:
    """Regression within tolerances that survive another BLAS or platform."""
    assert got["status"] == want["status"] == "converged"
    assert math.isclose(got["objective"], want["objective"], rel_tol=1e-8)
    jerk = np.array(want["jerk"])
    np.testing.assert_allclose(got["jerk"], jerk, rtol=0, atol=1e-6 * np.abs(jerk).max())
    for key in ("position", "velocity", "acceleration"):
        np.testing.assert_allclose(got["com"][key], want["com"][key], rtol=0, atol=1e-7)
    np.testing.assert_allclose(got["zmp"], want["zmp"], rtol=0, atol=1e-7)
    for foot in ("left", "right"):
        np.testing.assert_allclose(got["feet"][foot], want["feet"][foot], rtol=0, atol=1e-6)


def test_solution_obeys_the_documented_meaning(example: dict[str, Any]) -> None:
    """Recompute the objective and every constraint from the solution, by the format's text."""
    config, horizon = problem_from_dict(example)
    s = solution_to_dict(WalkingGenerator(config).solve(horizon))
    N, dt, g = config.steps, config.dt, config.gravity
    u = np.array(s["jerk"])
    p, v, a = (np.array(s["com"][k]) for k in ("position", "velocity", "acceleration"))
    feet = np.stack([np.array(s["feet"]["left"]), np.array(s["feet"]["right"])], axis=1)  # (M, 2, 3)
    assert u.shape == p.shape == v.shape == a.shape == (N, 3) and feet.shape == (horizon.phases, 2, 3)
    # exact triple integrator from com_initial
    state = np.array([example["com_initial"][axis] for axis in "xyz"], dtype=float)  # rows x, y, z
    for j in range(N):
        pos, vel, acc = state[:, 0], state[:, 1], state[:, 2]
        state = np.stack(
            [
                pos + dt * vel + dt**2 / 2 * acc + dt**3 / 6 * u[j],
                vel + dt * acc + dt**2 / 2 * u[j],
                acc + dt * u[j],
            ],
            axis=1,
        )
        np.testing.assert_allclose(state, np.stack([p[j], v[j], a[j]], axis=1), atol=1e-9)
    # the objective, constant terms included
    w = example["weights"]
    ref = np.array(example["com_reference"])
    foot_ref = horizon.foot_reference
    objective = (
        w["jerk"] / 2 * np.sum(u**2)
        + w["velocity"] / 2 * np.sum(v**2)
        + w["com"] / 2 * np.sum((p - ref) ** 2)
        + w["foot"] / 2 * np.sum((feet - foot_ref) ** 2)
    )
    assert math.isclose(s["objective"], objective, rel_tol=1e-10)
    # support centre, ZMP (eq. 2) and its box
    phase = np.array(example["preview_phase"])
    weights = np.array(
        [
            [1.0, 0.0] if ph["support"] == "left" else [0.0, 1.0] if ph["support"] == "right" else [0.5, 0.5]
            for ph in example["phases"]
        ]
    )[phase]
    centre = np.einsum("js,jsa->ja", weights, feet[phase])
    np.testing.assert_allclose(s["support_centre"], centre, atol=1e-12)
    zmp = p[:, :2] - ((p[:, 2] - centre[:, 2]) / (a[:, 2] + g))[:, None] * a[:, :2]
    np.testing.assert_allclose(s["zmp"], zmp, atol=1e-12)
    tol = 1e-9
    for i, axis in enumerate("xy"):
        low, high = example["zmp_bounds"][axis]
        assert np.all(zmp[:, i] - centre[:, i] >= low - tol) and np.all(
            zmp[:, i] - centre[:, i] <= high + tol
        )
        low, high = example["foot_distance"][axis]
        assert np.all(feet[:, 0, i] - feet[:, 1, i] >= low - tol)
        assert np.all(feet[:, 0, i] - feet[:, 1, i] <= high + tol)
    assert np.all(a[:, 2] + g >= example["min_zdd_plus_g"] - tol)
    # committed, no sliding, terrain
    np.testing.assert_allclose(
        feet[0, :, :2], [example["feet_committed"]["left"], example["feet_committed"]["right"]], atol=tol
    )
    for k, ph in enumerate(example["phases"][:-1]):
        for f, in_contact in enumerate(Support(ph["support"]).contact):
            if in_contact:
                np.testing.assert_allclose(feet[k + 1, f, :2], feet[k, f, :2], atol=tol)
    np.testing.assert_allclose(feet[:, :, 2], 0.3 * np.sin(feet[:, :, 0]), atol=tol)


# --------------------------------------------------------------------------------------------
# reading what the user wrote, and the round trip


def test_round_trip_of_the_example(example: dict[str, Any]) -> None:
    config, horizon = problem_from_dict(example)
    assert problem_to_dict(config, horizon) == example
    config2, horizon2 = problem_from_dict(json.loads(json.dumps(problem_to_dict(config, horizon))))
    assert config2 == config
    assert_same_horizon(horizon2, horizon)


def assert_same_horizon(a: Any, b: Any) -> None:
    assert a.support == b.support
    for name in ("com_state", "com_reference", "preview_phase", "foot_reference", "feet_committed"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


def test_values_are_taken_as_given(example: dict[str, Any]) -> None:
    before = copy.deepcopy(example)
    example["phases"][1]["foot_reference"]["left"][2] = 0.5  # off the terrain: kept, not projected
    example["com_initial"]["z"] = [0.81, -0.02, 0.3]
    config, horizon = problem_from_dict(example)
    assert horizon.foot_reference[1, 0].tolist() == [0.25, 0.1, 0.5]
    assert horizon.com_state.tolist() == [example["com_initial"][axis] for axis in "xyz"]
    assert horizon.com_reference.tolist() == example["com_reference"]
    assert horizon.preview_phase.tolist() == example["preview_phase"]
    assert [s.value for s in horizon.support] == [ph["support"] for ph in example["phases"]]
    assert horizon.feet_committed.tolist() == [
        example["feet_committed"]["left"],
        example["feet_committed"]["right"],
    ]
    assert config.bounds.foot_distance == ((-0.6, 0.6), (0.1, 0.4))
    assert config.bounds.min_zdd_plus_g == 0.981
    example["phases"][1]["foot_reference"]["left"][2] = before["phases"][1]["foot_reference"]["left"][2]
    example["com_initial"]["z"] = before["com_initial"]["z"]
    assert example == before  # the input was not modified


def test_defaults_of_optional_keys(example: dict[str, Any]) -> None:
    for key in ("gravity", "weights", "min_zdd_plus_g", "sqp", "backend", "constant_height"):
        del example[key]
    config, _ = problem_from_dict(example)
    assert config.gravity == 9.81
    assert config.weights.to_dict() == {
        "jerk": [1e-6] * 3,
        "velocity": [5.0] * 3,
        "com": [1e3] * 3,
        "foot": [1e2] * 3,
    }
    assert config.bounds.min_zdd_plus_g == pytest.approx(0.981, rel=1e-15)
    assert config.sqp == SQPSettings.converged()
    assert config.backend == "daqp" and config.constant_height is False
    example["gravity"] = 1.62
    assert problem_from_dict(example).config.bounds.min_zdd_plus_g == pytest.approx(0.162, rel=1e-15)


def test_optional_forms(example: dict[str, Any]) -> None:
    example["weights"] = {"velocity": [1.0, 2.0, 3.0], "foot": 7}
    example["sqp"] = {"max_iterations": 3.0, "tolerance": 1e-8}
    example["terrain"] = {"kind": "flat", "height": 0.1}
    example["preview_phase"] = [float(k) for k in example["preview_phase"]]
    example["horizon"]["steps"] = 16.0
    config, horizon = problem_from_dict(example)
    assert config.weights.velocity == (1.0, 2.0, 3.0) and config.weights.foot == (7.0, 7.0, 7.0)
    assert config.weights.jerk == (1e-6,) * 3
    assert config.sqp == SQPSettings.converged(max_iterations=3, tolerance=1e-8)
    assert config.terrain == FlatTerrain(0.1)
    assert config.steps == 16 and horizon.preview_phase.tolist()[:4] == [0, 0, 0, 1]
    back = problem_to_dict(config, horizon)
    assert back["weights"]["velocity"] == [1.0, 2.0, 3.0] and back["weights"]["foot"] == 7.0
    assert problem_to_dict(*problem_from_dict(back)) == back


finite = st.floats(min_value=-3.0, max_value=3.0, allow_nan=False, allow_infinity=False)


@st.composite
def problems(draw: Any) -> dict[str, Any]:
    steps = draw(st.integers(1, 6))
    phases = draw(st.integers(1, 4))
    index = sorted(draw(st.lists(st.integers(0, phases - 1), min_size=steps, max_size=steps)))
    vec = lambda n: draw(st.lists(finite, min_size=n, max_size=n))  # noqa: E731
    pair = lambda: sorted(vec(2))  # noqa: E731
    weight = st.one_of(st.floats(0.5, 1e3), st.lists(st.floats(0.5, 1e3), min_size=3, max_size=3))
    terrain = draw(
        st.sampled_from(
            [
                {"kind": "flat", "height": draw(finite)},
                {
                    "kind": "sine",
                    "amplitude": draw(finite),
                    "wavenumber": draw(finite),
                    "offset": draw(finite),
                },
            ]
        )
    )
    tolerance = draw(st.floats(1e-12, 1e-3))
    return {
        "horizon": {"steps": steps, "dt": draw(st.floats(1e-3, 1.0))},
        "gravity": draw(st.floats(0.1, 20.0)),
        "weights": {k: draw(weight) for k in ("jerk", "velocity", "com", "foot")},
        "com_initial": {axis: vec(3) for axis in "xyz"},
        "com_reference": [vec(3) for _ in range(steps)],
        "phases": [
            {
                "support": draw(st.sampled_from(["left", "right", "double"])),
                "foot_reference": {"left": vec(3), "right": vec(3)},
            }
            for _ in range(phases)
        ],
        "preview_phase": index,
        "feet_committed": {"left": vec(2), "right": vec(2)},
        "zmp_bounds": {
            "x": [-abs(draw(finite)), abs(draw(finite))],
            "y": [-abs(draw(finite)), abs(draw(finite))],
        },
        "foot_distance": {"x": pair(), "y": pair()},
        "min_zdd_plus_g": draw(st.floats(1e-3, 5.0)),
        "terrain": terrain,
        "sqp": {
            "max_iterations": draw(st.integers(1, 50)),
            "step_tolerance": tolerance,
            "violation_tolerance": tolerance,
            "hot_start": draw(st.booleans()),
        },
        "backend": draw(st.sampled_from(["daqp", "quadprog"])),
        "constant_height": draw(st.booleans()),
    }


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(problems())
def test_round_trip_property(data: dict[str, Any]) -> None:
    config, horizon = problem_from_dict(data)
    back = problem_to_dict(config, horizon)
    expected = copy.deepcopy(data)
    for name, value in expected["weights"].items():  # three equal weights are written as one number
        if isinstance(value, list) and len(set(value)) == 1:
            expected["weights"][name] = value[0]
    assert back == expected
    config2, horizon2 = problem_from_dict(json.loads(json.dumps(back)))
    assert config2 == config
    assert_same_horizon(horizon2, horizon)


def test_trailing_phases_no_step_touches_are_allowed(example: dict[str, Any]) -> None:
    example["phases"].append(copy.deepcopy(example["phases"][-1]) | {"support": "double"})
    config, horizon = problem_from_dict(example)
    assert horizon.phases == 6 and int(horizon.preview_phase.max()) == 4
    plan = WalkingGenerator(config).solve(horizon)
    assert plan.status is SolveStatus.CONVERGED and plan.feet.shape == (6, 2, 3)


# --------------------------------------------------------------------------------------------
# bad input: one ConfigError naming the field

NAN, INF = float("nan"), float("inf")
BAD: list[tuple[str, tuple[Any, ...], Any, str]] = [
    # missing keys
    *[
        (f"missing {k}", (k,), DELETE, k)
        for k in (
            "horizon",
            "com_initial",
            "com_reference",
            "phases",
            "preview_phase",
            "feet_committed",
            "zmp_bounds",
            "foot_distance",
            "terrain",
        )
    ],
    ("missing horizon.dt", ("horizon", "dt"), DELETE, "horizon.dt"),
    ("missing horizon.steps", ("horizon", "steps"), DELETE, "horizon.steps"),
    ("missing com_initial.z", ("com_initial", "z"), DELETE, "com_initial.z"),
    ("missing support", ("phases", 2, "support"), DELETE, "phases[2].support"),
    ("missing foot_reference", ("phases", 1, "foot_reference"), DELETE, "phases[1].foot_reference"),
    (
        "missing foot_reference.left",
        ("phases", 1, "foot_reference", "left"),
        DELETE,
        "phases[1].foot_reference.left",
    ),
    ("missing feet_committed.right", ("feet_committed", "right"), DELETE, "feet_committed.right"),
    ("missing zmp_bounds.y", ("zmp_bounds", "y"), DELETE, "zmp_bounds.y"),
    ("missing foot_distance.x", ("foot_distance", "x"), DELETE, "foot_distance.x"),
    ("missing terrain.kind", ("terrain", "kind"), DELETE, "terrain.kind"),
    # unknown keys
    ("unknown top key", ("colour",), "blue", "colour"),
    ("misspelt optional key", ("weight",), {"jerk": 1.0}, "weight"),
    ("unknown horizon key", ("horizon", "step"), 16, "horizon.step"),
    ("unknown weights key", ("weights", "alpha"), 5.0, "weights.alpha"),
    ("unknown phase key", ("phases", 0, "duration"), 0.8, "phases[0].duration"),
    ("unknown foot", ("phases", 0, "foot_reference", "middle"), [0, 0, 0], "phases[0].foot_reference.middle"),
    ("unknown com axis", ("com_initial", "w"), [0, 0, 0], "com_initial.w"),
    ("unknown zmp axis", ("zmp_bounds", "z"), [-1, 1], "zmp_bounds.z"),
    ("unknown terrain key", ("terrain", "height"), 0.0, "terrain.height"),
    ("null sqp", ("sqp",), None, "sqp"),
    ("null weights", ("weights",), None, "weights"),
    ("unknown sqp key", ("sqp", "iterations"), 2, "sqp.iterations"),
    # wrong lengths and shapes
    ("short com_reference", ("com_reference", 15), DELETE, "com_reference"),
    ("short preview_phase", ("preview_phase", 0), DELETE, "preview_phase"),
    ("steps differ from rows", ("horizon", "steps"), 15, "com_reference"),
    ("com_initial.z of two", ("com_initial", "z"), [0.8, 0.0], "com_initial.z"),
    ("com_initial.x not a list", ("com_initial", "x"), 0.0, "com_initial.x"),
    ("com_reference row of two", ("com_reference", 3), [0.1, 0.2], "com_reference[3]"),
    ("com_reference not a list", ("com_reference",), {"x": 1}, "com_reference"),
    (
        "foot reference without z",
        ("phases", 0, "foot_reference", "left"),
        [-0.25, 0.1],
        "phases[0].foot_reference.left",
    ),
    ("feet_committed with z", ("feet_committed", "left"), [-0.25, 0.1, 0.0], "feet_committed.left"),
    ("zmp bounds of three", ("zmp_bounds", "x"), [-0.1, 0.0, 0.1], "zmp_bounds.x"),
    ("weights of two", ("weights", "jerk"), [1e-6, 1e-6], "weights.jerk"),
    ("weights as an object", ("weights", "com"), {"x": 1.0}, "weights.com"),
    ("terrain kind not a name", ("terrain", "kind"), ["sine"], "terrain.kind"),
    ("terrain not an object", ("terrain",), "sine", "terrain"),
    ("weights not an object", ("weights",), [1, 2, 3, 4], "weights"),
    ("no phases", ("phases",), [], "phases"),
    ("phase not an object", ("phases", 3), "double", "phases[3]"),
    ("horizon not an object", ("horizon",), [16, 0.1], "horizon"),
    # NaN and Inf
    ("NaN dt", ("horizon", "dt"), NAN, "horizon.dt"),
    ("NaN com_initial", ("com_initial", "z", 1), NAN, "com_initial.z[1]"),
    ("Inf com_reference", ("com_reference", 5, 2), INF, "com_reference[5][2]"),
    ("NaN gravity", ("gravity",), NAN, "gravity"),
    ("NaN weight", ("weights", "com"), NAN, "weights.com"),
    ("NaN in per-axis weight", ("weights", "foot"), [1.0, NAN, 1.0], "weights.foot[1]"),
    ("NaN zmp bound", ("zmp_bounds", "y"), [NAN, 0.1], "zmp_bounds.y[0]"),
    ("Inf foot distance", ("foot_distance", "x"), [-INF, 0.6], "foot_distance.x[0]"),
    (
        "NaN foot reference",
        ("phases", 2, "foot_reference", "right", 0),
        NAN,
        "phases[2].foot_reference.right[0]",
    ),
    ("-Inf committed", ("feet_committed", "left", 1), -INF, "feet_committed.left[1]"),
    ("Inf margin", ("min_zdd_plus_g",), INF, "min_zdd_plus_g"),
    ("NaN amplitude", ("terrain", "amplitude"), NAN, "terrain.amplitude"),
    ("NaN tolerance", ("sqp", "step_tolerance"), NAN, "sqp.step_tolerance"),
    ("NaN preview phase", ("preview_phase", 4), NAN, "preview_phase[4]"),
    # dt <= 0 and other ranges
    ("zero dt", ("horizon", "dt"), 0.0, "horizon.dt"),
    ("negative dt", ("horizon", "dt"), -0.1, "horizon.dt"),
    ("zero steps", ("horizon", "steps"), 0, "horizon.steps"),
    ("fractional steps", ("horizon", "steps"), 16.5, "horizon.steps"),
    ("zero gravity", ("gravity",), 0.0, "gravity"),
    ("zero margin", ("min_zdd_plus_g",), 0.0, "min_zdd_plus_g"),
    ("negative weight", ("weights", "velocity"), -1.0, "weights.velocity"),
    ("zero foot weight", ("weights", "foot"), 0.0, "weights.foot"),
    ("zero iterations", ("sqp", "max_iterations"), 0, "sqp.max_iterations"),
    ("two tolerances", ("sqp", "tolerance"), 1e-6, "sqp.step_tolerance"),
    # min > max
    ("zmp min > max", ("zmp_bounds", "x"), [0.1, -0.1], "zmp_bounds.x"),
    ("zmp box without 0", ("zmp_bounds", "y"), [0.02, 0.1], "zmp_bounds.y"),
    ("foot distance min > max", ("foot_distance", "y"), [0.4, 0.1], "foot_distance.y"),
    # unknown support name and other enumerations
    ("misspelt support", ("phases", 2, "support"), "lft", "phases[2].support"),
    ("capitalised support", ("phases", 0, "support"), "Right", "phases[0].support"),
    ("support as a number", ("phases", 1, "support"), 2, "phases[1].support"),
    ("unknown terrain", ("terrain", "kind"), "hills", "terrain.kind"),
    ("unknown backend", ("backend",), "cplex", "backend"),
    ("constant_height as text", ("constant_height",), "yes", "constant_height"),
    ("hot_start as number", ("sqp", "hot_start"), 1, "sqp.hot_start"),
    # preview_phase
    ("phase index too big", ("preview_phase", 15), 5, "preview_phase[15]"),
    ("negative phase index", ("preview_phase", 0), -1, "preview_phase[0]"),
    ("decreasing phases", ("preview_phase", 6), 1, "preview_phase[6]"),
    ("fractional phase index", ("preview_phase", 3), 1.5, "preview_phase[3]"),
    ("boolean phase index", ("preview_phase", 0), False, "preview_phase[0]"),
    # numbers that are not numbers
    ("dt as text", ("horizon", "dt"), "0.1", "horizon.dt"),
    ("text in a vector", ("com_initial", "y", 0), "0", "com_initial.y[0]"),
    ("null in a vector", ("com_reference", 0, 0), None, "com_reference[0][0]"),
    ("boolean in a vector", ("feet_committed", "right", 0), True, "feet_committed.right[0]"),
    ("text weight", ("weights", "jerk"), ["1", "1", "1"], "weights.jerk[0]"),
    ("boolean weight", ("weights", "jerk"), True, "weights.jerk"),
    ("steps as text", ("horizon", "steps"), "16", "horizon.steps"),
    ("integer beyond float range", ("com_initial", "x", 0), 10**400, "com_initial.x[0]"),
    ("huge integer weight", ("weights", "com"), [10**400, 1, 1], "weights.com[0]"),
    ("huge steps", ("horizon", "steps"), 10**400, "com_reference"),
]


@pytest.mark.parametrize(("path", "value", "field"), [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_input_is_one_error_naming_the_field(
    example: dict[str, Any], path: Any, value: Any, field: str
) -> None:
    if path[0] == "sqp" and path[-1] == "tolerance":
        example["sqp"]["tolerance"] = value  # conflicts with the explicit step/violation tolerances
        bad = example
    else:
        bad = mutate(example, path, value)
    with pytest.raises(ConfigError) as caught:
        problem_from_dict(bad)
    error = caught.value
    assert error.field == field
    message = str(error)
    assert message.startswith(f"{field}: got ") and "expected" in message and "\n" not in message


def test_unknown_top_level_key_lists_the_known_ones(example: dict[str, Any]) -> None:
    example["zmp_bound"] = {"x": [-0.1, 0.1]}
    with pytest.raises(ConfigError, match="zmp_bound: ") as caught:
        problem_from_dict(example)
    for key in ("zmp_bounds", "foot_distance", "gravity", "weights", "min_zdd_plus_g"):
        assert key in caught.value.allowed


@pytest.mark.parametrize("value", [[], 3, "problem", None, [{"horizon": 1}]])
def test_a_problem_must_be_an_object(value: Any) -> None:
    with pytest.raises(ConfigError) as caught:
        problem_from_dict(value, source="p.json")
    assert caught.value.field == "p.json" and "JSON object" in str(caught.value)


# --------------------------------------------------------------------------------------------
# files


def test_read_problem_reads_the_file(tmp_path: Path, example: dict[str, Any]) -> None:
    path = tmp_path / "p.json"
    path.write_text(json.dumps(example))
    config, horizon = read_problem(path)
    assert problem_to_dict(config, horizon) == example


def test_invalid_json_names_the_file_and_line(tmp_path: Path) -> None:
    path = tmp_path / "broken.json"
    path.write_text('{\n  "horizon": {"steps": 16 "dt": 0.1},\n  "gravity": 9.81\n}\n')
    with pytest.raises(ConfigError) as caught:
        read_problem(path)
    message = str(caught.value)
    assert caught.value.field == f"{path} line 2"
    assert '"horizon": {"steps": 16 "dt": 0.1}' in message and "column" in message and "\n" not in message


@pytest.mark.parametrize("text", ["", "   \n", "{", "[1, 2", "{'horizon': 1}"])
def test_truncated_or_empty_json(tmp_path: Path, text: str) -> None:
    path = tmp_path / "p.json"
    path.write_text(text)
    with pytest.raises(ConfigError, match=r"p\.json line \d+: .*valid JSON"):
        read_problem(path)


@pytest.mark.parametrize("text", ['{"horizon": ' + "1" * 5000 + "}", "[" * 100000 + "]" * 100000])
def test_pathological_json(text: str) -> None:
    with pytest.raises(ConfigError) as caught:
        parse_json(text, "p.json")
    assert caught.value.field == "p.json"


def test_nan_literal_in_a_file_is_rejected_by_field(tmp_path: Path) -> None:
    text = EXAMPLE.read_text().replace('"dt": 0.1', '"dt": NaN')
    assert "NaN" in text
    path = tmp_path / "p.json"
    path.write_text(text)
    with pytest.raises(ConfigError) as caught:
        read_problem(path)
    assert caught.value.field == "horizon.dt"
    text = EXAMPLE.read_text().replace('"min_zdd_plus_g": 0.981', '"min_zdd_plus_g": -Infinity')
    path.write_text(text)
    with pytest.raises(ConfigError) as caught:
        read_problem(path)
    assert caught.value.field == "min_zdd_plus_g"


def test_duplicate_keys_are_rejected(tmp_path: Path) -> None:
    text = EXAMPLE.read_text().replace('"dt": 0.1', '"dt": 0.1, "dt": 0.2')
    with pytest.raises(ConfigError) as caught:
        parse_json(text, "p.json")
    assert caught.value.field == "horizon.dt"
    text = EXAMPLE.read_text().replace('"support": "double"', '"support": "double", "support": "left"', 1)
    with pytest.raises(ConfigError) as caught:
        parse_json(text, "p.json")
    assert caught.value.field == "phases[1].support"


def test_non_object_file(tmp_path: Path) -> None:
    path = tmp_path / "list.json"
    path.write_text("[1, 2, 3]")
    with pytest.raises(ConfigError) as caught:
        read_problem(path)
    assert caught.value.field == str(path)


def test_missing_and_unreadable_files(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="No such file") as caught:
        read_problem(tmp_path / "absent.json")
    assert caught.value.value == str(tmp_path / "absent.json")
    with pytest.raises(ConfigError):
        read_problem(tmp_path)  # a folder
    path = tmp_path / "latin1.json"
    path.write_bytes(b'{"horizon": "\xe9"}')
    with pytest.raises(ConfigError, match="UTF-8"):
        read_problem(path)


def test_write_json_atomic(tmp_path: Path) -> None:
    path = tmp_path / "out.json"
    path.write_text("old")
    write_json_atomic(path, {"a": [1.0, float("nan")], "b": {"c": [[1, 2], [3, 4]]}, "d": float("inf")})
    assert json.loads(path.read_text()) == {"a": [1.0, None], "b": {"c": [[1, 2], [3, 4]]}, "d": None}
    assert [p.name for p in tmp_path.iterdir()] == ["out.json"]  # no temporary file left behind
    with pytest.raises(ConfigError) as caught:
        write_json_atomic(tmp_path / "no" / "such" / "folder.json", {})
    assert caught.value.field == "output file"


def test_problem_to_dict_checks_the_fit(example: dict[str, Any]) -> None:
    config, horizon = problem_from_dict(example)
    longer = copy.deepcopy(example)
    longer["phases"].append(copy.deepcopy(example["phases"][4]))
    other = problem_from_dict(longer).horizon
    with pytest.raises(ConfigError, match="phases"):
        problem_to_dict(config, other)


def test_every_option_round_trips(example: dict[str, Any]) -> None:
    """Every generator, SQP and horizon option has a file key: written and read back, the same."""
    import dataclasses

    config, horizon = problem_from_dict(example)
    steps = config.steps
    config = dataclasses.replace(
        config,
        zmp_sample_times=(0.005, 0.05),
        capture_height=0.8,
        reach=LegReach(((0.0, 0.085, -0.1), (0.0, -0.085, -0.1)), 0.55, 0.95),
        sqp=dataclasses.replace(
            config.sqp,
            line_search=True,
            max_backtracks=5,
            extra_iterations=3,
            sample_tolerance=2e-4,
            deadline_ms=4.0,
            diagnose_infeasibility=False,
            soft_constraints=True,
            soft_penalty=1e4,
        ),
    )
    contact = np.array([s.contact for s in horizon.support])[np.r_[horizon.preview_phase, [0, 0]]]
    weights = np.where(contact, 1.0, 0.0) / np.where(contact, 1.0, 0.0).sum(axis=1, keepdims=True)
    horizon = dataclasses.replace(
        horizon,
        sample_phase=np.array([0, 0]),
        centre_weights=weights,
        capture_point=np.array([0.3, 0.01]),
        zmp_yaw=np.linspace(0.0, 0.2, steps + 2),
    )
    data = json.loads(json.dumps(problem_to_dict(config, horizon)))
    back = problem_from_dict(data)
    assert back.config == config
    for item in dataclasses.fields(horizon):
        mine, theirs = getattr(horizon, item.name), getattr(back.horizon, item.name)
        if isinstance(mine, np.ndarray):
            np.testing.assert_array_equal(mine, theirs)
        else:
            assert mine == theirs, item.name


def test_leg_reach_key_gives_the_reach_rows(example: dict[str, Any]) -> None:
    """``leg_reach`` is the generator's reach rows: the file's solve is the Python API's, and with a
    reach that binds the optimum keeps every supporting foot within it (checked from the plan)."""
    from vhwalkgen.generator import WalkingGenerator

    config, horizon = problem_from_dict(example)
    free = WalkingGenerator(config).solve(horizon)
    # the largest hip-to-foot distance the unconstrained optimum has, over supporting feet
    hips = np.array([[0.0, 0.085, -0.1], [0.0, -0.085, -0.1]])
    contact = np.array([s.contact for s in horizon.support])

    def longest(plan: Any) -> float:
        worst = 0.0
        for j in range(config.steps):
            k = horizon.preview_phase[j]
            for side in range(2):
                if contact[k, side]:
                    d = plan.com_position[j] + hips[side] - plan.feet[k, side]
                    worst = max(worst, float(np.linalg.norm(d)))
        return worst

    limit = longest(free) - 0.02  # 2 cm shorter than the free optimum's longest leg
    data = copy.deepcopy(example)
    data["leg_reach"] = {"hips": hips.tolist(), "r_min": 0.3, "r_max": limit}
    reached = problem_from_dict(data)
    assert reached.config.reach == LegReach(tuple(map(tuple, hips)), 0.3, limit)  # type: ignore[arg-type]
    plan = WalkingGenerator(reached.config).solve(reached.horizon)
    assert plan.status.ok
    assert longest(plan) <= limit + 1e-6 < longest(free)
    python = WalkingGenerator(dataclasses.replace(config, reach=reached.config.reach)).solve(horizon)
    np.testing.assert_array_equal(plan.decision, python.decision)
    for bad, field in (
        ({"hips": [[0, 0.1], [0, -0.1, 0]], "r_min": 0.3, "r_max": 0.9}, "leg_reach.hips[0]"),
        ({"hips": hips.tolist(), "r_min": 0.9, "r_max": 0.5}, "leg_reach.r_max"),
    ):
        data["leg_reach"] = bad
        with pytest.raises(ConfigError) as caught:
            problem_from_dict(data)
        assert caught.value.field == field


def test_problem_to_dict_refuses_what_the_format_cannot_say(
    example: dict[str, Any], monkeypatch: pytest.MonkeyPatch
) -> None:
    """An option the writer leaves out is refused by name, never dropped silently."""
    import dataclasses

    from vhwalkgen.io import problem_file

    config, horizon = problem_from_dict(example)
    config = dataclasses.replace(config, capture_height=0.8)
    writer = problem_file._to_dict

    def forgetful(c: Any, h: Any) -> dict[str, Any]:
        out = writer(c, h)
        out.pop("capture_height")
        return out

    monkeypatch.setattr(problem_file, "_to_dict", forgetful)
    with pytest.raises(ConfigError, match="config.capture_height"):
        problem_to_dict(config, horizon)


# --------------------------------------------------------------------------------------------
# optional per-tick keys: turning, pins, height band, push limit, SQP globalisation


def _turning_problem(example: dict[str, Any]) -> dict[str, Any]:
    data = copy.deepcopy(example)
    steps = data["horizon"]["steps"]
    for k, phase in enumerate(data["phases"]):
        phase["foot_yaw"] = {"left": 0.1 * k, "right": 0.1 * k - 0.05}
    data["phases"][3]["pinned"] = {"left": None, "right": [0.45, -0.12]}  # the right foot's landing
    data["zmp_yaw"] = [0.02 * j for j in range(steps)]
    data["com_height_bounds"] = [0.6, 1.0]
    data["max_zdd_plus_g"] = 20.0
    data["sqp"] = {"max_iterations": 40, "line_search": True, "soft_constraints": True}
    return data


def test_optional_per_tick_keys_reach_the_generator(example: dict[str, Any]) -> None:
    data = _turning_problem(example)
    config, horizon = problem_from_dict(data)
    assert horizon.foot_yaw is not None and horizon.foot_yaw[2] == pytest.approx([0.2, 0.15])
    assert horizon.zmp_yaw is not None and horizon.zmp_yaw[3] == pytest.approx(0.06)
    assert horizon.feet_pinned is not None
    assert np.isnan(horizon.feet_pinned[3, 0]).all()
    assert horizon.feet_pinned[3, 1] == pytest.approx([0.45, -0.12])
    assert np.isnan(np.delete(horizon.feet_pinned, 3, axis=0)).all()
    assert config.bounds.com_height == (0.6, 1.0) and config.bounds.max_zdd_plus_g == 20.0
    assert config.sqp.line_search and config.sqp.soft_constraints
    # Written back, the same problem (and the writer checks that it reads back identically).
    assert problem_to_dict(config, horizon) == {**data, "sqp": problem_to_dict(config, horizon)["sqp"]}
    again = problem_from_dict(json.loads(json.dumps(problem_to_dict(config, horizon))))
    np.testing.assert_array_equal(again.horizon.foot_yaw, horizon.foot_yaw)
    np.testing.assert_array_equal(again.horizon.zmp_yaw, horizon.zmp_yaw)
    np.testing.assert_array_equal(again.horizon.feet_pinned, horizon.feet_pinned)
    # The pinned foot lands there; the turned rows hold.
    plan = WalkingGenerator(config).solve(horizon)
    assert plan.status is SolveStatus.CONVERGED
    assert plan.feet[3, 1, :2] == pytest.approx([0.45, -0.12], abs=1e-9)
    assert plan.max_violation <= 1e-8


@pytest.mark.parametrize(
    ("path", "value", "field"),
    [
        (("phases", 0, "foot_yaw"), {"left": 0.0}, "phases[0].foot_yaw.right"),
        (("phases", 0, "foot_yaw"), {"left": "0", "right": 0.0}, "phases[0].foot_yaw.left"),
        (("phases", 3, "pinned"), {"middle": [0, 0]}, "phases[3].pinned.middle"),
        (("phases", 3, "pinned"), {"left": [0.1]}, "phases[3].pinned.left"),
        (("zmp_yaw",), [0.0, 1.0], "zmp_yaw"),
        (("zmp_yaw",), NAN, "zmp_yaw"),
        (("com_height_bounds",), [1.0, 0.5], "com_height_bounds"),
        (("max_zdd_plus_g",), 0.1, "max_zdd_plus_g"),
        (("sqp", "line_search"), 1, "sqp.line_search"),
        (("sqp", "deadline_ms"), -1.0, "sqp.deadline_ms"),
        (("sqp", "extra_iterations"), 1.5, "sqp.extra_iterations"),
        (("zmp_sample_times",), [0.005], "sample_phase"),
        (("centre_weights",), [[0.5, 0.5]], "centre_weights"),
        (("capture_height",), 0.0, "capture_height"),
        (("capture_point",), [0.1], "capture_point"),
    ],
)
def test_bad_optional_per_tick_keys_name_the_field(
    example: dict[str, Any], path: tuple[Any, ...], value: Any, field: str
) -> None:
    with pytest.raises(ConfigError) as error:
        problem_from_dict(mutate(_turning_problem(example), path, value))
    assert error.value.field == field


def test_every_sqp_setting_has_a_key_in_the_file_format() -> None:
    """The file's sqp keys are SQPSettings' fields (read from the dataclass), plus the shorthand."""
    from dataclasses import fields

    from vhwalkgen.io import problem_file
    from vhwalkgen.sqp.settings import SQPSettings

    keys = set(problem_file.SQP_TABLE.layout)
    assert keys == {f.name for f in fields(SQPSettings)} | {"tolerance"}
