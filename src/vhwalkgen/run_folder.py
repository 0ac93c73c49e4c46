"""A run's folder: ``trajectory.csv``, ``summary.json``, ``plans.npz`` and the figures."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from vhwalkgen.errors import ConfigError
from vhwalkgen.io.atomic import write_atomic
from vhwalkgen.sim.log import TrajectoryLog
from vhwalkgen.sim.plans import PLANS_FILE
from vhwalkgen.sim.run import SimulationResult

__all__ = ["write_run", "load_run", "draw_run_figures"]


def write_run(result: SimulationResult, out: Path, *, plot: bool = True) -> list[Path]:
    """Write the log, the summary and (with ``plot``) the figures; return the paths written."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    result.log.write_csv(out / "trajectory.csv")
    summary = dict(result.summary)
    summary["plan"] = result.scenario.footstep_plan().to_dict()
    write_atomic(out / "summary.json", json.dumps(summary, indent=2, default=_json_default) + "\n")
    written = [out / "trajectory.csv", out / "summary.json"]
    if result.plans is not None:
        written.append(result.plans.write(out / PLANS_FILE))
    if plot:
        written += draw_run_figures(out)
    return written


def _json_default(value: Any) -> Any:
    if value == float("inf"):
        return "inf"
    raise TypeError(repr(value))


def load_run(folder: Path) -> tuple[TrajectoryLog, dict[str, Any]]:
    """Read a run folder written by :func:`write_run`."""
    folder = Path(folder)
    for name in ("trajectory.csv", "summary.json"):
        if not (folder / name).is_file():
            raise ConfigError(
                "run folder", str(folder), f"a folder holding {name} (written by `vhwalkgen simulate`)"
            )
    summary = json.loads((folder / "summary.json").read_text())
    for phase in summary.get("plan", []):
        if phase.get("end") == "inf":
            phase["end"] = float("inf")
    return TrajectoryLog.read_csv(folder / "trajectory.csv"), summary


def draw_run_figures(folder: Path) -> list[Path]:
    """Redraw Fig. 2 and Fig. 3 of a run folder."""
    from vhwalkgen.terrain.factory import terrain_from_dict
    from vhwalkgen.viz.figures import figure_feet, figure_top_view, figure_tracking

    folder = Path(folder)
    log, summary = load_run(folder)
    scenario = summary["scenario"]
    name = scenario["name"]
    terrain = terrain_from_dict(scenario["terrain"])
    mode = "paper-faithful" if scenario["paper_faithful"] else "ZMP kept inside"
    fig2, fig3 = folder / "fig2_feet.png", folder / "fig3_tracking.png"
    figure_feet(log, summary["plan"], terrain, fig2, f"{name} ({mode}): left foot, reference vs result")
    figure_tracking(log, fig3, f"{name} ({mode}): COM tracking and ZMP")
    top = folder / "top_view.png"
    figure_top_view(log, top, f"{name} ({mode}): footprints, COM and ZMP from above")
    return [fig2, fig3, top]
