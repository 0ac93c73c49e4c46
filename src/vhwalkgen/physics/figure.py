"""``fig_physics.png``: a physics run's measured state beside the plan.

Four panels over time: the COM the plan had for each tick against the measured one (x, y, z);
the ZMP of the measured contact forces against the point mass's (eq. 2) and the support
centre, fore-aft and lateral; each sole's vertical force; and the largest commanded joint
torque over its limit with the knees' applied torque over theirs.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["figure_physics"]


def figure_physics(log: Any, summary: dict[str, Any], path: Path, title: str = "") -> Path:
    """Draw the figure of the module's notes from a physics run's log into ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = np.asarray(log["t"])
    fig, axes = plt.subplots(4, 1, figsize=(10, 11), sharex=True)
    ax = axes[0]
    for a, colour in zip("xyz", ("C0", "C1", "C2"), strict=True):
        ax.plot(t, log[f"com_{a}"], color=colour, label=f"measured {a}")
        ax.plot(t, log[f"plan_com_{a}"], color=colour, linestyle="--", label=f"planned {a}")
    ax.set_ylabel("COM [m]")
    ax.legend(ncol=3, fontsize=8)
    ax = axes[1]
    for a, colour in zip("xy", ("C0", "C1"), strict=True):
        ax.plot(t, log[f"measured_zmp_{a}"], color=colour, label=f"ZMP of the contact forces, {a}")
        ax.plot(t, log[f"zmp_{a}"], color=colour, linestyle=":", label=f"point-mass ZMP (eq. 2), {a}")
        ax.plot(t, log[f"support_{a}"], color="grey", linewidth=0.8)
    ax.set_ylabel("ZMP [m]")
    ax.legend(ncol=2, fontsize=8)
    ax = axes[2]
    ax.plot(t, log["left_force_z"], label="left sole")
    ax.plot(t, log["right_force_z"], label="right sole")
    ax.set_ylabel("vertical force [N]")
    ax.legend(fontsize=8)
    ax = axes[3]
    ax.plot(t, log["torque_ratio"], label="largest commanded torque / limit (before the clamp)")
    limits = summary.get("physics", {}).get("torque_limits", {})
    for name in [n for n in log.numeric if n.startswith("tau_") and n.endswith("4_joint")]:
        limit = limits.get(name[4:])
        if limit:
            ax.plot(t, np.abs(log[name]) / limit, label=f"|{name[4:]}| applied / limit")
    ax.axhline(1.0, color="k", linewidth=0.8)
    ax.set_ylabel("torque ratio")
    ax.set_xlabel("t [s]")
    ax.legend(fontsize=8)
    verdict = summary.get("physics", {})
    fig.suptitle(
        f"{title}: physics checks {'hold' if verdict.get('holds') else 'fail ' + str(verdict.get('failing'))}"
    )
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return Path(path)
