"""``vhwalkgen demo``: the paper's runs, Fig. 4 and Table II, written as one folder."""

from __future__ import annotations

import pytest

from vhwalkgen.cli import main

RUNS = {f"{name}-{mode}" for name in ("paper-sim1", "paper-sim2") for mode in ("paper", "inside")}


@pytest.mark.slow
def test_demo_writes_its_runs_and_table_and_replaces_an_earlier_demo_whole(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["demo", "--out", str(out), "--duration", "1.0", "--quiet"]) == 0
    text = capsys.readouterr().out
    for run in RUNS:
        assert f"{run.rsplit('-', 1)[0]} ({run.rsplit('-', 1)[1]}): completed" in text
        assert (out / run / "trajectory.csv").is_file() and (out / run / "fig3_tracking.png").is_file()
    figures = {p.name for p in out.glob("fig4_bounds_*.png")}
    assert figures == {"fig4_bounds_paper.png", "fig4_bounds_inside.png"}
    table = (out / "table_ii.md").read_text()
    assert table.count("| Sim ") == 4 and "ZMP inside" in table and "paper-faithful" in table
    # Again without figures: nothing of the first demo stays beside the second.
    assert main(["demo", "--out", str(out), "--duration", "0.5", "--quiet", "--no-plot"]) == 0
    assert not list(out.rglob("*.png"))
    assert {p.name for p in out.iterdir()} == RUNS | {"table_ii.md"}


def test_demo_refuses_a_folder_that_is_not_a_demo(tmp_path, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("keep me")
    assert main(["demo", "--out", str(out), "--duration", "0.2", "--quiet"]) == 2
    assert "notes.txt" in capsys.readouterr().err
    assert (out / "notes.txt").read_text() == "keep me"
