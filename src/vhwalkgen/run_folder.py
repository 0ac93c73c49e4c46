"""A run's folder: ``trajectory.csv``, ``summary.json``, ``plans.npz`` and the figures.

A run is written as a whole (:func:`write_run`): into a temporary sibling folder, then swapped in
for the earlier run by renames (:func:`vhwalkgen.io.atomic.replace_folder`), so the folder never
mixes files of two runs (no old figures beside a new ``--no-plot`` log) and a failure midway
leaves the earlier run intact. A folder that holds anything but a run's files is refused unless
``force``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from vhwalkgen.errors import ConfigError
from vhwalkgen.io.atomic import check_replaceable, replace_folder
from vhwalkgen.io.json_text import write_json_atomic
from vhwalkgen.sim.log import TrajectoryLog
from vhwalkgen.sim.plans import PLANS_FILE, PlanRecord
from vhwalkgen.sim.result import SimulationResult
from vhwalkgen.viz.scene import RunData

__all__ = ["write_run", "load_run", "load_run_data", "draw_run_figures", "check_run_folder", "RUN_FILES"]

#: The data files of a run, and the report ``vhwalkgen report`` adds; besides them a run folder
#: holds only figures (``*.png``: those of ``simulate`` and those ``vhwalkgen plot`` adds).
RUN_FILES = ("trajectory.csv", "summary.json", PLANS_FILE, "report.html")
#: Written besides them by a run with a robot (docs/robot.md).
ROBOT_FILES = ("joints.csv",)


def foreign_files(folder: Path, files: tuple[str, ...], figures: bool = True) -> str | None:
    """Why ``folder`` is not (empty or) a folder of ``files`` and figures, or ``None`` if it is.

    Args:
        folder: An existing folder.
        files: The data files that make it such a folder (one of them at least must be there).
        figures: Whether ``*.png`` files belong too.
    """
    entries = sorted(folder.iterdir())
    if not entries:
        return None

    def ours(p: Path) -> bool:
        hidden_temporary = p.name[0] == "." and p.suffix == ".tmp"
        return p.is_file() and (p.name in files or (figures and p.suffix == ".png") or hidden_temporary)

    others = [p.name + ("/" if p.is_dir() else "") for p in entries if not ours(p)]
    if others:
        return f"it holds {others[0]}, which this command does not write"
    if not any(p.name in files for p in entries):
        return f"it holds none of {', '.join(files)}"
    return None


def _foreign_run(folder: Path) -> str | None:
    return foreign_files(folder, RUN_FILES + ROBOT_FILES)


def check_run_folder(out: Path, *, force: bool = False) -> Path:
    """Refuse ``out`` early (before a long run) if :func:`write_run` would refuse it.

    Raises:
        ConfigError: ``out`` exists and is neither empty nor a run folder, and not ``force``.
    """
    return check_replaceable(out, _foreign_run, force=force)


def write_run(result: SimulationResult, out: Path, *, plot: bool = True, force: bool = False) -> list[Path]:
    """Write the log, the summary and (with ``plot``) the figures as one new folder ``out``.

    A run with a robot adds ``joints.csv`` and (with ``plot``) ``fig_robot.png``; a run in
    MuJoCo (``plant = "mujoco"``) adds ``fig_physics.png``.

    An earlier run at ``out`` is replaced whole (atomically; it stays intact if writing fails);
    an empty folder is filled; anything else is refused unless ``force``.

    Args:
        result: The run.
        out: The run folder.
        plot: Draw the figures (needs matplotlib).
        force: Replace ``out`` even if it is not a run folder (its files are deleted).

    Returns:
        The paths written, inside ``out``.

    Raises:
        ConfigError: ``out`` holds other files (and not ``force``) or cannot be written.
    """

    def fill(folder: Path) -> list[str]:
        result.log.write_csv(folder / "trajectory.csv")
        summary = dict(result.summary)
        summary["plan"] = result.scenario.footstep_plan().to_dict()
        write_json_atomic(folder / "summary.json", summary)  # strict JSON: non-finite numbers as null
        written = [folder / "trajectory.csv", folder / "summary.json"]
        body = getattr(result, "wholebody", None)
        if body is not None:
            from vhwalkgen.wholebody import write_joints_csv

            write_joints_csv(folder / "joints.csv", body)
            written.append(folder / "joints.csv")
        if result.plans is not None:
            written.append(result.plans.write(folder / PLANS_FILE))
        if plot:
            written += draw_run_figures(folder)
            if body is not None:
                from vhwalkgen.viz.robot import figure_robot

                title = f"{result.scenario.name} on {body.robot.description.name}"
                figure_robot(result.log, body, folder / "fig_robot.png", title)
                written.append(folder / "fig_robot.png")
            if "physics" in result.summary:
                from vhwalkgen.physics.figure import figure_physics

                name = f"{result.scenario.name} on {result.scenario.robot} in MuJoCo"
                written.append(figure_physics(result.log, result.summary, folder / "fig_physics.png", name))
        return [p.name for p in written]

    names = replace_folder(out, fill, _foreign_run, force=force)
    return [Path(out) / name for name in names]


def load_run(folder: Path) -> tuple[TrajectoryLog, dict[str, Any]]:
    """Read a run folder written by :func:`write_run`."""
    folder = Path(folder)
    for name in ("trajectory.csv", "summary.json"):
        if not (folder / name).is_file():
            raise ConfigError(
                "run folder", str(folder), f"a folder holding {name} (written by `vhwalkgen simulate`)"
            )
    summary = json.loads((folder / "summary.json").read_text())
    return TrajectoryLog.read_csv(folder / "trajectory.csv"), summary


def load_run_data(folder: Path) -> RunData:
    """Read a run folder (``trajectory.csv``, ``summary.json``, and ``plans.npz`` when present).

    Raises:
        ConfigError: Not a run folder, or a terrain it cannot rebuild.
    """
    from vhwalkgen.terrain.factory import terrain_from_dict

    folder = Path(folder)
    log, summary = load_run(folder)
    terrain = terrain_from_dict(summary["scenario"]["terrain"], "summary.scenario.terrain")
    plans = PlanRecord.read(folder / PLANS_FILE) if (folder / PLANS_FILE).is_file() else None
    return RunData(folder, log, summary, terrain, plans)


def draw_run_figures(folder: Path) -> list[Path]:
    """Redraw Fig. 2 and Fig. 3 of a run folder."""
    from vhwalkgen.terrain.factory import terrain_from_dict
    from vhwalkgen.viz.figures import RunMarks, figure_feet, figure_top_view, figure_tracking

    folder = Path(folder)
    log, summary = load_run(folder)
    scenario = summary["scenario"]
    name = scenario["name"]
    terrain = terrain_from_dict(scenario["terrain"])
    mode = "paper-faithful" if scenario["paper_faithful"] else "ZMP kept inside"
    marks = RunMarks.of_summary(summary)  # pushes and verdict
    fig2, fig3 = folder / "fig2_feet.png", folder / "fig3_tracking.png"
    title = f"{name} ({mode}): left foot, reference vs result"
    figure_feet(log, summary["plan"], terrain, fig2, title, marks)
    figure_tracking(log, fig3, f"{name} ({mode}): COM tracking and ZMP", marks)
    top = folder / "top_view.png"
    figure_top_view(log, top, f"{name} ({mode}): footprints, COM and ZMP from above", marks)
    return [fig2, fig3, top]
