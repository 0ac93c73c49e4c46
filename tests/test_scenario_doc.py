"""docs/scenarios.md's key reference cannot drift: its tables list exactly the keys the loader
accepts (every terrain kind's too), each documented key loads, the documented defaults are the
loader's, and the plausible column is vhwalkgen.plausible.RANGES."""

from __future__ import annotations

import re
import sys
from pathlib import Path
from typing import Any

import pytest

from vhwalkgen.errors import ConfigError
from vhwalkgen.plausible import RANGES
from vhwalkgen.scenario import accepted_keys, scenario_from_dict
from vhwalkgen.terrain.factory import TERRAIN_KEYS

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

DOC = Path(__file__).resolve().parents[1] / "docs" / "scenarios.md"
SEGMENT_COLUMNS = ("time", "vx", "vy", "yaw_rate")


def doc_rows() -> list[dict[str, str]]:
    """The rows of the key tables: ``key`` (dotted), ``table`` (as accepted_keys names it),
    ``leaf``, ``default`` and ``plausible`` cells."""
    text = DOC.read_text()
    section = text.split("\n## Keys\n", 1)[1].split("\n## ", 1)[0]
    rows, kind = [], None
    for line in section.splitlines():
        if line.startswith("### "):
            found = re.search(r"kind `(\w+)`", line)
            kind = found.group(1) if found else None
            continue
        if not line.startswith("| `"):
            continue
        cells = [c.strip() for c in line.strip("|").split(" | ")]
        assert len(cells) == 5, line
        key = cells[0].strip("`")
        table, _, leaf = key.rpartition(".")
        if table == "terrain":
            assert kind is not None, f"{key} outside a terrain kind's table"
            table = f"terrain.{kind}"
        rows.append({"key": key, "table": table, "leaf": leaf, "default": cells[3], "plausible": cells[4]})
    return rows


def documented_keys() -> dict[str, set[str]]:
    keys: dict[str, set[str]] = {}
    for row in doc_rows():
        keys.setdefault(row["table"], set()).add(row["leaf"])
        if row["table"]:  # a table's own name is a top-level key
            keys.setdefault("", set()).add(row["table"].split(".")[0].removesuffix("[]"))
    return keys


def test_the_doc_lists_exactly_the_accepted_keys() -> None:
    doc, loader = documented_keys(), accepted_keys()
    assert set(doc) == set(loader)
    for table in loader:
        assert doc[table] == loader[table], table  # every accepted key documented, and no other
    assert {t.removeprefix("terrain.") for t in loader if t.startswith("terrain.")} == set(TERRAIN_KEYS)
    rows = [(r["table"], r["leaf"]) for r in doc_rows()]
    assert len(rows) == len(set(rows))  # each once


def test_no_key_beyond_the_accepted_ones_loads() -> None:
    """accepted_keys() is what the loader does: another key in any table is refused by name."""
    for table in accepted_keys():
        if table == "":
            data: dict[str, Any] = {"zzz": 1}
        elif table.startswith("terrain."):
            data = {"terrain": {"kind": table.split(".")[1], "zzz": 1}}
        elif table.endswith("[]"):
            data = {table[:-2]: [{"zzz": 1}]}
        else:
            data = {table: {"zzz": 1}}
        with pytest.raises(ConfigError) as caught:
            scenario_from_dict(data)
        assert "zzz" in caught.value.field or "zzz" in repr(caught.value.value), table


def default(cell: str) -> tuple[bool, Any]:
    """The documented default, ``(False, None)`` when there is none to compare."""
    if cell.startswith("`"):
        return True, tomllib.loads(f"v = {cell.split('`')[1]}")["v"]
    if cell.startswith("none"):
        return True, None
    return False, None


