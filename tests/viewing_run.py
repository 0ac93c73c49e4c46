"""One short run shared by the viewing tests: paper-sim1 for 2 s, with a push, and a scenario
whose name and description hold markup (which must show as text and run nothing)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

#: Markup in the scenario's description: shown as text, never run.
HOSTILE = '<script>window.__pwned = 1</script><img src=x onerror="window.__pwned = 2"> & "quotes"'
NAME = "sim1 <b>short</b>"

_cache: dict[str, Path] = {}


def scenario_text() -> str:
    text = resources.files("vhwalkgen.scenarios").joinpath("paper-sim1.toml").read_text()
    lines = []
    for line in text.splitlines():
        if line.startswith("name ="):
            line = f"name = {NAME!r}".replace("'", '"')
        elif line.startswith("description ="):
            line = "description = '''" + HOSTILE + "'''"
        lines.append(line)
    lines += ["", "[[disturbance]]", "time = 1.5", "velocity_change = [0.0, 0.15, 0.0]", ""]
    return "\n".join(lines)


def short_run(factory) -> Path:
    """The run folder (made once per test session)."""
    if "run" not in _cache:
        from vhwalkgen.cli import main

        base = factory.mktemp("viewing")
        toml = base / "hostile.toml"
        toml.write_text(scenario_text())
        out = base / "run"
        assert (
            main(["simulate", str(toml), "--duration", "2", "--no-plot", "--quiet", "--out", str(out)]) == 0
        )
        _cache["run"] = out
    return _cache["run"]
