"""Run folders are written whole: an earlier run is replaced entirely (no figures left beside a
new --no-plot log), a failure midway leaves it intact, and a folder of other files is refused
unless --force. The same for push maps."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from vhwalkgen import run_folder
from vhwalkgen.cli import main
from vhwalkgen.errors import ConfigError
from vhwalkgen.io import atomic
from vhwalkgen.run_folder import write_run
from vhwalkgen.scenario import load_scenario
from vhwalkgen.sim.result import SimulationResult
from vhwalkgen.sim.run import simulate

FIGURES = {"fig2_feet.png", "fig3_tracking.png", "top_view.png"}
DATA = {"trajectory.csv", "summary.json", "plans.npz"}


@pytest.fixture(scope="module")
def result() -> SimulationResult:
    return simulate(load_scenario("flat").replace(duration=0.1))


def contents(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def siblings(folder: Path) -> list[str]:
    """Everything beside ``folder`` in its parent (temporary folders left behind would show)."""
    return sorted(p.name for p in folder.parent.iterdir() if p.name != folder.name)


def test_no_plot_run_into_a_plotted_run_leaves_no_figures(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    assert main(["simulate", "flat", "--duration", "0.1", "--out", str(out), "--quiet"]) == 0
    assert {p.name for p in out.iterdir()} == DATA | FIGURES
    args = ["simulate", "paper-sim1", "--duration", "0.05", "--out", str(out), "--quiet", "--no-plot"]
    assert main(args) == 0
    assert {p.name for p in out.iterdir()} == DATA
    summary = json.loads((out / "summary.json").read_text())
    assert (summary["scenario"]["name"], summary["ticks"]) == ("paper-sim1", 10)
    assert siblings(out) == []
    capsys.readouterr()


@pytest.mark.parametrize("exchange", [True, False], ids=["renameat2", "two renames"])
def test_an_earlier_run_is_replaced_whole(
    result: SimulationResult, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, exchange: bool
) -> None:
    out = tmp_path / "run"
    write_run(result, out, plot=False)
    (out / "fig4_bounds.png").write_bytes(b"an old figure")  # vhwalkgen plot --compare adds one
    if not exchange:
        monkeypatch.setattr(atomic, "_exchange", lambda a, b: False)
    written = write_run(result, out, plot=False)
    assert written == [out / "trajectory.csv", out / "summary.json", out / "plans.npz"]
    assert {p.name for p in out.iterdir()} == DATA
    assert siblings(out) == []
    assert oct(out.stat().st_mode & 0o777) == oct(0o777 & ~_umask())


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def test_a_failure_midway_leaves_the_earlier_run_intact(
    result: SimulationResult, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "run"
    write_run(result, out, plot=True)
    before = contents(out)
    assert set(before) == DATA | FIGURES

    def crash(folder: Path) -> list[Path]:
        (folder / "fig2_feet.png").write_bytes(b"half a figure")
        raise RuntimeError("matplotlib died")

    monkeypatch.setattr(run_folder, "draw_run_figures", crash)
    with pytest.raises(RuntimeError, match="matplotlib died"):
        write_run(simulate(load_scenario("paper-sim2").replace(duration=0.05)), out, plot=True)
    assert contents(out) == before  # the new log and summary were written, but not here
    assert siblings(out) == []  # and the temporary folder is gone


def test_a_disk_error_midway_is_one_line_and_the_earlier_run_stays(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    assert main(["simulate", "flat", "--duration", "0.05", "--out", str(out), "--quiet", "--no-plot"]) == 0
    before = contents(out)
    capsys.readouterr()

    def full(path: object, body: object) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(run_folder, "write_json_atomic", full)  # the summary, after the log
    code = main(["simulate", "flat", "--duration", "0.1", "--out", str(out), "--quiet", "--no-plot"])
    err = capsys.readouterr().err
    assert code == 2
    assert (
        err.strip()
        == f"error: output folder: got '{out}'; expected a writable path (No space left on device)"
    )
    assert contents(out) == before and siblings(out) == []


def test_the_swap_fallback_restores_the_old_run_if_the_new_cannot_move_in(
    result: SimulationResult, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "run"
    write_run(result, out, plot=False)
    before = contents(out)
    monkeypatch.setattr(atomic, "_exchange", lambda a, b: False)
    renames: list[tuple[str, str]] = []
    real = os.rename

    def rename(a: str | Path, b: str | Path) -> None:
        renames.append((Path(a).name, Path(b).name))
        if len(renames) == 2:  # the new folder into place
            raise OSError(5, "Input/output error")
        real(a, b)

    monkeypatch.setattr(atomic.os, "rename", rename)
    with pytest.raises(ConfigError, match="Input/output error"):
        write_run(result, out, plot=False)
    assert len(renames) == 3 and renames[2] == (renames[0][1], "run")  # the old one moved back
    assert contents(out) == before and siblings(out) == []


def test_a_folder_of_other_files_is_refused_unless_force(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("keep me")
    (out / "summary.json").write_text("{}")
    args = ["simulate", "flat", "--duration", "0.05", "--out", str(out), "--quiet", "--no-plot"]
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert err == (
        f"error: output folder: got '{out}'; expected a new or empty folder, or an earlier run's "
        "folder, which is replaced whole (it holds notes.txt, which this command does not write; "
        "--force replaces it anyway)"
    )
    assert (out / "notes.txt").read_text() == "keep me"
    assert main([*args, "--force"]) == 0
    assert {p.name for p in out.iterdir()} == DATA


@pytest.mark.parametrize(
    ("make", "why"),
    [
        (lambda p: (p / "photo.png").write_bytes(b"x"), "it holds none of trajectory.csv, summary.json"),
        (lambda p: (p / "sub").mkdir(), "it holds sub/, which this command does not write"),
    ],
    ids=["figures only", "a sub-folder"],
)
def test_what_is_not_a_run_folder(result: SimulationResult, tmp_path: Path, make, why: str) -> None:
    out = tmp_path / "run"
    out.mkdir()
    make(out)
    with pytest.raises(ConfigError) as caught:
        write_run(result, out, plot=False)
    assert caught.value.field == "output folder" and why in caught.value.allowed


def test_an_empty_folder_or_a_file(result: SimulationResult, tmp_path: Path) -> None:
    empty = tmp_path / "empty"
    empty.mkdir()
    write_run(result, empty, plot=False)
    assert {p.name for p in empty.iterdir()} == DATA
    file = tmp_path / "file"
    file.write_text("a file")
    with pytest.raises(ConfigError, match="it is a file"):
        write_run(result, file, plot=False)
    assert file.read_text() == "a file"
    write_run(result, file, plot=False, force=True)
    assert {p.name for p in file.iterdir()} == DATA


def test_push_map_refuses_a_foreign_folder_before_computing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "push"
    out.mkdir()
    (out / "trajectory.csv").write_text("a run, not a push map")
    args = ["push-map", "flat", "--directions", "90", "--push-times", "2.5", "--iterations", "1"]
    assert main([*args, "--jobs", "1", "--quiet", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "output folder" in err and "it holds trajectory.csv" in err
    assert (out / "trajectory.csv").read_text() == "a run, not a push map"


def test_a_run_folder_with_its_report_is_still_a_run_folder(result: SimulationResult, tmp_path: Path) -> None:
    pytest.importorskip("plotly")
    out = tmp_path / "run"
    write_run(result, out, plot=False)
    assert main(["report", str(out)]) == 0  # writes out/report.html
    write_run(result, out, plot=False)  # replaced whole, the report with it
    assert {p.name for p in out.iterdir()} == DATA


def _refuse(constant: str) -> None:
    raise ValueError(f"not strict JSON: {constant}")


def test_summary_is_strict_json(result: SimulationResult, tmp_path: Path) -> None:
    """summary.json parses without NaN/Infinity (jq and browsers refuse those): the plan's endless
    last phase is written with ``"end": null``, every other phase with its end; and the figures,
    which read the plan back, still draw."""
    write_run(result, tmp_path / "run", plot=True)
    text = (tmp_path / "run" / "summary.json").read_text()
    summary = json.loads(text, parse_constant=_refuse)
    plan = result.scenario.footstep_plan()
    ends = [phase["end"] for phase in summary["plan"]]
    assert ends[-1] is None and plan.phases[-1].end == float("inf")
    assert ends[:-1] == [p.end for p in plan.phases[:-1]]
    assert summary["plan"][0]["start"] == plan.phases[0].start
    assert FIGURES <= {p.name for p in (tmp_path / "run").iterdir()}


def test_a_non_finite_summary_value_is_written_as_null(result: SimulationResult, tmp_path: Path) -> None:
    broken = SimulationResult(**{**vars(result), "summary": {**result.summary, "worst": float("nan")}})
    write_run(broken, tmp_path / "run", plot=False)
    summary = json.loads((tmp_path / "run" / "summary.json").read_text(), parse_constant=_refuse)
    assert summary["worst"] is None and summary["outcome"] == result.summary["outcome"]