#: values for the keys documented without a default to compare
REQUIRED: dict[str, Any] = {
    "": {"name": "every key"},
    "terrain.stairs": {"edges": [0.5, 1.0], "levels": [0.1, 0.0]},
    "terrain.heightmap": {"file": [[0.0] * 4] * 4, "resolution": 0.05},
    "footsteps[]": {"side": "left", "x": 0.25, "y": 0.1},
}
#: the three forms of a disturbance, together every documented disturbance key
DISTURBANCES = [
    {"time": 1.0, "velocity_change": [0.1, 0.0, 0.0]},
    {"time": 1.0, "impulse": [10.0, 0.0, 0.0], "mass": 50.0},
    {"start": 1.0, "end": 1.5, "force": [20.0, 0.0, 0.0], "mass": 50.0},
]


def data_with_every_documented_key(kind: str) -> tuple[dict[str, Any], set[str]]:
    """A scenario setting every documented key of its tables (terrain of ``kind``) to its
    documented default or a sample, and the keys it set."""
    data: dict[str, Any] = {"disturbance": DISTURBANCES}
    used = {f"disturbance[].{k}" for d in DISTURBANCES for k in d}
    for row in doc_rows():
        table, leaf = row["table"], row["leaf"]
        if table == "disturbance[]" or (table.startswith("terrain.") and table != f"terrain.{kind}"):
            continue
        known, value = default(row["default"])
        if not known:
            value = kind if leaf == "kind" else REQUIRED[table][leaf]
        if table == "":
            data[leaf] = value
        elif table == "footsteps[]":
            data.setdefault("footsteps", [{}])[0][leaf] = value
        else:
            data.setdefault(table.split(".")[0], {})[leaf] = value
        used.add(row["key"])
    return data, used


@pytest.mark.parametrize("kind", sorted(TERRAIN_KEYS))
def test_every_documented_key_loads_and_its_default_is_the_loaders(kind: str) -> None:
    data, used = data_with_every_documented_key(kind)
    rows = doc_rows()
    own = [r for r in rows if not r["table"].startswith("terrain.") or r["table"] == f"terrain.{kind}"]
    assert {r["key"] for r in own} == used  # every documented key of these tables is set
    given = scenario_from_dict(data)  # every documented key accepted
    # every documented default is what the loader takes when the key is absent
    minimal = {
        "footsteps": [REQUIRED["footsteps[]"]],
        "velocity": {},
        "terrain": {"kind": kind, **REQUIRED.get(f"terrain.{kind}", {})},
    }
    absent = scenario_from_dict(minimal).to_dict()
    for row in doc_rows():
        table, leaf = row["table"], row["leaf"]
        known, value = default(row["default"])
        if (
            not known
            or table == "disturbance[]"
            or (table.startswith("terrain.") and table != f"terrain.{kind}")
        ):
            continue
        if table == "":
            actual = absent[leaf]
        elif table == "footsteps[]":
            actual = absent["footsteps"][0][leaf]
        elif table.startswith("terrain."):
            actual = absent["terrain"][leaf]
        else:
            actual = absent[table][leaf]
        if isinstance(actual, list) and actual and not isinstance(value, list):
            actual = actual[0] if len(set(actual)) == 1 else actual  # a weight for all axes
        if isinstance(actual, list) and isinstance(value, list):
            actual = [list(a) if isinstance(a, (list, tuple)) else a for a in actual]
        assert actual == value, (row["key"], actual, value)
    assert given.generator.terrain.kind == kind


def test_the_plausible_column_is_the_ranges_table() -> None:
    rows = doc_rows()
    for key, plausible in RANGES.items():
        column = re.fullmatch(r"velocity\.segments\[\]\[(\d)\]", key)
        name = "velocity.segments" if column else key
        cells = [r["plausible"] for r in rows if r["key"] == name]
        assert cells, key
        text = f"{SEGMENT_COLUMNS[int(column.group(1))]} {plausible.span}" if column else plausible.span
        for cell in cells:
            assert text == cell or (column and text in cell.split("; ")), (key, cell, text)
    ranged = {re.sub(r"\[\]\[\d\]$", "", k) for k in RANGES}
    for row in rows:
        assert (row["plausible"] != "–") == (row["key"] in ranged), row["key"]
