r"""Did the robot fall? One criterion, computed from a run's logged trajectory alone.

A run **fell** at the first tick (from ``since`` on) where any of these checks fails; otherwise
it **completed**. Each check has a name (the verdict's ``criterion``) and its limits in
:class:`FallTolerances` (defaults :data:`FALL_TOLERANCES`, quoted here). The *support polygon*
is the logged ZMP box (``zmp_{x,y}_{min,max}`` around ``support_{x,y}``, turned by
``support_yaw``) in single support, and that box swept along the segment from the left foot to
the right foot in double support.

``fallback_exhausted``
    The status column says ``fallback_exhausted`` at any tick: no plan is left, the controller
    only brings the COM acceleration to zero.
``failed_solves``
    No fresh plan (status ``fallback``, ``fallback_exhausted``, ``qp_failure``, ``infeasible``
    or ``numerical_failure``) for longer than ``failed_solves_s`` = 0.25 s in a row (half the
    controller's 100-tick fallback budget). No shipped scenario has a single such tick.
``zmp``
    The ZMP recomputed by eq. 2 from the logged COM state and ``support_z`` is more than
    ``zmp_m`` = 20 mm outside the support polygon for longer than ``zmp_s`` = 0.3 s in a row, or
    is undefined at any tick (``z'' + g <= 0``: the feet carry no load). The ZMP-inside mode keeps
    it inside at every tick (0.00 mm on every shipped scenario). The paper-faithful mode bounds it
    only at the preview's grid points, and it stays out of the polygon for a while after the
    support switches: on the shipped scenarios by up to 292 mm (paper-sim2, 0.215 s beyond
    20 mm; every other one at most 0.075 s beyond 20 mm). A foot may tip that briefly; longer,
    the walk is lost.
``com_height``
    The COM height above the support centre, ``com_z - support_z``, leaves ``com_height_m`` =
    [0.5, 1.1] m for the shipped 0.8 m nominal height (the shipped walks stay within
    [0.715, 0.873] m in both modes); for a scenario of another nominal height the band scales
    with it, to [0.625, 1.375] times it (:func:`tolerances_for`).
``dcm``
    The divergent component of motion :math:`\xi = c + \dot c/\omega`,
    :math:`\omega = \sqrt{g/(c_z - z_{sup})}`, is more than ``dcm_m`` = 0.25 m outside both feet's
    boxes (the logged box swept from the left foot to the right foot, whether a foot is in the air
    or not: where the next support can be), or the COM is not above its support. Walking keeps
    :math:`\xi` between the feet (at most 18 mm outside, paper-sim2 in both modes); once it is
    farther out than a step can follow, it runs away from any ZMP the feet can make as
    :math:`e^{\omega t}`. A 1.5 m/s push moves it by 1.5/omega = 0.43 m at once.
``feet_distance``
    In double support, left minus right foot (in the frame of the feet's mean yaw) is more than
    ``feet_distance_m`` = 1 mm beyond the scenario's foot-distance limits (legs crossed or
    over-stretched); 0 mm on every shipped scenario. Checked only when the limits are given.

The ``time`` of a fall is that of the first failing tick (for the stretches: the tick at which
the stretch became too long). :func:`fall_verdict` takes the log and the scenario constants it
needs (gravity, foot-distance limits); :func:`run_verdict` takes them from a scenario. The push
recovery criterion (:mod:`vhwalkgen.sim.push`) is this one from the push on, plus a return to the
unpushed run's speed. The worst values quoted are those of the shipped scenarios' full runs in
both modes (``summary.json`` records each run's as ``fall_checks``).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, replace
from typing import Any, NamedTuple, Protocol

import numpy as np
from numpy.typing import NDArray

from vhwalkgen.footsteps.plan import mean_yaw

__all__ = [
    "Verdict",
    "FallTolerances",
    "FALL_TOLERANCES",
    "tolerances_for",
    "CRITERIA",
    "Check",
    "fall_checks",
    "fall_verdict",
    "run_verdict",
    "worst_values",
    "FallMonitor",
    "outside_support",
    "zmp",
    "dcm",
    "com_height",
    "feet_beyond",
    "stretch",
    "zmp_excursion",
    "excursion_stats",
]

#: The checks, in the order they are reported when several fail first at the same tick.
CRITERIA = ("fallback_exhausted", "failed_solves", "zmp", "com_height", "dcm", "feet_distance")

#: Statuses of a tick that got no fresh plan.
FAILED_STATUSES = ("fallback", "fallback_exhausted", "qp_failure", "infeasible", "numerical_failure")

Interval = tuple[float, float]


class Columns(Protocol):
    """Anything indexed by a column name of :mod:`vhwalkgen.sim.log` (a ``TrajectoryLog``)."""

    def __getitem__(self, name: str) -> NDArray[Any]: ...


@dataclass(frozen=True)
class FallTolerances:
    """The limits of the fall criterion (module docstring).

    Attributes:
        failed_solves_s: Longest stretch of ticks without a fresh plan [s].
        zmp_m: ZMP (eq. 2) beyond the support polygon [m] ...
        zmp_s: ... for longer than this [s].
        com_height_m: ``(min, max)`` COM height above the support centre [m].
        dcm_m: Divergent component of motion beyond both feet's boxes [m].
        feet_distance_m: Feet beyond their distance limits in double support [m].
    """

    failed_solves_s: float = 0.25
    zmp_m: float = 0.02
    zmp_s: float = 0.3
    com_height_m: Interval = (0.5, 1.1)
    dcm_m: float = 0.25
    feet_distance_m: float = 1e-3

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        out = asdict(self)
        out["com_height_m"] = list(self.com_height_m)
        return out


FALL_TOLERANCES = FallTolerances()

#: The nominal COM height [m] that :data:`FALL_TOLERANCES`' height band is set for.
NOMINAL_COM_HEIGHT = 0.8


def tolerances_for(scenario: Any) -> FallTolerances:
    """:data:`FALL_TOLERANCES` with the COM-height band scaled to ``scenario.com_height``."""
    scale = float(scenario.com_height) / NOMINAL_COM_HEIGHT
    low, high = FALL_TOLERANCES.com_height_m
    return replace(FALL_TOLERANCES, com_height_m=(low * scale, high * scale))


@dataclass(frozen=True)
class Verdict:
    """The outcome of a run.

    Attributes:
        outcome: ``"completed"`` or ``"fell"``.
        criterion: The check that failed first (one of :data:`CRITERIA`); ``""`` when completed.
        time: When it first failed [s]; ``None`` when completed.
        reason: One line saying what failed, by how much and against which limit.
    """

    outcome: str
    criterion: str = ""
    time: float | None = None
    reason: str = ""

    @property
    def fell(self) -> bool:
        """Whether the robot fell."""
        return self.outcome == "fell"

    def line(self) -> str:
        """``completed`` or ``fell at 3.525 s (dcm): ...``, for a terminal."""
        if not self.fell:
            return "completed"
        return f"fell at {self.time:.3f} s ({self.criterion}): {self.reason}"

    def to_dict(self) -> dict[str, Any]:
        """``{"criterion", "time", "reason"}`` (the ``fall`` object of ``summary.json``)."""
        return {"criterion": self.criterion, "time": self.time, "reason": self.reason}

    @classmethod
    def of_summary(cls, summary: dict[str, Any]) -> Verdict | None:
        """The verdict a ``summary.json`` records (``None`` for one written before verdicts)."""
        outcome = summary.get("outcome")
        if outcome is None:
            return None
        fall = summary.get("fall") or {}
        return cls(str(outcome), fall.get("criterion", ""), fall.get("time"), fall.get("reason", ""))


COMPLETED = Verdict("completed")


def in_frame(yaw: NDArray[Any], dx: NDArray[Any], dy: NDArray[Any]) -> NDArray[Any]:
    """``(2, ticks)`` world offsets ``dx``, ``dy`` [m] seen in frames turned by ``yaw`` [rad]."""
    cos, sin = np.cos(yaw), np.sin(yaw)
    return np.stack([cos * dx + sin * dy, -sin * dx + cos * dy])


def _box_distance(offset: NDArray[Any], low: NDArray[Any], high: NDArray[Any]) -> NDArray[Any]:
    """``(ticks,)`` distance [m] of ``(2, ticks)`` box-frame offsets from the boxes ``[low, high]``."""
    gap = np.maximum(np.maximum(offset - high, low - offset), 0.0)
    return np.hypot(gap[0], gap[1])


def outside_support(log: Columns, point: NDArray[Any], *, feet_hull: bool = False) -> NDArray[Any]:
    """``(ticks,)`` distance [m] of horizontal points ``(2, ticks)`` from the support polygon.

    The polygon is the logged box (``zmp_{x,y}_{min,max}`` in the frame turned by
    ``support_yaw``) around ``support_{x,y}`` in single support; in double support (or always,
    with ``feet_hull``) that box swept along the segment from the left foot to the right foot. It
    is convex, so the distance is a convex function of the position along the segment, minimised
    by a ternary search (to 1e-10 of the segment). Non-finite points give inf.
    """
    yaw = log["support_yaw"]
    low = np.stack([log["zmp_x_min"], log["zmp_y_min"]])
    high = np.stack([log["zmp_x_max"], log["zmp_y_max"]])
    both = np.asarray(log["support"] == "double") | feet_hull
    start = np.stack([log["support_x"], log["support_y"]])
    start = np.where(both, np.stack([log["left_x"], log["left_y"]]), start)
    end = np.where(both, np.stack([log["right_x"], log["right_y"]]), start)
    with np.errstate(invalid="ignore"):
        q = in_frame(yaw, point[0] - start[0], point[1] - start[1])
        d = in_frame(yaw, end[0] - start[0], end[1] - start[1])
        a, b = np.zeros(yaw.shape), np.ones(yaw.shape)
        for _ in range(60):
            s1, s2 = a + (b - a) / 3.0, b - (b - a) / 3.0
            closer = _box_distance(q - s1 * d, low, high) <= _box_distance(q - s2 * d, low, high)
            b = np.where(closer, s2, b)
            a = np.where(closer, a, s1)
        out = _box_distance(q - 0.5 * (a + b) * d, low, high)
    return np.where(np.isfinite(out), out, np.inf)


def zmp(log: Columns, gravity: float) -> NDArray[Any]:
    """``(2, ticks)`` the ZMP [m] by eq. 2 from the logged COM state and ``support_z``.

    inf where ``z'' + g <= 0`` (the feet carry no load: no ZMP).
    """
    load = log["com_az"] + gravity
    with np.errstate(divide="ignore", invalid="ignore"):
        lever = (log["com_z"] - log["support_z"]) / load
        point = np.stack([log["com_x"] - lever * log["com_ax"], log["com_y"] - lever * log["com_ay"]])
    return np.where(load > 0.0, point, np.inf)


def com_height(log: Columns) -> NDArray[Any]:
    """``(ticks,)`` COM height above the support centre [m]."""
    return np.asarray(log["com_z"] - log["support_z"], dtype=float)


def dcm(log: Columns, gravity: float) -> NDArray[Any]:
    r"""``(2, ticks)`` divergent component of motion :math:`c + \dot c/\omega` [m], horizontal.

    :math:`\omega = \sqrt{g / (c_z - z_{sup})}`; inf where the COM is not above its support.
    """
    height = com_height(log)
    with np.errstate(divide="ignore", invalid="ignore"):
        omega = np.sqrt(gravity / height)
        point = np.stack([log["com_x"] + log["com_vx"] / omega, log["com_y"] + log["com_vy"] / omega])
    return np.where(height > 0.0, point, np.inf)


def feet_beyond(log: Columns, foot_distance: Sequence[Interval]) -> NDArray[Any]:
    """``(ticks,)`` how far [m] left minus right foot is beyond the limits (0 outside double support).

    In the frame of the feet's mean yaw, as the generator's foot-distance rows.
    """
    mean = mean_yaw(log["left_yaw"], log["right_yaw"])
    distance = in_frame(mean, log["left_x"] - log["right_x"], log["left_y"] - log["right_y"])
    out = np.zeros(distance.shape[1])
    for axis, (low, high) in enumerate(foot_distance):
        out = np.maximum(out, np.maximum(distance[axis] - high, low - distance[axis]))
    return np.where(np.asarray(log["support"] == "double"), np.maximum(out, 0.0), 0.0)


def stretch(mask: NDArray[Any], tick: float) -> NDArray[Any]:
    """``(ticks,)`` how long [s] ``mask`` has held without a break up to each tick (0 where not)."""
    index = np.arange(mask.size)
    last_break = np.maximum.accumulate(np.where(mask, -1, index)) if mask.size else index
    return np.where(mask, (index - last_break) * tick, 0.0)


def _tick(log: Columns) -> float:
    t = np.asarray(log["t"])
    return float(t[1] - t[0]) if t.size > 1 else 0.005


class Check(NamedTuple):
    """One check of the criterion over a log.

    Attributes:
        failed: ``(ticks,)`` where it fails.
        describe: The one-line reason at a failing tick (its index).
        worst: Its worst values over the log and its limits, JSON-ready (units in the keys):
            over the ticks where the quantity is defined (finite), with ``undefined_ticks`` the
            others (after a fall the COM can sink below its support: no DCM there).
    """

    failed: NDArray[Any]
    describe: Callable[[int], str]
    worst: dict[str, Any]


def _worst(values: NDArray[Any]) -> float:
    return float(np.max(values, initial=0.0))


def fall_checks(
    log: Columns,
    *,
    gravity: float = 9.81,
    foot_distance: Sequence[Interval] | None = None,
    tolerances: FallTolerances = FALL_TOLERANCES,
) -> dict[str, Check]:
    """Each check of the fall criterion (module docstring) over a log, by name (:data:`CRITERIA`)."""
    tol, tick = tolerances, _tick(log)
    status = np.asarray(log["status"], dtype=object)
    exhausted = np.asarray(status == "fallback_exhausted", dtype=bool)
    failed = stretch(np.isin(status, FAILED_STATUSES), tick)
    zmp_out = outside_support(log, zmp(log, gravity))
    zmp_long = stretch(~(zmp_out <= tol.zmp_m), tick)
    height = com_height(log)
    low, high = tol.com_height_m
    dcm_out = outside_support(log, dcm(log, gravity), feet_hull=True)
    finite_zmp = zmp_out[np.isfinite(zmp_out)]

    def zmp_reason(i: int) -> str:
        if not np.isfinite(zmp_out[i]):
            return "ZMP undefined: z'' + g <= 0, the feet carry no load"
        return (
            f"ZMP more than {1e3 * tol.zmp_m:g} mm outside the support polygon for "
            f"{zmp_long[i]:.3f} s (limit {tol.zmp_s:g} s; {1e3 * zmp_out[i]:.1f} mm now)"
        )

    def dcm_reason(i: int) -> str:
        if not np.isfinite(dcm_out[i]):
            return "COM not above its support: no divergent component of motion"
        return (
            f"divergent component of motion {dcm_out[i]:.3f} m outside both feet's boxes "
            f"(limit {tol.dcm_m:g} m)"
        )

    checks = {
        "fallback_exhausted": Check(
            exhausted,
            lambda i: "no plan left (status fallback_exhausted)",
            {"ticks": int(exhausted.sum()), "limit_ticks": 0},
        ),
        "failed_solves": Check(
            failed > tol.failed_solves_s + 1e-9,
            lambda i: f"no fresh plan for {failed[i]:.3f} s (limit {tol.failed_solves_s:g} s)",
            {"longest_s": _worst(failed), "limit_s": tol.failed_solves_s},
        ),
        "zmp": Check(
            (zmp_long > tol.zmp_s + 1e-9) | ~np.isfinite(zmp_out),
            zmp_reason,
            {
                "worst_m": _worst(finite_zmp),
                "undefined_ticks": int(zmp_out.size - finite_zmp.size),
                "longest_beyond_s": _worst(zmp_long),
                "limit_m": tol.zmp_m,
                "limit_s": tol.zmp_s,
            },
        ),
        "com_height": Check(
            ~((height >= low) & (height <= high)),
            lambda i: f"COM {height[i]:.3f} m above its support (band [{low:g}, {high:g}] m)",
            {
                "min_m": float(np.min(height[np.isfinite(height)], initial=np.inf)),
                "max_m": float(np.max(height[np.isfinite(height)], initial=-np.inf)),
                "undefined_ticks": int(np.count_nonzero(~np.isfinite(height))),
                "band_m": [low, high],
            },
        ),
        "dcm": Check(
            ~(dcm_out <= tol.dcm_m),
            dcm_reason,
            {
                "worst_m": _worst(dcm_out[np.isfinite(dcm_out)]),
                "undefined_ticks": int(np.count_nonzero(~np.isfinite(dcm_out))),
                "limit_m": tol.dcm_m,
            },
        ),
    }
    if foot_distance is not None:
        feet = feet_beyond(log, foot_distance)
        checks["feet_distance"] = Check(
            ~(feet <= tol.feet_distance_m),
            lambda i: (
                f"feet {1e3 * feet[i]:.1f} mm beyond their distance limits in double support "
                f"(limit {1e3 * tol.feet_distance_m:g} mm)"
            ),
            {"worst_m": _worst(feet), "limit_m": tol.feet_distance_m},
        )
    return checks


def fall_verdict(
    log: Columns,
    *,
    gravity: float = 9.81,
    foot_distance: Sequence[Interval] | None = None,
    since: float = -np.inf,
    tolerances: FallTolerances = FALL_TOLERANCES,
) -> Verdict:
    """Apply the fall criterion (module docstring) to a log.

    Args:
        log: The run's log (a ``TrajectoryLog``, or one read back from ``trajectory.csv``).
        gravity: [m/s^2], for eq. 2 and the pendulum's omega.
        foot_distance: ``((min, max) along x, (min, max) along y)`` of left minus right foot [m];
            ``None`` skips that check.
        since: Only ticks from this time [s] on count (a push recovery: the push time).
        tolerances: The limits.

    Returns:
        The verdict: the earliest failing tick's check, its time and a one-line reason.
    """
    t = np.asarray(log["t"])
    if t.size == 0:
        return COMPLETED
    counted = t >= since - 1e-12
    first, found = t.size, ""
    checks = fall_checks(log, gravity=gravity, foot_distance=foot_distance, tolerances=tolerances)
    for name, check in checks.items():
        hits = np.flatnonzero(check.failed & counted)
        if hits.size and hits[0] < first:
            first, found = int(hits[0]), name
    if not found:
        return COMPLETED
    return Verdict("fell", found, float(t[first]), checks[found].describe(first))


def run_verdict(log: Columns, scenario: Any, *, since: float = -np.inf) -> Verdict:
    """:func:`fall_verdict` with the gravity, foot-distance limits and tolerances of ``scenario``."""
    config = scenario.generator
    return fall_verdict(
        log,
        gravity=config.gravity,
        foot_distance=config.bounds.foot_distance,
        since=since,
        tolerances=tolerances_for(scenario),
    )


def worst_values(log: Columns, scenario: Any) -> dict[str, dict[str, Any]]:
    """Per check, its worst values over the run and its limits (``fall_checks`` in ``summary.json``)."""
    config = scenario.generator
    checks = fall_checks(
        log,
        gravity=config.gravity,
        foot_distance=config.bounds.foot_distance,
        tolerances=tolerances_for(scenario),
    )
    return {name: check.worst for name, check in checks.items()}


class FallMonitor:
    """A ``stop`` callback for :func:`vhwalkgen.sim.run.simulate`: ``True`` once the run has fallen.

    It applies :func:`run_verdict` every ``every`` ticks to the rows since its last look (and
    enough rows before them for the stretches of failed solves and of the ZMP out), so a run is
    stopped at most ``every`` ticks after its fall; the verdict of the cut log is the full run's.

    Args:
        scenario: The run's scenario (gravity, foot-distance limits, tick).
        since: Ticks before this time [s] do not count.
        every: Ticks between looks.
    """

    def __init__(self, scenario: Any, *, since: float = -np.inf, every: int = 20) -> None:
        self.scenario = scenario
        self.since = since
        self.every = every
        self._checked = 0
        longest = max(FALL_TOLERANCES.failed_solves_s, FALL_TOLERANCES.zmp_s)
        self._history = int(np.ceil(longest / scenario.tick)) + 2

    def __call__(self, i: int, log: Columns) -> bool:
        """Whether to stop after tick ``i``."""
        if (i + 1) % self.every:
            return False
        rows = slice(max(0, self._checked - self._history), i + 1)
        self._checked = i + 1
        window = _Rows(log, rows)
        return run_verdict(window, self.scenario, since=self.since).fell


class _Rows:
    """Some rows of a log, column by column."""

    def __init__(self, log: Columns, rows: slice) -> None:
        self._log, self._rows = log, rows

    def __getitem__(self, name: str) -> NDArray[Any]:
        return self._log[name][self._rows]


def zmp_excursion(log: Columns, tick: int | None = None, *, hull: bool = False) -> np.ndarray:
    """``(ticks,)`` distance [m] by which the logged ZMP leaves its logged box (0 inside).

    The offset from the support centre is measured in the box's frame (turned by ``support_yaw``).
    With ``tick``, only that row (a ``(1,)`` array). With ``hull`` (the generator's
    ``Bounds.double_support == "hull"``), a double-support row's region is the convex hull of the
    two logged feet's boxes, each turned by its foot's logged yaw, and the excursion the largest
    distance beyond one of its edges (:func:`vhwalkgen.mpc.hull.support_rows`, the generator's rows).
    """
    rows = slice(None) if tick is None else slice(tick, tick + 1)

    def column(name: str) -> np.ndarray:
        return np.asarray(log[name][rows])

    offset = in_frame(
        column("support_yaw"), column("zmp_x") - column("support_x"), column("zmp_y") - column("support_y")
    )
    out = np.zeros(offset.shape[1])
    for axis, along in zip("xy", offset, strict=True):
        high, low = column(f"zmp_{axis}_max"), column(f"zmp_{axis}_min")
        out = np.maximum(out, np.maximum(along - high, low - along))
    if hull:
        from vhwalkgen.footsteps.support import Support
        from vhwalkgen.mpc.hull import RegionCache

        double = np.flatnonzero(np.asarray(column("support")).astype(str) == "double")
        zmp = np.stack([column("zmp_x"), column("zmp_y")], axis=1)
        feet = np.stack([[column(f"{side}_{a}") for a in "xy"] for side in ("left", "right")])  # (2, 2, T)
        yaw = np.stack([np.nan_to_num(column(f"{side}_yaw")) for side in ("left", "right")])  # (2, T)
        caches: dict[tuple[float, ...], RegionCache] = {}
        for i in double:
            box = (float(column("zmp_x_min")[i]), float(column("zmp_x_max")[i]))
            box_y = (float(column("zmp_y_min")[i]), float(column("zmp_y_max")[i]))
            cache = caches.setdefault((*box, *box_y), RegionCache((box, box_y)))
            nx, ny, wl, wr, h, on = cache.rows(Support.DOUBLE, feet[:, :, i], yaw[:, i])
            centre = wl[:, None] * feet[0, :, i] + wr[:, None] * feet[1, :, i]  # (R, 2)
            beyond = nx * (zmp[i, 0] - centre[:, 0]) + ny * (zmp[i, 1] - centre[:, 1]) - h
            out[i] = float(np.max(np.where(on != 0.0, beyond, -np.inf)))
    return np.maximum(out, 0.0)


def excursion_stats(excursion: np.ndarray, tick: float, tolerance: float = 1e-3) -> dict[str, float]:
    """Worst excursion [m], ticks and time beyond ``tolerance`` [m], and the longest such stretch [s]."""
    out = excursion > tolerance
    longest = run = 0
    for flag in out:
        run = run + 1 if flag else 0
        longest = max(longest, run)
    return {
        "worst_m": float(excursion.max(initial=0.0)),
        "tolerance_m": tolerance,
        "ticks_out": int(out.sum()),
        "fraction_out": float(out.mean()) if out.size else 0.0,
        "time_out_s": float(out.sum() * tick),
        "longest_out_s": float(longest * tick),
    }
