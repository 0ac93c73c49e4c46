"""Fuzzed problem and scenario files: random mutations of the shipped ones either load (and, for
problems, solve to a status) or raise one ConfigError; never any other exception."""

from __future__ import annotations

import copy
import math
import random
import sys

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib
from importlib import resources

import pytest

from vhwalkgen import SolveStatus, WalkingGenerator
from vhwalkgen.errors import ConfigError, WalkingError
from vhwalkgen.io.problem_file import example_problem_dict, problem_from_dict
from vhwalkgen.scenario import scenario_from_dict

ODD_VALUES = [
    None,
    True,
    False,
    0,
    -1,
    1e300,
    -1e-300,
    float("nan"),
    float("inf"),
    "",
    "left",
    "0.1",
    [],
    [1],
    [[1, 2]],
    {},
    {"kind": "flat"},
    3.5,
    10**20,
]


def paths(data, prefix=()):
    """Every (path) to a value inside nested dicts and lists."""
    yield prefix
    if isinstance(data, dict):
        for key, value in data.items():
            yield from paths(value, prefix + (key,))
    elif isinstance(data, list):
        for i, value in enumerate(data):
            yield from paths(value, prefix + (i,))


def mutate(data, rng):
    data = copy.deepcopy(data)
    candidates = [p for p in paths(data) if p]
    for _ in range(rng.randint(1, 3)):
        path = rng.choice(candidates)
        parent = data
        try:
            for key in path[:-1]:
                parent = parent[key]
            leaf = path[-1]
            current = parent[leaf]
        except (KeyError, IndexError, TypeError):
            continue
        action = rng.random()
        if action < 0.25 and isinstance(parent, dict):
            del parent[leaf]
        elif action < 0.35 and isinstance(parent, dict):
            parent[f"{leaf}_extra"] = 1.0
        elif action < 0.5 and isinstance(current, (int, float)) and not isinstance(current, bool):
            parent[leaf] = current * rng.choice([-1.0, 0.0, 1e-9, 1e9, 1.5])
        elif action < 0.6 and isinstance(current, list) and current:
            parent[leaf] = current[:-1] if rng.random() < 0.5 else current + current[-1:]
        else:
            parent[leaf] = rng.choice(ODD_VALUES)
    return data


PROBLEM = example_problem_dict()


@pytest.mark.parametrize("seed", range(300))
def test_mutated_problem_loads_or_names_the_field(seed):
    rng = random.Random(seed)
    data = mutate(PROBLEM, rng)
    try:
        problem = problem_from_dict(data)
    except ConfigError as error:
        assert error.field and str(error).startswith(error.field)
        return
    config, horizon = (
        problem.config if hasattr(problem, "config") else problem[0],
        (problem.horizon if hasattr(problem, "horizon") else problem[1]),
    )
    try:
        generator = WalkingGenerator(config)
    except WalkingError:
        return
    plan = generator.solve(horizon)
    assert isinstance(plan.status, SolveStatus)
    if plan.status.ok:
        assert all(math.isfinite(x) for x in plan.decision)


SCENARIO = tomllib.loads(resources.files("vhwalkgen.scenarios").joinpath("paper-sim1.toml").read_text())


@pytest.mark.parametrize("seed", range(300))
def test_mutated_scenario_loads_or_names_the_field(seed):
    rng = random.Random(10_000 + seed)
    data = mutate(SCENARIO, rng)
    try:
        scenario = scenario_from_dict(data)
        scenario.footstep_plan()
    except ConfigError as error:
        assert error.field and str(error).startswith(error.field)
