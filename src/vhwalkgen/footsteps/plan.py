"""Footstep plans: the timed sequence of support phases and the reference footholds.

A plan is a list of :class:`Phase` objects that tile time from 0 to infinity (the last phase is
a double support that never ends). Each phase holds the reference position and yaw of both feet:
a foot in contact stands where it is, and a swinging foot keeps the position it lifted off from
(its landing point is the position it has in the next phase). This matches the decision vector,
in which a foot's phase-k position is tied to phase k+1 only while it is in contact during phase k.

Yaw is fixed per phase (it is planned, not optimised), so the ZMP box of a sample is turned by
a known angle and its constraints stay bilinear: in single support the stance foot's yaw, in
double support the yaw of the support centre's blend of the two feet (:meth:`FootstepPlan.zmp_yaw`).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vhwalkgen import _validate as v
from vhwalkgen.errors import ConfigError
from vhwalkgen.footsteps import kernels as _kernels
from vhwalkgen.footsteps.support import FOOT_NAMES, LEFT, RIGHT, Support
from vhwalkgen.terrain.base import Terrain

__all__ = [
    "Phase",
    "FootstepPlan",
    "WalkCommand",
    "Footstep",
    "HorizonWindow",
    "FINAL_TRANSITION",
    "MAX_FOOT_YAW_DIFFERENCE",
    "wrap_angle",
    "mean_yaw",
]

#: Duration [s] over which the moving support centre returns to the midpoint after the last step.
FINAL_TRANSITION = 1.0
_SWITCH_TOLERANCE = 1e-9
#: Largest yaw difference between the two feet [rad] a plan accepts (beyond it the feet cross).
MAX_FOOT_YAW_DIFFERENCE = math.pi / 2

Array = NDArray[np.float64]


def wrap_angle(angle: Any) -> Any:
    """``angle`` [rad] wrapped into ``[-pi, pi)`` (arrays elementwise)."""
    return np.mod(np.asarray(angle, dtype=float) + np.pi, 2.0 * np.pi) - np.pi


def mean_yaw(left: Any, right: Any) -> Any:
    """Mean heading [rad] of a left and a right foot yaw, the short way round (arrays elementwise).

    The frame of the foot-distance limits and of the plans' crossed-feet check.
    """
    return right + 0.5 * wrap_angle(np.asarray(left) - right)


@dataclass(frozen=True)
class Phase:
    """One support phase.

    Attributes:
        support: Which feet are in contact.
        start: Start time [s].
        end: End time [s] (``inf`` for the final phase).
        feet: ``(2, 3)`` reference position of the left and right foot [m].
        yaw: ``(2,)`` yaw of the left and right foot [rad] (0: toes along +x).
    """

    support: Support
    start: float
    end: float
    feet: Array
    yaw: Array = field(default_factory=lambda: np.zeros(2))


@dataclass(frozen=True)
class Footstep:
    """One step of an explicit plan: foot ``side`` lands at ``(x, y)`` after swinging.

    Attributes:
        side: ``"left"`` or ``"right"``, the swinging foot.
        x: Landing x [m].
        y: Landing y [m].
        single_support: Swing duration [s] (the other foot supports).
        double_support: Double support after landing [s].
        yaw: Orientation of the landed foot [rad] (0: toes along +x).
    """

    side: str
    x: float
    y: float
    single_support: float = 0.8
    double_support: float = 0.2
    yaw: float = 0.0

    def __post_init__(self) -> None:
        if self.side not in FOOT_NAMES:
            raise ConfigError("footstep.side", self.side, '"left" or "right"')
        for name in ("x", "y"):
            v.real(f"footstep.{name}", getattr(self, name))
        v.real("footstep.single_support", self.single_support, minimum=0.0, exclusive=True)
        v.real("footstep.double_support", self.double_support, minimum=0.0, exclusive=True)
        v.real("footstep.yaw", self.yaw)


def check_gait(table: str, gait: Any) -> None:
    """Check the gait fields shared by walk and velocity commands, naming them inside ``table``.

    ``step_width`` [m] and the ``single_support``, ``double_support`` and
    ``initial_double_support`` durations [s] must be > 0; ``first_swing`` is ``"left"`` or ``"right"``.
    """
    v.real(f"{table}.step_width", gait.step_width, minimum=0.0, exclusive=True)
    for name in ("single_support", "double_support", "initial_double_support"):
        v.real(f"{table}.{name}", getattr(gait, name), minimum=0.0, exclusive=True)
    if gait.first_swing not in FOOT_NAMES:
        raise ConfigError(f"{table}.first_swing", gait.first_swing, '"left" or "right"')


@dataclass(frozen=True)
class WalkCommand:
    """A straight walk: alternate steps of fixed length and width.

    Attributes:
        steps: Number of steps (each moves one foot), >= 0.
        step_length: Forward distance between consecutive footholds [m].
        step_width: Lateral distance between the feet [m].
        single_support: Duration of each single-support phase [s].
        double_support: Duration of each double-support phase between steps [s].
        initial_double_support: Standing time before the first step [s].
        first_swing: The foot that steps first (``"left"`` or ``"right"``).
        start_x: x of both feet at the start [m]; the feet stand at ``y = +-step_width/2``.
    """

    steps: int = 13
    step_length: float = 0.25
    step_width: float = 0.2
    single_support: float = 0.8
    double_support: float = 0.2
    initial_double_support: float = 1.0
    first_swing: str = "left"
    start_x: float = 0.0

    def __post_init__(self) -> None:
        v.integer("walk.steps", self.steps, minimum=0)
        v.real("walk.step_length", self.step_length)
        check_gait("walk", self)
        v.real("walk.start_x", self.start_x)

    def footsteps(self) -> list[Footstep]:
        """The steps of this walk."""
        out = []
        side = FOOT_NAMES.index(self.first_swing)
        for k in range(self.steps):
            x = self.start_x + (k + 1) * self.step_length
            y = self.step_width / 2 if side == LEFT else -self.step_width / 2
            out.append(Footstep(FOOT_NAMES[side], x, y, self.single_support, self.double_support))
            side = 1 - side
        return out


@dataclass(frozen=True)
class HorizonWindow:
    """The plan seen from one tick: M phases from the current one, sampled on the preview grid.

    Besides the N preview steps, a window samples the plan at K further times of the caller's
    (the generator's extra ZMP samples, the next control tick); with ``extra=()``, K = 0.
    The arrays that depend only on the first phase (``phase_index``, ``foot_reference``,
    ``foot_yaw``) are shared by every window of the plan with that first phase, and read-only.

    Attributes:
        phase_index: ``(M,)`` index in the plan of each window phase (the last ones may repeat
            the final phase of the plan).
        support: ``M`` support states.
        preview_phase: ``(N,)`` window phase of each preview step 1..N.
        foot_reference: ``(M, 2, 3)`` reference footholds [m].
        step_time: ``(N,)`` time of each preview step [s].
        foot_yaw: ``(M, 2)`` yaw of the left and right foot in each window phase [rad].
        times: ``(N + K,)`` the preview step times, then the further sample times [s]
            (``step_time`` and ``sample_time`` are its two parts).
        sample_time: ``(K,)`` the further sample times [s].
        sample_phase: ``(K,)`` window phase of each further sample time (``M - 1`` for a time
            beyond the window's last phase).
        centre_weights: ``(N + K, 2)`` :meth:`FootstepPlan.centre_weights` at ``times``.
        zmp_yaw: ``(N + K,)`` :meth:`FootstepPlan.zmp_yaw` at ``times`` [rad]; ``None`` when
            the plan does not turn.
    """

    phase_index: NDArray[np.int64]
    support: tuple[Support, ...]
    preview_phase: NDArray[np.int64]
    foot_reference: Array
    step_time: Array
    foot_yaw: Array
    times: Array
    sample_time: Array
    sample_phase: NDArray[np.int64]
    centre_weights: Array
    zmp_yaw: Array | None


@dataclass(frozen=True)
class _WindowPhases:
    """What a window takes from the plan's phases alone, given its first phase (read-only arrays)."""

    index: NDArray[np.int64]
    support: tuple[Support, ...]
    foot_reference: Array
    foot_yaw: Array


@dataclass(frozen=True)
class FootstepPlan:
    """A timed phase sequence with reference footholds on a terrain.

    Build one with :meth:`walk` or :meth:`from_footsteps`.

    Attributes:
        phases: The phases, in time order, tiling ``[0, inf)``.
    """

    phases: tuple[Phase, ...]
    _starts: Array = field(init=False, repr=False, compare=False)
    _durations: Array = field(init=False, repr=False, compare=False)
    _feet: Array = field(init=False, repr=False, compare=False)
    _yaw: Array = field(init=False, repr=False, compare=False)
    _w_fixed: Array = field(init=False, repr=False, compare=False)
    _moving_rows: Array = field(init=False, repr=False, compare=False)
    _yaw_right: Array = field(init=False, repr=False, compare=False)
    _yaw_turn: Array = field(init=False, repr=False, compare=False)
    _turns: bool = field(init=False, repr=False, compare=False)
    _windows: dict[tuple[int, int], _WindowPhases] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not self.phases or not math.isinf(self.phases[-1].end):
            raise ConfigError("plan.phases", len(self.phases), "phases ending with an endless double support")
        object.__setattr__(self, "_starts", np.array([p.start for p in self.phases]))
        ends = np.array([p.end for p in self.phases])
        object.__setattr__(
            self, "_durations", np.where(np.isfinite(ends), ends - self._starts, FINAL_TRANSITION)
        )
        object.__setattr__(self, "_feet", np.stack([p.feet for p in self.phases]))
        object.__setattr__(self, "_yaw", np.stack([np.asarray(p.yaw, dtype=float) for p in self.phases]))
        fixed = np.array([p.support.centre_weights for p in self.phases])
        before = np.vstack([[0.5, 0.5], fixed[:-1]])
        after = np.vstack([fixed[1:], [0.5, 0.5]])
        double = np.array([p.support is Support.DOUBLE for p in self.phases])[:, None]
        object.__setattr__(self, "_w_fixed", fixed)
        # Per phase: start [s], duration [s], (2,) weights at its start, (2,) weights at its end
        # (the moving centre), so that sampling it takes one fancy index.
        weights = (np.where(double, before, fixed), np.where(double, after, fixed))
        object.__setattr__(self, "_moving_rows", np.column_stack([self._starts, self._durations, *weights]))
        # zmp_yaw = right foot's yaw + left weight * the right-to-left turn, per phase [rad].
        object.__setattr__(self, "_yaw_right", self._yaw[:, RIGHT].copy())
        object.__setattr__(self, "_yaw_turn", wrap_angle(self._yaw[:, LEFT] - self._yaw[:, RIGHT]))
        object.__setattr__(self, "_turns", bool(np.any(self._yaw != 0.0)))
        object.__setattr__(self, "_windows", {})

    @classmethod
    def from_footsteps(
        cls,
        footsteps: Sequence[Footstep],
        terrain: Terrain,
        *,
        left: Sequence[float] = (0.0, 0.1),
        right: Sequence[float] = (0.0, -0.1),
        initial_double_support: float = 1.0,
        yaw: float | Sequence[float] = 0.0,
        start: float = 0.0,
    ) -> FootstepPlan:
        """A plan from explicit steps, starting in double support with the feet at ``left``, ``right``.

        The feet start with orientation ``yaw`` [rad] (one angle for both, or left and right);
        each step sets its foot's yaw. The first double support begins at ``start`` [s] (a plan
        that continues an earlier one; times before it belong to the first phase).

        Raises:
            ConfigError: A step whose feet would cross (the left foot not on the left of the right
                foot, seen in the frame of their mean yaw), feet turned more than
                ``MAX_FOOT_YAW_DIFFERENCE`` apart, or two steps in a row with the same foot.
        """
        feet = np.zeros((2, 3))
        feet[LEFT, :2] = v.array("plan.left", left, (2,))
        feet[RIGHT, :2] = v.array("plan.right", right, (2,))
        feet[:, 2] = terrain.height(feet[:, 0], feet[:, 1])
        if np.ndim(yaw) == 0:
            yaws = np.full(2, v.real("plan.yaw", yaw))
        else:
            yaws = v.array("plan.yaw", yaw, (2,)).copy()
        v.real("plan.initial_double_support", initial_double_support, minimum=0.0, exclusive=True)
        begin = v.real("plan.start", start)
        _check_stance("plan.left", (left, right), feet, yaws)
        t = begin + float(initial_double_support)
        phases = [Phase(Support.DOUBLE, begin, t, feet.copy(), yaws.copy())]
        previous = None
        for k, step in enumerate(footsteps):
            side = FOOT_NAMES.index(step.side)
            if previous == side:
                raise ConfigError(
                    f"footsteps[{k}].side", step.side, "alternating feet (the other foot stepped last)"
                )
            previous = side
            stance = Support.RIGHT if side == LEFT else Support.LEFT
            phases.append(Phase(stance, t, t + step.single_support, feet.copy(), yaws.copy()))
            t += step.single_support
            feet[side] = (step.x, step.y, float(terrain.height(step.x, step.y)))
            yaws[side] = step.yaw
            _check_stance(f"footsteps[{k}]", (step.side, step.x, step.y, step.yaw), feet, yaws)
            end = t + step.double_support if k + 1 < len(footsteps) else math.inf
            phases.append(Phase(Support.DOUBLE, t, end, feet.copy(), yaws.copy()))
            t = end
        if not footsteps:
            phases[0] = Phase(Support.DOUBLE, begin, math.inf, feet.copy(), yaws.copy())
        return cls(tuple(phases))

    @classmethod
    def walk(cls, command: WalkCommand, terrain: Terrain) -> FootstepPlan:
        """A straight walk along x."""
        half = command.step_width / 2
        return cls.from_footsteps(
            command.footsteps(),
            terrain,
            left=(command.start_x, half),
            right=(command.start_x, -half),
            initial_double_support=command.initial_double_support,
        )

    def phase_at(self, t: float | Array) -> Any:
        """Index of the phase containing time ``t`` [s].

        ``start <= t < end``; a time within 1 ns of a switch belongs to the phase that starts there.
        """
        index = self._starts.searchsorted(np.asarray(t) + _SWITCH_TOLERANCE, side="right") - 1
        return np.maximum(index, 0) if np.ndim(index) else max(int(index), 0)

    def centre_weights(self, t: float | Array, *, moving: bool = False) -> Array:
        """``(..., 2)`` weights of the left and right foot in the support centre at time ``t`` [s].

        Single support: the stance foot. Double support: the midpoint (the paper, eq. 20), or with
        ``moving`` a point that travels at constant speed from the previous stance foot to the
        next one (from or to the midpoint at the start and end of the walk; the final transition
        takes ``FINAL_TRANSITION`` seconds). The moving centre is continuous in time.
        """
        times = np.asarray(t, dtype=float)
        return self._centre_weights_at(times, np.asarray(self.phase_at(times)), moving)

    def _centre_weights_at(self, times: Array, index: NDArray[np.intp], moving: bool) -> Array:
        """:meth:`centre_weights` at ``times`` [s], whose phases ``index`` are known (same shape)."""
        if not moving:
            return self._w_fixed[index]
        row = self._moving_rows[index]
        # minimum(maximum()): np.clip's result (durations are > 0 and finite), cheaper
        s = np.minimum(np.maximum((times - row[..., 0]) / row[..., 1], 0.0), 1.0)[..., None]
        return (1.0 - s) * row[..., 2:4] + s * row[..., 4:6]

    def centre(self, t: float | Array, *, moving: bool = False) -> Array:
        """``(..., 3)`` support centre [m] at ``t`` [s] from the plan's reference footholds."""
        times = np.asarray(t, dtype=float)
        found = self._sampled(times, moving, 0) if times.ndim == 1 else None
        if found is None:
            index = np.asarray(self.phase_at(times))
            weights = self._centre_weights_at(times, index, moving)
        else:  # (the pendulum reference samples thousands of times)
            index, weights = found
        return np.einsum("...s,...sa->...a", weights, self._feet[index])

    def _sampled(self, times: Array, moving: bool, first: int) -> tuple[NDArray[np.int64], Array] | None:
        """The phases of ``times`` ``(T,)`` [s] and the weights ``(T - first, 2)`` at ``times[first:]``.

        One compiled loop with the same numbers as :meth:`phase_at` and :meth:`centre_weights`;
        ``None`` with a time that is not finite (those two then answer).
        """
        if not np.isfinite(times).all():
            return None
        compiled = _kernels.load()
        times = np.ascontiguousarray(times)  # (the loop's one signature)
        index = np.empty(times.shape[0], dtype=np.int64)
        weights = np.empty((times.shape[0] - first, 2))
        starts, fixed, rows = self._starts, self._w_fixed, self._moving_rows
        compiled.sample_window(times, starts, _SWITCH_TOLERANCE, fixed, rows, moving, first, index, weights)
        return index, weights

    def zmp_yaw(self, t: float | Array, *, moving: bool = False) -> Array:
        """``(...)`` yaw [rad] of the ZMP box at ``t`` [s]: the support centre's blend of the foot yaws.

        Single support: the stance foot's yaw; double support: the right foot's yaw turned towards
        the left foot's by the left foot's centre weight (the two never differ by more than
        ``MAX_FOOT_YAW_DIFFERENCE``, so the blend is unambiguous). Same ``moving`` as
        :meth:`centre_weights`.
        """
        times = np.asarray(t, dtype=float)
        index = np.asarray(self.phase_at(times))
        return self._zmp_yaw_at(index, self._centre_weights_at(times, index, moving))

    def _zmp_yaw_at(self, index: NDArray[np.intp], weights: Array) -> Array:
        """:meth:`zmp_yaw` at times whose phases ``index`` and centre ``weights`` are known."""
        return self._yaw_right[index] + weights[..., LEFT] * self._yaw_turn[index]

    @property
    def turns(self) -> bool:
        """Whether any foot of the plan has a yaw other than 0."""
        return self._turns

    def capture_point(
        self, t: float, omega: float, *, moving: bool = True, span: float = 3.0, resolution: float = 0.01
    ) -> Array:
        r"""``(2,)`` DCM at time ``t`` [s] that keeps the COM bounded if the ZMP follows the plan's centre.

        :math:`\xi(t) = \omega \int_0^\infty e^{-\omega s}\, c(t + s)\, ds` for the linear
        inverted pendulum with natural frequency ``omega`` [1/s]; integrated over ``span`` [s] at
        ``resolution`` [s], the rest taken at the last centre, and normalised so that the weights
        sum to one.
        """
        s = np.arange(0.0, span + 0.5 * resolution, resolution)
        centre = self.centre(t + s, moving=moving)[:, :2]
        kernel = omega * np.exp(-omega * s)
        integral = np.trapezoid(kernel[:, None] * centre, s, axis=0)
        tail = np.exp(-omega * s[-1])
        # Normalised by the same quadrature of the kernel alone, so a constant centre is its own DCM
        # (the bare trapezoid rule overweights by ~(omega h)^2 / 12: 0.3 mm at x = 3 m).
        return (integral + tail * centre[-1]) / (np.trapezoid(kernel, s) + tail)

    def window(
        self,
        t: float,
        steps: int,
        dt: float,
        phases: int,
        *,
        extra: Sequence[float] = (),
        moving: bool = False,
    ) -> HorizonWindow:
        """The next ``phases`` phases from time ``t`` [s] and the phase of each preview step.

        The preview steps are at ``t + k dt`` [s], k = 1..``steps``; the window also samples the
        plan at ``t + extra`` [s] (offsets, any order), with the support centre's weights of
        :meth:`centre_weights` (``moving`` as there). One phase search serves every time.

        Raises:
            ConfigError: The preview reaches more phases than ``phases``.
        """
        # times[0] = t (the first phase), then the preview steps, then the extra samples
        times = t + _window_offsets(steps, float(dt), tuple(extra))
        found = self._sampled(times, moving, 1)
        if found is None:
            index = self.phase_at(times)
            weights = self._centre_weights_at(times[1:], index[1:], moving)
        else:
            index, weights = found
        first = int(index[0])
        relative = index - first
        preview = relative[1 : steps + 1]
        if preview[-1] >= phases:  # (non-decreasing)
            raise ConfigError(
                "phases", phases, f">= {int(preview[-1]) + 1} phases to cover this horizon at t={t:.3f} s"
            )
        own = self._window_phases(first, phases)
        sampled, sampled_index = times[1:], index[1:]
        return HorizonWindow(
            phase_index=own.index,
            support=own.support,
            preview_phase=preview,
            foot_reference=own.foot_reference,
            step_time=sampled[:steps],
            foot_yaw=own.foot_yaw,
            times=sampled,
            sample_time=sampled[steps:],
            sample_phase=np.minimum(relative[steps + 1 :], phases - 1),
            centre_weights=weights,
            zmp_yaw=self._zmp_yaw_at(sampled_index, weights) if self._turns else None,
        )

    def _window_phases(self, first: int, phases: int) -> _WindowPhases:
        """The window's phases from phase ``first`` on (computed once per first phase)."""
        key = (first, phases)
        own = self._windows.get(key)
        if own is None:
            index = np.minimum(first + np.arange(phases), len(self.phases) - 1)
            reference, yaw = self._feet[index], self._yaw[index]
            for a in (index, reference, yaw):
                a.setflags(write=False)
            support = tuple(self.phases[i].support for i in index.tolist())
            own = self._windows[key] = _WindowPhases(index, support, reference, yaw)
        return own

    def retimed(
        self, index: int, end: float, *, keep_schedule: bool = True, min_next: float = 0.0
    ) -> FootstepPlan:
        """A copy whose phase ``index`` ends at ``end`` [s] (an early or late landing); feet unchanged.

        The next phase starts at ``end``. With ``keep_schedule`` it keeps its own end, so every later
        phase keeps its times (a double support after an early landing lasts longer), unless that
        would leave it shorter than ``min_next`` [s]: then it lasts ``min_next`` and the later
        phases shift by as much. Without ``keep_schedule`` every later phase shifts by the change.
        The final endless phase stays endless.

        Raises:
            ConfigError: ``index`` is the final phase, or ``end`` is not after the phase's start.
        """
        phases = list(self.phases)
        if not 0 <= index < len(phases) - 1:
            raise ConfigError(
                "plan.retimed.index", index, f"a phase before the final one (0-{len(phases) - 2})"
            )
        phase, following = phases[index], phases[index + 1]
        if not (math.isfinite(end) and end > phase.start):
            raise ConfigError(
                "plan.retimed.end", end, f"a finite time after the phase's start ({phase.start:g} s)"
            )
        if keep_schedule:
            next_end = max(following.end, end + min_next)
        else:
            next_end = following.end + (end - phase.end)
        shift = 0.0 if math.isinf(following.end) else next_end - following.end
        phases[index] = dataclasses.replace(phase, end=float(end))
        phases[index + 1] = dataclasses.replace(following, start=float(end), end=float(next_end))
        if shift != 0.0:
            for k in range(index + 2, len(phases)):
                later = phases[k]
                phases[k] = dataclasses.replace(later, start=later.start + shift, end=later.end + shift)
        return FootstepPlan(tuple(phases))

    def followed(self, index: int, side: int, offset: Any, terrain: Terrain) -> FootstepPlan:
        """A copy in which the steps from phase ``index`` on move by ``offset`` ``(2,)`` [m].

        Foot ``side`` has just landed (phase ``index`` is the double support after its swing)
        ``offset`` away from its reference: its references from then on, and the other foot's
        from its next landing on, move by it (heights from ``terrain``). Phases before ``index``
        and all times are unchanged.
        """
        move = np.asarray(offset, dtype=float).reshape(2)
        phases = list(self.phases)
        other = 1 - side
        lifted = False
        for k in range(index, len(phases)):
            phase = phases[k]
            feet = phase.feet.copy()
            feet[side, :2] += move
            if lifted:
                feet[other, :2] += move
            if not phase.support.contact[other]:
                lifted = True  # its landing, in the next phase, is a moved step
            feet[:, 2] = terrain.height(feet[:, 0], feet[:, 1])
            phases[k] = dataclasses.replace(phase, feet=feet)
        return FootstepPlan(tuple(phases))

    @property
    def duration(self) -> float:
        """Start of the final (endless) phase [s]: when the last step has landed."""
        return self.phases[-1].start

    def to_dict(self) -> list[dict[str, Any]]:
        """Phases as plain data (for summaries): ``end`` is ``None`` for the final, endless phase.

        (Strict JSON has no infinity: a phase that never ends is written as ``null``.)
        """
        return [
            {
                "support": p.support.value,
                "start": p.start,
                "end": p.end if math.isfinite(p.end) else None,
                "left": p.feet[0].tolist(),
                "right": p.feet[1].tolist(),
                "left_yaw": float(p.yaw[0]),
                "right_yaw": float(p.yaw[1]),
            }
            for p in self.phases
        ]


@functools.lru_cache(maxsize=32)
def _window_offsets(steps: int, dt: float, extra: tuple[float, ...]) -> Array:
    """``(1 + steps + K,)`` offsets [s] from a window's time: 0, the preview steps, then ``extra``."""
    grid = dt * np.arange(1, steps + 1, dtype=np.float64)
    out = np.concatenate([[0.0], grid, np.asarray(extra, dtype=float).reshape(-1)])
    out.setflags(write=False)
    return out


def _check_stance(field_name: str, value: Any, feet: Array, yaws: Array) -> None:
    """Refuse feet that cross or are turned too far apart (``feet`` ``(2, 3)`` [m], ``yaws`` [rad])."""
    difference = float(wrap_angle(yaws[LEFT] - yaws[RIGHT]))
    if abs(difference) > MAX_FOOT_YAW_DIFFERENCE:
        raise ConfigError(
            field_name,
            value,
            f"feet turned at most {MAX_FOOT_YAW_DIFFERENCE:.4g} rad apart (here {difference:.4g} rad)",
        )
    mean = float(mean_yaw(yaws[LEFT], yaws[RIGHT]))
    offset = feet[LEFT, :2] - feet[RIGHT, :2]
    sideways = -math.sin(mean) * offset[0] + math.cos(mean) * offset[1]
    if sideways <= 0.0:
        raise ConfigError(
            field_name, value, "feet that do not cross (left foot on the left of the right foot)"
        )
