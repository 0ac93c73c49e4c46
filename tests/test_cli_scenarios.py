"""``vhwalkgen scenarios [show NAME]``, the message for a missing scenario file, and ``--help``."""

from __future__ import annotations

import re
import shutil
import sys
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from vhwalkgen.cli import COMMANDS, main
from vhwalkgen.scenario import load_scenario, shipped_scenarios, shipped_text
from vhwalkgen.terrain.flat import FlatTerrain

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


def run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(args)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_scenarios_lists_each_shipped_one_with_its_description(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(["scenarios"], capsys)
    assert code == 0 and err == ""
    lines = out.splitlines()
    names = shipped_scenarios()
    assert len(lines) == len(names) >= 9
    for line, name in zip(lines, names, strict=True):
        listed, description = line.split(None, 1)
        assert listed == name
        assert description == tomllib.loads(shipped_text(name))["description"] != ""


@pytest.mark.parametrize("name", shipped_scenarios())
def test_show_writes_the_file_exactly_and_it_runs_as_shipped(
    name: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, out, err = run(["scenarios", "show", name], capsys)
    assert code == 0
    shipped = resources.files("vhwalkgen.scenarios").joinpath(f"{name}.toml").read_bytes()
    assert out.encode() == shipped
    mine = tmp_path / "mine.toml"
    mine.write_text(out)
    if name != "heightmap":
        assert err == ""
        assert load_scenario(mine) == load_scenario(name)
        return
    # the heightmap reads bumps.npy next to its file: show says where the shipped one is
    assert "bumps.npy" in err and "next to the scenario file" in err
    shutil.copy(Path(err.strip().rsplit(" ", 1)[1]), tmp_path / "bumps.npy")
    mine_sc, shipped_sc = load_scenario(mine), load_scenario(name)
    np.testing.assert_array_equal(mine_sc.generator.terrain.heights, shipped_sc.generator.terrain.heights)
    flat = FlatTerrain()
    assert mine_sc.replace(terrain=flat) == shipped_sc.replace(terrain=flat)


def test_show_of_an_unknown_name_lists_the_names(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(["scenarios", "show", "paper-sim9"], capsys)
    assert code == 2 and out == ""
    assert err.strip() == (
        "error: scenario: got 'paper-sim9'; expected the name of a shipped scenario ("
        + ", ".join(shipped_scenarios())
        + ")"
    )


def test_a_missing_scenario_file_says_not_found(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run"
    code, stdout, err = run(["simulate", "nosuch.toml", "--out", str(out), "--quiet"], capsys)
    assert code == 2 and stdout == ""
    line = err.strip()
    assert line.startswith("error: scenario: got 'nosuch.toml'; expected a shipped scenario (circle, flat")
    assert line.endswith("or a TOML file (it is neither: not a shipped name, and file not found)")
    assert not out.exists()
    code, _, err = run(["simulate", str(tmp_path), "--out", str(out), "--quiet"], capsys)
    assert code == 2 and err.strip().endswith("(it is neither: not a shipped name, and a folder, not a file)")


def test_help_lists_every_command_with_a_whole_phrase(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(["--help"], capsys)
    assert code == 0
    listed = dict(re.findall(r"^  (\S+)\s{2,}(.+)$", out.split("Commands:", 1)[1], flags=re.MULTILINE))
    assert list(listed) == list(COMMANDS)
    for name, line in listed.items():
        assert line == COMMANDS[name][1], name
        # a complete phrase: a capital, a verb's worth of words, a final full stop, nothing cut off
        assert re.fullmatch(r"[A-Z][^.]*(\.[^ .][^.]*)*\.", line), line
        assert not line.endswith("...") and len(line.split()) >= 5, line
    assert "Redraw the figures of a run folder." in out


@pytest.mark.parametrize("name", list(COMMANDS))
def test_each_command_has_its_own_help(name: str, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run([name, "--help"], capsys)
    assert code == 0
    assert out.startswith(f"Usage: vhwalkgen {name} ")


def test_python_dash_m_runs_the_command_line() -> None:
    import subprocess

    out = subprocess.run(
        [sys.executable, "-m", "vhwalkgen", "scenarios"], capture_output=True, text=True, check=False
    )
    assert out.returncode == 0, out.stderr
    assert [line.split()[0] for line in out.stdout.splitlines()] == sorted(shipped_scenarios())
