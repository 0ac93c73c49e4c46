"""The paper's figures 2-4 redrawn from ``trajectory.csv`` logs.

* Fig. 2: reference vs resulting left-foot positions in x and z, with the terrain.
* Fig. 3: COM tracking in x, y, z, and the ZMP against the support region in x and y.
* Fig. 4: the tight-bound run's ZMP superimposed on the loose-bound run's.
* Top view (not in the paper): footprints turned by their yaw, COM and ZMP paths in the x-y plane,
  for walks that turn or step sideways.
"""

from __future__ import annotations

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
]

#: Drawn footprint, length along the foot's heading and width [m] (cosmetic).
FOOTPRINT = (0.2, 0.1)


def require_matplotlib() -> Any:
    """Import matplotlib with the headless backend, or explain how to install it."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise ConfigError("plot", "matplotlib", "the plot extra: pip install 'vhwalkgen[plot]'") from None
    return plt


def _contact_segments(log: TrajectoryLog, side: str) -> np.ndarray:
    return (log["support"] == side) | (log["support"] == "double")


def figure_feet(
    log: TrajectoryLog, reference: list[dict[str, Any]], terrain: Terrain, path: Path, title: str
) -> None:
    """Fig. 2: left foot, reference vs result: x over time, and z over x with the terrain."""
    plt = require_matplotlib()
    fig, (ax_t, ax_x) = plt.subplots(1, 2, figsize=(12, 4.2))
    t = log["t"]
    contact = _contact_segments(log, "left")
    ref_t, ref_x, ref_z = [], [], []
    for phase in reference:
        end = min(phase["end"], float(t[-1]))
        if phase["start"] > t[-1]:
            break
        ref_t += [phase["start"], end]
        ref_x += [phase["left"][0]] * 2
        ref_z += [phase["left"][2]] * 2
    ax_t.plot(ref_t, ref_x, "--", color="0.4", label="left foot x, reference")
    ax_t.plot(
        t,
        np.where(contact, log["left_x"], np.nan),
        color="C0",
        lw=2,
        label="left foot x, result (in contact)",
    )
    ax_t.plot(t, log["left_x"], color="C0", lw=0.6, alpha=0.5, label="left foot x, swing")
    ax_t.set_xlabel("time [s]")
    ax_t.set_ylabel("x [m]")
    ax_t.legend(loc="upper left", fontsize=8)
    ax_t.grid(alpha=0.3)
    span = np.linspace(
        min(log["left_x"].min(), log["right_x"].min()) - 0.2,
        max(log["left_x"].max(), log["right_x"].max()) + 0.2,
        400,
    )
    ax_x.plot(span, terrain.height(span, 0.0), color="0.5", label="terrain")
    ax_x.plot(ref_x[::2], ref_z[::2], "x", color="0.2", ms=8, label="left foot, reference")
    ax_x.plot(
        log["left_x"][contact],
        log["left_z"][contact],
        "o",
        color="C0",
        ms=4,
        mfc="none",
        label="left foot, result",
    )
    ax_x.set_xlabel("x [m]")
    ax_x.set_ylabel("z [m]")
    ax_x.legend(loc="best", fontsize=8)
    ax_x.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def figure_tracking(log: TrajectoryLog, path: Path, title: str) -> None:
    """Fig. 3: COM vs reference in x, y, z; ZMP vs the support region in x and y."""
    plt = require_matplotlib()
    fig, axes = plt.subplots(3, 2, figsize=(12, 8), sharex=True)
    t = log["t"]
    for row, axis in enumerate("xyz"):
        ax = axes[row, 0]
        ax.plot(t, log[f"com_ref_{axis}"], "--", color="0.4", lw=1, label=f"COM {axis} reference")
        ax.plot(t, log[f"com_{axis}"], color="C0", label=f"COM {axis}")
        ax.set_ylabel(f"{axis} [m]")
        ax.grid(alpha=0.3)
        ax.legend(loc="upper left", fontsize=7)
    for row, axis in enumerate("xy"):
        ax = axes[row, 1]
        centre = log[f"support_{axis}"]
        ax.fill_between(
            t,
            centre + log[f"zmp_{axis}_min"],
            centre + log[f"zmp_{axis}_max"],
            color="C2",
            alpha=0.25,
            step="post",
            label="support region (bounds)",
        )
        ax.plot(t, log[f"zmp_{axis}"], color="C3", lw=1, label=f"ZMP {axis}")
        ax.set_ylabel(f"{axis} [m]")
        ax.grid(alpha=0.3)
        ax.legend(loc="upper left", fontsize=7)
    ax = axes[2, 1]
    excursion = 1e3 * _excursion(log)
    ax.plot(t, excursion, color="C3", lw=1, label="ZMP outside its box")
    ax.axhline(1.0, color="0.4", ls="--", lw=1, label="1 mm")
    ax.set_ylim(0.0, max(2.0, 1.1 * float(excursion.max())))
    ax.legend(loc="upper left", fontsize=7)
    ax.set_ylabel("[mm]")
    ax.grid(alpha=0.3)
    for ax in axes[2]:
        ax.set_xlabel("time [s]")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _excursion(log: TrajectoryLog) -> np.ndarray:
    from vhwalkgen.sim.run import zmp_excursion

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
            ax.fill_between(
                log["t"],
                c + log[f"zmp_{axis}_min"],
                c + log[f"zmp_{axis}_max"],
                color=colour,
                alpha=alpha,
                step="post",
                label=f"support region {label}",
            )
        ax.plot(loose["t"], loose[f"zmp_{axis}"], color="C0", lw=1, label=f"ZMP {axis} {labels[1]}")
        ax.plot(tight["t"], tight[f"zmp_{axis}"], color="C3", lw=1, label=f"ZMP {axis} {labels[0]}")
        ax.set_ylabel(f"{axis} [m]")
        ax.grid(alpha=0.3)
        ax.legend(loc="upper left", fontsize=7, ncol=2)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _footholds(log: TrajectoryLog, side: str) -> np.ndarray:
    """``(K, 3)`` x, y, yaw of each distinct stance of foot ``side`` in the log."""
    contact = _contact_segments(log, side)
    starts = np.flatnonzero(contact & ~np.concatenate([[False], contact[:-1]]))
    return np.column_stack([log[f"{side}_x"][starts], log[f"{side}_y"][starts], log[f"{side}_yaw"][starts]])


def figure_top_view(log: TrajectoryLog, path: Path, title: str) -> None:
    """Top view: footprints (turned by their yaw), the COM path and the ZMP, in the x-y plane."""
    plt = require_matplotlib()
    from matplotlib.patches import Polygon

    fig, ax = plt.subplots(figsize=(7, 7))
    length, width = FOOTPRINT
    corners = 0.5 * np.array([[length, width], [-length, width], [-length, -width], [length, -width]])
    for side, colour in (("left", "C0"), ("right", "C3")):
        for k, (x, y, yaw) in enumerate(_footholds(log, side)):
            c, s = np.cos(yaw), np.sin(yaw)
            outline = corners @ np.array([[c, s], [-s, c]]) + (x, y)
            label = f"{side} foot" if k == 0 else None
            ax.add_patch(Polygon(outline, closed=True, fill=False, ec=colour, lw=1, label=label))
    ax.plot(log["zmp_x"], log["zmp_y"], color="C2", lw=0.6, alpha=0.8, label="ZMP")
    ax.plot(log["com_x"], log["com_y"], color="k", lw=1.2, label="COM")
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
