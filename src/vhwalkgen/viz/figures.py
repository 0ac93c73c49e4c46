"""The paper's figures 2-4 redrawn from ``trajectory.csv`` logs.

* Fig. 2: reference vs resulting left-foot positions in x and z, with the terrain.
* Fig. 3: COM tracking in x, y, z, and the ZMP against the support region in x and y.
* Fig. 4: the tight-bound run's ZMP superimposed on the loose-bound run's.
* Top view (not in the paper): footprints turned by their yaw, COM and ZMP paths in the x-y plane,
  for walks that turn or step sideways.

With :class:`RunMarks` (from a run's ``summary.json``), the run-folder figures show the run's
verdict in their title, its pushes (a dotted line at an impulse, a shaded span under a force, in
the time plots; an arrow at the COM in the top view) and, when the robot fell, the fall (a red
dashed line; a red cross at the COM in the top view).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from vhwalkgen.errors import ConfigError
from vhwalkgen.sim.log import TrajectoryLog
from vhwalkgen.terrain.base import Terrain

__all__ = [
    "figure_feet",
    "figure_tracking",
    "figure_bounds_comparison",
    "figure_top_view",
    "require_matplotlib",
    "RunMarks",
    "Push",
]


def require_matplotlib() -> Any:
    """Import matplotlib with the headless backend, or explain how to install it."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise ConfigError(
            "plot", "matplotlib", "matplotlib, a dependency of vhwalkgen: pip install matplotlib"
        ) from None
    return plt


@dataclass(frozen=True)
class Push:
    """A disturbance to mark.

    Attributes:
        start: When it starts [s].
        end: When it ends [s] (``start`` for an impulse).
        direction: ``(2,)`` horizontal unit direction (zero for a vertical push).
        label: E.g. ``"push 1.5 m/s at 3.50 s"``.
        size: The velocity change [m/s] (impulse) or the speed the force adds over its span [m/s].
    """

    start: float
    end: float
    direction: tuple[float, float]
    label: str
    size: float


@dataclass(frozen=True)
class RunMarks:
    """What the run-folder figures mark besides the log: the pushes and the verdict.

    Attributes:
        pushes: The scenario's disturbances.
        verdict: ``"completed"``, ``"fell at ..."`` or ``""`` (not recorded).
        fall_time: When the robot fell [s], or ``None``.
        fall_criterion: The check that failed (``""`` when none).
    """

    pushes: tuple[Push, ...] = ()
    verdict: str = ""
    fall_time: float | None = None
    fall_criterion: str = ""

    @classmethod
    def of_summary(cls, summary: dict[str, Any]) -> RunMarks:
        """From a ``summary.json`` (its ``scenario.disturbance`` list and ``outcome`` / ``fall``)."""
        pushes = []
        for d in summary.get("scenario", {}).get("disturbance", []):
            if "velocity_change" in d:
                vector, start, end = np.asarray(d["velocity_change"], float), d["time"], d["time"]
                size = float(np.linalg.norm(vector))
                label = f"push {size:.2g} m/s at {start:.2f} s"
            else:
                force = np.asarray(d["force"], float)
                start, end = d["start"], d["end"]
                vector = force / d["mass"] * (end - start)
                size = float(np.linalg.norm(vector))
                label = f"force {np.linalg.norm(force):.3g} N, {start:.2f}-{end:.2f} s"
            horizontal = float(np.hypot(vector[0], vector[1]))
            unit = (vector[0] / horizontal, vector[1] / horizontal) if horizontal > 1e-12 else (0.0, 0.0)
            pushes.append(Push(float(start), float(end), (float(unit[0]), float(unit[1])), label, size))
        fall = summary.get("fall") or {}
        outcome = summary.get("outcome", "")
        verdict = outcome
        if outcome == "fell":
            verdict = f"FELL at {fall.get('time', float('nan')):.2f} s ({fall.get('criterion', '?')})"
        return cls(tuple(pushes), verdict, fall.get("time"), fall.get("criterion", ""))

    def title(self, title: str) -> str:
        """``title`` with the verdict appended."""
        return f"{title}: {self.verdict}" if self.verdict else title

    def mark_times(self, ax: Any, *, label: bool = True) -> None:
        """Vertical lines (spans for forces) at the pushes and the fall on a time axis."""
        for push in self.pushes:
            name = push.label if label else None
            if push.end > push.start:
                ax.axvspan(push.start, push.end, color="C1", alpha=0.2, label=name)
            else:
                ax.axvline(push.start, color="C1", ls=":", lw=1.5, label=name)
        if self.fall_time is not None:
            name = f"fell ({self.fall_criterion})" if label else None
            ax.axvline(self.fall_time, color="red", ls="--", lw=1.2, label=name)


NO_MARKS = RunMarks()


