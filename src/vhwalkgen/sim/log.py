"""The per-tick log of a closed-loop run, and its ``trajectory.csv`` form.

Columns (units): ``t`` [s]; ``com_{x,y,z}`` [m], ``com_v{x,y,z}`` [m/s], ``com_a{x,y,z}`` [m/s^2];
``com_ref_{x,y,z}`` [m], the COM reference at the tick;
``zmp_{x,y}`` [m] from the logged state by eq. 2; ``support`` (left/right/double);
``support_{x,y,z}`` [m], the centre of the ZMP box actually used; ``zmp_{x,y}_{min,max}`` [m],
the box bounds relative to that centre, in the box frame; ``support_yaw`` [rad], the box's
orientation (0: aligned with x and y); ``left_{x,y,z}``, ``right_{x,y,z}`` [m];
``left_yaw``, ``right_yaw`` [rad];
``status`` (the plan used: the solve's status, or ``fallback`` / ``fallback_exhausted``);
``solve_status`` (this tick's own solve, also under a fallback); ``iterations``;
``max_violation`` (the plan's own, at its grid points) [m];
``objective``; ``fallback`` (0/1); ``jerk_correction`` [m/s^3], the change the next-tick ZMP
clamp made to the planned jerk; ``build_ms``, ``solve_ms`` (linearising + QP), ``qp_ms`` [ms];
``phase_end`` [s], the end of the phase under way as planned at the tick (in single support the
swing foot's landing time, which moves when the step timing adapts; ``inf`` standing for good).
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vhwalkgen.io.atomic import write_atomic
from vhwalkgen.model.zmp import zmp_from_state

__all__ = ["TrajectoryLog", "COLUMNS"]

NUMERIC = (
    ["t"]
    + [f"com_{a}" for a in "xyz"]
    + [f"com_v{a}" for a in "xyz"]
    + [f"com_a{a}" for a in "xyz"]
    + ["com_ref_x", "com_ref_y", "com_ref_z"]
    + [
        "zmp_x",
        "zmp_y",
        "support_x",
        "support_y",
        "support_z",
        "zmp_x_min",
        "zmp_x_max",
        "zmp_y_min",
        "zmp_y_max",
        "support_yaw",
    ]
    + [f"{side}_{a}" for side in ("left", "right") for a in "xyz"]
    + ["left_yaw", "right_yaw"]
    + [
        "iterations",
        "max_violation",
        "objective",
        "fallback",
        "jerk_correction",
        "build_ms",
        "solve_ms",
        "qp_ms",
        "phase_end",
    ]
)
TEXT = ["support", "status", "solve_status"]
COLUMNS = NUMERIC[:15] + ["support"] + NUMERIC[15:] + ["status", "solve_status"]


class TrajectoryLog:
    """Preallocated columns, one row per tick.

    Args:
        ticks: Number of rows.
        extra: Numeric columns beyond :data:`COLUMNS` (a plant's measurements), written after them.
    """

    def __init__(self, ticks: int, extra: Sequence[str] = ()) -> None:
        self.size = ticks
        self.columns = COLUMNS + [name for name in extra if name not in COLUMNS]
        self.numeric = {name: np.zeros(ticks) for name in NUMERIC + self.columns[len(COLUMNS) :]}
        self.text = {name: np.empty(ticks, dtype=object) for name in TEXT}

    def truncate(self, ticks: int) -> None:
        """Keep the first ``ticks`` rows."""
        self.size = ticks
        self.numeric = {k: c[:ticks] for k, c in self.numeric.items()}
        self.text = {k: c[:ticks] for k, c in self.text.items()}

    def record(
        self,
        i: int,
        t: float,
        state: NDArray,
        outcome: Any,
        bounds: Any,
        gravity: float,
        feet: NDArray | None = None,
        feet_yaw: NDArray | None = None,
    ) -> None:
        """Write tick ``i``'s row: the COM state the generator was given and what it decided.

        Args:
            i: The row.
            t: Its time [s].
            state: ``(3, 3)`` the COM state (axis; position, velocity, acceleration) [m, m/s, m/s^2].
            outcome: The controller's :class:`~vhwalkgen.sim.controller.TickOutcome`.
            bounds: The generator's :class:`~vhwalkgen.mpc.bounds.Bounds` (the logged ZMP box).
            gravity: [m/s^2], for the ZMP of eq. 2.
            feet: ``(2, 3)`` the logged feet [m] (default the outcome's).
            feet_yaw: ``(2,)`` their yaws [rad] (default the outcome's; not written when neither).
        """
        n, p = self.numeric, outcome.plan
        n["t"][i] = t
        for k, a in enumerate("xyz"):
            n[f"com_{a}"][i], n[f"com_v{a}"][i], n[f"com_a{a}"][i] = state[k]
        assert outcome.com_reference is not None
        n["com_ref_x"][i], n["com_ref_y"][i], n["com_ref_z"][i] = outcome.com_reference
        n["zmp_x"][i], n["zmp_y"][i] = zmp_from_state(
            state[:, 0], state[:, 2], outcome.support_centre[2], gravity
        )
        n["support_x"][i], n["support_y"][i], n["support_z"][i] = outcome.support_centre
        n["zmp_x_min"][i], n["zmp_x_max"][i] = bounds.zmp_x
        n["zmp_y_min"][i], n["zmp_y_max"][i] = bounds.zmp_y
        n["support_yaw"][i] = outcome.support_yaw
        feet = outcome.feet if feet is None else feet
        feet_yaw = outcome.feet_yaw if feet_yaw is None else feet_yaw
        for s, side in enumerate(("left", "right")):
            n[f"{side}_x"][i], n[f"{side}_y"][i], n[f"{side}_z"][i] = feet[s]
            if feet_yaw is not None:
                n[f"{side}_yaw"][i] = feet_yaw[s]
        self.text["support"][i] = outcome.support.value
        if outcome.fallback:
            self.text["status"][i] = "fallback_exhausted" if outcome.fallback_exhausted else "fallback"
        else:
            self.text["status"][i] = p.status.value
        self.text["solve_status"][i] = outcome.solve_status.value if outcome.solve_status else ""
        n["iterations"][i] = p.iterations
        n["max_violation"][i] = p.max_violation
        n["objective"][i] = p.objective
        n["fallback"][i] = float(outcome.fallback)
        n["jerk_correction"][i] = outcome.jerk_correction
        n["build_ms"][i] = outcome.build_ms
        n["solve_ms"][i] = p.solve_ms
        n["qp_ms"][i] = p.qp_ms
        n["phase_end"][i] = outcome.phase_end

    def __getitem__(self, name: str) -> NDArray:
        return self.numeric[name] if name in self.numeric else self.text[name]

    def write_csv(self, path: Path) -> None:
        """Write ``trajectory.csv`` atomically."""

        def body(handle: object) -> None:
            writer = csv.writer(handle)  # type: ignore[arg-type]
            writer.writerow(self.columns)
            columns = [self[name] for name in self.columns]
            for i in range(self.size):
                writer.writerow([c[i] if c.dtype == object else repr(float(c[i])) for c in columns])

        write_atomic(path, body)

    @classmethod
    def read_csv(cls, path: Path) -> TrajectoryLog:
        """Read a ``trajectory.csv`` written by :meth:`write_csv`."""
        with open(path, newline="") as handle:
            reader = csv.DictReader(handle)
            rows = list(reader)
            extra = [name for name in reader.fieldnames or () if name not in COLUMNS]
        log = cls(len(rows), extra)
        for name in log.numeric:
            if rows and name in rows[0]:
                log.numeric[name][:] = [float(r[name]) for r in rows]
        for name in TEXT:
            if rows and name in rows[0]:
                log.text[name][:] = [r[name] for r in rows]
        return log
