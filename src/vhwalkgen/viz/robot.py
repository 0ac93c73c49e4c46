"""The whole-body figure of a run with a robot (``fig_robot.png``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from vhwalkgen.viz.figures import require_matplotlib

__all__ = ["figure_robot"]


def figure_robot(log: Any, body: Any, path: Path, title: str) -> None:
    """Knee angles, the multibody and planned ZMP against the sole, joint-limit margins, torques.

    Args:
        log: The run's :class:`~vhwalkgen.sim.log.TrajectoryLog`.
        body: Its :class:`~vhwalkgen.wholebody.WholeBody`.
        path: The PNG to write.
        title: The figure's title.
    """
    plt = require_matplotlib()
    robot = body.robot
    t = body.t
    fig, axes = plt.subplots(5, 1, figsize=(9, 13), sharex=True)
    ax = axes[0]
    for k, side in enumerate(("left", "right")):
        ax.plot(t, np.degrees(body.q[:, robot.knee_q[k]]), label=f"{side} knee")
    ax.set_ylabel("knee angle [deg]")
    ax.legend(loc="upper right", fontsize=8)
    for k, axis in enumerate("xy"):
        ax = axes[1 + k]
        centre = np.asarray(log[f"support_{axis}"])
        low = centre + np.asarray(log[f"zmp_{axis}_min"])
        high = centre + np.asarray(log[f"zmp_{axis}_max"])
        ax.fill_between(t, low, high, color="0.85", label="sole (ZMP box)")
        ax.plot(t, log[f"zmp_{axis}"], color="C0", lw=1.0, label="planned ZMP (point mass)")
        ax.plot(t, body.zmp[:, k], color="C3", lw=0.8, label="multibody ZMP (RNEA)")
        ax.set_ylabel(f"ZMP {axis} [m]")
        ax.legend(loc="upper left", fontsize=8)
    worst = 1e3 * body.zmp_excursion.max(initial=0.0)
    axes[1].set_title(f"multibody ZMP out of the support polygon: {worst:.1f} mm at worst", fontsize=9)
    ax = axes[3]
    limits = robot.description.joints
    joints = body.q[:, 7:]
    margin = np.minimum(joints - np.array(limits.lower), np.array(limits.upper) - joints)
    legs = sorted({robot.model.idx_qs[j] - 7 for chain in robot.leg_joints for j in chain})
    for j in legs:
        ax.plot(t, np.degrees(margin[:, j]), lw=0.8, label=limits.names[j])
    speed = np.abs(body.v[:, 6:]) / np.array(limits.velocity)
    ax.set_ylabel("leg joint limit margin [deg]")
    ax.legend(loc="upper right", fontsize=6, ncol=3)
    ax.set_title(f"largest joint speed: {speed.max():.2f} of its limit", fontsize=9)
    ax = axes[4]
    effort = body.torques / np.array(limits.torque)  # (T, J) RNEA torque / URDF effort limit
    for j in legs:
        ax.plot(t, effort[:, j], lw=0.8, label=limits.names[j])
    ax.axhline(1.0, color="k", lw=0.6)
    ax.axhline(-1.0, color="k", lw=0.6)
    ax.set_ylabel("leg joint torque / limit")
    ax.set_xlabel("time [s]")
    ax.legend(loc="upper right", fontsize=6, ncol=3)
    ax.set_title(f"largest joint torque: {np.abs(effort).max():.2f} of its limit (RNEA)", fontsize=9)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