def figure_feet(
    log: TrajectoryLog,
    reference: list[dict[str, Any]],
    terrain: Terrain,
    path: Path,
    title: str,
    marks: RunMarks = NO_MARKS,
) -> None:
    """Fig. 2: left foot, reference vs result: x over time, and z over x with the terrain."""
    plt = require_matplotlib()
    fig, (ax_t, ax_x) = plt.subplots(1, 2, figsize=(12, 4.2))
    t = log["t"]
    contact = (log["support"] == "left") | (log["support"] == "double")
    ref_t, ref_x, ref_z = [], [], []
    for phase in reference:
        end = float(t[-1]) if phase["end"] is None else min(phase["end"], float(t[-1]))
        if phase["start"] > t[-1]:
            break
        ref_t += [phase["start"], end]
        ref_x += [phase["left"][0]] * 2
        ref_z += [phase["left"][2]] * 2
    ax_t.plot(ref_t, ref_x, "--", color="0.4", label="left foot x, reference")
    in_contact = np.where(contact, log["left_x"], np.nan)
    ax_t.plot(t, in_contact, color="C0", lw=2, label="left foot x, result (in contact)")
    ax_t.plot(t, log["left_x"], color="C0", lw=0.6, alpha=0.5, label="left foot x, swing")
    marks.mark_times(ax_t)
    ax_t.set_xlabel("time [s]")
    ax_t.set_ylabel("left foot x [m]")
    ax_t.legend(loc="upper left", fontsize=8)
    ax_t.grid(alpha=0.3)
    feet_x = np.concatenate([log["left_x"], log["right_x"]])
    span = np.linspace(feet_x.min() - 0.2, feet_x.max() + 0.2, 400)
    ax_x.plot(span, terrain.height(span, 0.0), color="0.5", label="terrain")
    ax_x.plot(ref_x[::2], ref_z[::2], "x", color="0.2", ms=8, label="left foot, reference")
    landed = (log["left_x"][contact], log["left_z"][contact])
    ax_x.plot(*landed, "o", color="C0", ms=4, mfc="none", label="left foot, result")
    ax_x.set_xlabel("x [m]")
    ax_x.set_ylabel("height z [m]")
    ax_x.legend(loc="best", fontsize=8)
    ax_x.grid(alpha=0.3)
    fig.suptitle(marks.title(title))
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def figure_tracking(log: TrajectoryLog, path: Path, title: str, marks: RunMarks = NO_MARKS) -> None:
    """Fig. 3: COM vs reference in x, y, z; ZMP vs the support region in x and y."""
    plt = require_matplotlib()
    fig, axes = plt.subplots(3, 2, figsize=(12, 8), sharex=True)
    t = log["t"]
    for row, axis in enumerate("xyz"):
        ax = axes[row, 0]
        ax.plot(t, log[f"com_ref_{axis}"], "--", color="0.4", lw=1, label=f"COM {axis} reference")
        ax.plot(t, log[f"com_{axis}"], color="C0", label=f"COM {axis}")
        marks.mark_times(ax, label=row == 0)
        ax.set_ylabel(f"COM {axis} [m]")
        ax.grid(alpha=0.3)
        ax.legend(loc="upper left", fontsize=7)
    for row, axis in enumerate("xy"):
        ax = axes[row, 1]
        centre = log[f"support_{axis}"]
        band = (centre + log[f"zmp_{axis}_min"], centre + log[f"zmp_{axis}_max"])
        ax.fill_between(t, *band, color="C2", alpha=0.25, step="post", label="support region (bounds)")
        ax.plot(t, log[f"zmp_{axis}"], color="C3", lw=1, label=f"ZMP {axis}")
        marks.mark_times(ax, label=False)
        ax.set_ylabel(f"ZMP {axis} [m]")
        ax.grid(alpha=0.3)
        ax.legend(loc="upper left", fontsize=7)
    ax = axes[2, 1]
    excursion = 1e3 * _excursion(log)
    ax.plot(t, excursion, color="C3", lw=1, label="ZMP outside its box")
    ax.axhline(1.0, color="0.4", ls="--", lw=1, label="1 mm")
    finite = excursion[np.isfinite(excursion)]
    ax.set_ylim(0.0, max(2.0, 1.1 * float(finite.max(initial=0.0))))
    marks.mark_times(ax, label=False)
    ax.legend(loc="upper left", fontsize=7)
    ax.set_ylabel("ZMP outside its box [mm]")
    ax.grid(alpha=0.3)
    for ax in axes[2]:
        ax.set_xlabel("time [s]")
    fig.suptitle(marks.title(title))
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _excursion(log: TrajectoryLog) -> np.ndarray:
    from vhwalkgen.sim.verdict import zmp_excursion

    return zmp_excursion(log)


