"""The loader gives the same objects as before its rewrite (issue #13): every shipped scenario and
the shipped example problem, compared by ``repr`` with a snapshot the old hand-written loaders
wrote (tests/golden/loaded_objects.json). ``python tests/test_loader_equivalence.py`` rewrites the
snapshot; do that only for a change of the objects that is meant."""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from vhwalkgen.io import load_example_problem
from vhwalkgen.scenario import load_scenario, shipped_scenarios

SNAPSHOT = Path(__file__).resolve().parent / "golden" / "loaded_objects.json"


def _shown(value: Any) -> str:
    """``repr`` with every digit and element, and the shipped folder's path (machine-specific) cut."""
    with np.printoptions(threshold=10**6, precision=17, floatmode="unique"):
        text = repr(value)
    return text.replace(str(resources.files("vhwalkgen.scenarios")), "<scenarios>")


def snapshot() -> dict[str, Any]:
    config, horizon = load_example_problem()
    return {
        "scenarios": {name: _shown(load_scenario(name)) for name in shipped_scenarios()},
        "example_problem": {"config": _shown(config), "horizon": _shown(horizon)},
    }


@pytest.fixture(scope="module")
def expected() -> dict[str, Any]:
    data: dict[str, Any] = json.loads(SNAPSHOT.read_text())
    return data


@pytest.mark.parametrize("name", shipped_scenarios())
def test_shipped_scenario_loads_as_before(name: str, expected: dict[str, Any]) -> None:
    assert _shown(load_scenario(name)) == expected["scenarios"][name]


def test_every_shipped_scenario_is_in_the_snapshot(expected: dict[str, Any]) -> None:
    assert sorted(expected["scenarios"]) == shipped_scenarios()


def test_example_problem_loads_as_before(expected: dict[str, Any]) -> None:
    config, horizon = load_example_problem()
    assert _shown(config) == expected["example_problem"]["config"]
    assert _shown(horizon) == expected["example_problem"]["horizon"]


if __name__ == "__main__":
    SNAPSHOT.write_text(json.dumps(snapshot(), indent=1) + "\n")