def figure_bounds_comparison(
    tight: TrajectoryLog,
    loose: TrajectoryLog,
    path: Path,
    title: str,
    labels: tuple[str, str] = ("Sim 2", "Sim 1"),
) -> None:
    """Fig. 4: the tight run's ZMP and support region, with the loose run's ZMP and region superimposed."""
    plt = require_matplotlib()
    fig, axes = plt.subplots(2, 1, figsize=(12, 6), sharex=True)
    for ax, axis in zip(axes, "xy", strict=True):
        for log, label, colour, alpha in ((loose, labels[1], "C0", 0.12), (tight, labels[0], "C2", 0.3)):
            c = log[f"support_{axis}"]
            band = (c + log[f"zmp_{axis}_min"], c + log[f"zmp_{axis}_max"])
            ax.fill_between(
                log["t"], *band, color=colour, alpha=alpha, step="post", label=f"support region {label}"
            )
        ax.plot(loose["t"], loose[f"zmp_{axis}"], color="C0", lw=1, label=f"ZMP {axis} {labels[1]}")
        ax.plot(tight["t"], tight[f"zmp_{axis}"], color="C3", lw=1, label=f"ZMP {axis} {labels[0]}")
        ax.set_ylabel(f"ZMP {axis} [m]")
        ax.grid(alpha=0.3)
        ax.legend(loc="upper left", fontsize=7, ncol=2)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def figure_top_view(log: TrajectoryLog, path: Path, title: str, marks: RunMarks = NO_MARKS) -> None:
    """Top view: footprints (turned by their yaw), the COM path and the ZMP, in the x-y plane.

    The view spans the footprints and the COM path (up to the fall, when the robot fell) and
    fills the frame; the legend sits below it. Pushes are arrows at the COM where they happen
    (length: the velocity change times 0.3 s, about its shift of the divergent component of
    motion, and at least 0.1 m); a fall is a red cross at the COM.
    """
    plt = require_matplotlib()
    from matplotlib.patches import Polygon

    from vhwalkgen.viz.scene import foot_outline, landed_footholds

    t = log["t"]
    shown = np.ones(t.shape, dtype=bool) if marks.fall_time is None else t <= marks.fall_time + 1e-9
    landed = [f for f in landed_footholds(log) if marks.fall_time is None or f.time <= marks.fall_time + 1e-9]
    outlines = [
        (side, colour, foot_outline(f.position, f.yaw)[:, :2])
        for side, colour in (("left", "C0"), ("right", "C3"))
        for f in landed
        if f.side == side
    ]
    arrows = []
    for push in marks.pushes:
        i = min(int(np.searchsorted(t, push.start)), t.size - 1)
        start = np.array([log["com_x"][i], log["com_y"][i]])
        length = max(0.3 * push.size, 0.1)
        arrows.append((push, start, start + length * np.asarray(push.direction)))
    points = [o for _, _, o in outlines] + [np.column_stack([log["com_x"][shown], log["com_y"][shown]])]
    points += [np.stack([start, tip]) for _, start, tip in arrows]
    every = np.concatenate(points) if points else np.zeros((1, 2))
    every = every[np.all(np.isfinite(every), axis=1)]
    low, high = every.min(axis=0) - 0.15, every.max(axis=0) + 0.15
    span = np.maximum(high - low, 0.3)
    centre = 0.5 * (low + high)
    low, high = centre - 0.5 * span, centre + 0.5 * span
    # A frame of the data's shape, within 9 x [2.5, 9] inches: widen the shorter span to fit.
    width_in = 9.0
    height_in = float(np.clip(width_in * span[1] / span[0], 2.5, 9.0))
    span = np.maximum(span, span[::-1] * np.array([width_in / height_in, height_in / width_in]))
    low, high = centre - 0.5 * span, centre + 0.5 * span
    fig, ax = plt.subplots(figsize=(width_in, height_in + 1.2), layout="constrained")
    labelled = set()
    for side, colour, outline in outlines:
        label = f"{side} foot" if side not in labelled else None
        labelled.add(side)
        ax.add_patch(Polygon(outline, closed=True, fill=False, ec=colour, lw=1, label=label))
    ax.plot(log["zmp_x"], log["zmp_y"], color="C2", lw=0.6, alpha=0.8, label="ZMP")
    ax.plot(log["com_x"], log["com_y"], color="k", lw=1.2, label="COM")
    for push, start, tip in arrows:
        arrow = {"arrowstyle": "-|>", "color": "C1", "lw": 2}
        ax.annotate("", xy=tuple(tip), xytext=tuple(start), arrowprops=arrow)
        ax.plot(*start, "o", color="C1", ms=5, label=push.label)
    if marks.fall_time is not None:
        i = min(int(np.searchsorted(t, marks.fall_time)), t.size - 1)
        label = f"fell ({marks.fall_criterion}) at {marks.fall_time:.2f} s"
        ax.plot(log["com_x"][i], log["com_y"][i], "x", color="red", ms=12, mew=2.5, label=label)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlim(low[0], high[0])
    ax.set_ylim(low[1], high[1])
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(alpha=0.3)
    ax.set_title(marks.title(title))
    fig.legend(loc="outside lower center", ncol=4, fontsize=8)
    fig.savefig(path, dpi=120)
    plt.close(fig)
