r"""Online step timing: the swing foot's landing time as a decision, updated every tick from the DCM.

The MPC of the paper adapts where a foot lands (and the COM height) but not when: its phase
sequence is the plan's. After a push just after lift-off a whole swing lies ahead, and the
divergent component of motion (DCM) :math:`\xi = c + \dot c / \omega` runs away from the stance
foot as :math:`e^{\omega t}` until the landing. Landing earlier stops that.

**The rule** (:class:`StepTiming`, after Khadiv et al. 2020, "Walking control based on step
timing adaptation", reduced to a one-dimensional search). Every tick of a single support, with
the stance foot ``f`` (where it stands), the measured DCM :math:`\xi_0` (:math:`\omega` of the
nominal height), and the ZMP at the stance foot for the rest of the swing, the DCM at a landing
time T is :math:`\xi(T) = f + (\xi_0 - f)\, e^{\omega (T - t)}`. For each candidate T on the
tick grid within ``[start + min_single_support, start + max_single_support]`` (and at least
``freeze`` ahead), the landing u that minimises

.. math::
    |u - u_{nom}|^2 + w_b\, |\xi(T) - u - b_{nom}|^2 + w_t\, (T - T_{nom})^2

is found per axis in closed form, clipped to the landings the foot-distance limits allow
(``u_nom``: the plan's step from the stance foot; ``b_nom``: the plan's DCM offset from the
landing foot at the nominal landing time :math:`T_{nom}`, from
:meth:`~vhwalkgen.footsteps.plan.FootstepPlan.capture_point`; ``w_b = offset_weight``,
``w_t = time_weight``), and the T of least cost is kept. On the plan's own DCM the cost is zero at
the nominal time with the nominal landing, so an unpushed walk keeps its timing; a push that the
landing position cannot absorb (the step would exceed its limits) brings the landing forward.
A deviation sideways towards the stance foot, where the swing foot may not land (the
foot-distance limits keep the feet from crossing), is left out with ``keep_schedule``: no landing
time helps it, since the double support after the landing reaches no further than the stance
foot's box and the stance foot steps on its planned time anyway. With ``hold_stance`` it lands
the swing foot as late as the schedule allows instead (unless the rest of the deviation wants an
earlier landing than the plan's): the stance foot's box then holds the ZMP on its edge longer,
and the double support, in which the generator's ZMP box moves on towards the landed foot, is
shorter. Without ``keep_schedule`` an earlier landing brings that step earlier too, and it counts.
With ``keep_schedule`` a later step's nominal landing is the schedule's (after a retime that
shifted it, a late landing's shortest double support, the step aims back at the schedule);
without it, the schedule's single support from the step's own lift-off (every later step keeps
the shift, as :meth:`FootstepPlan.retimed` made it).
The landing *position* stays the generator's (the QCQP adapts it to the new phase structure);
only the time is taken from this rule. A change smaller than ``threshold`` is not applied (no
replanning for a few milliseconds), and in the last ``freeze`` seconds of a swing the time is
kept (a landing does not move under a foot about to touch down).

The controller (:class:`~vhwalkgen.sim.controller.WalkingController`) applies a new landing time
with :meth:`FootstepPlan.retimed`: the single support ends then, and with ``keep_schedule`` the
following double support ends on its old time (later steps keep the gait's schedule; it lasts at
least ``min_double_support``), otherwise every later phase shifts. With ``follow_landings`` a step
that lands off its reference moves the plan's later steps by the same offset
(:meth:`FootstepPlan.followed`): the walk carries on from where the push left it instead of
stepping back to the old footholds (docs/push-recovery.md measures why it matters).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vhwalkgen import _validate as v
from vhwalkgen.errors import ConfigError
from vhwalkgen.footsteps.plan import FootstepPlan
from vhwalkgen.footsteps.support import LEFT, RIGHT, Support

__all__ = ["TimingSettings", "StepTiming"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class TimingSettings:
    """Online step-timing adaptation (the scenario's ``[timing]`` table).

    Attributes:
        adapt: Adapt the landing time of each swing online (off: the plan's timing, as before).
        min_single_support: Shortest single support [s] (earliest landing after lift-off).
        max_single_support: Longest single support [s].
        min_double_support: Shortest double support after an adapted landing [s].
        keep_schedule: The double support after an adapted landing ends on its planned time, so
            later steps keep the schedule; ``False`` shifts every later phase by the change.
        freeze: In the last ``freeze`` seconds before the landing the time is kept, and a new
            landing is at least this far ahead [s].
        threshold: Smallest change of the landing time that is applied [s].
        deadband: DCM deviations from the plan's up to this size are left to the ZMP and the
            landing position [m] (tracking errors of an unpushed walk do not move its steps).
        follow_landings: When a step lands off its reference, the plan's later steps move by the
            same offset (the walk carries on from where it is instead of stepping back to the old
            path, as the online planner's ``follow_landings`` does for a joystick walk).
        hold_stance: With ``keep_schedule``, a deviation towards the stance foot (which the swing
            foot cannot step under) lands the swing foot as late as the schedule allows (its
            double support ``min_double_support`` long), unless the rest of the deviation wants
            it earlier than the plan's time: the stance foot's box holds that deviation longer.
        time_weight: Weight of the landing time's deviation from the plan's [1/s^2].
        offset_weight: Weight of the DCM offset's deviation at landing [1/m^2] (the landing
            position's deviation weighs 1 per m^2).
    """

    adapt: bool = False
    min_single_support: float = 0.4
    max_single_support: float = 1.0
    min_double_support: float = 0.1
    keep_schedule: bool = True
    freeze: float = 0.1
    threshold: float = 0.01
    deadband: float = 0.03
    follow_landings: bool = True
    hold_stance: bool = True
    time_weight: float = 0.1
    offset_weight: float = 10.0

    def __post_init__(self) -> None:
        for flag in ("adapt", "keep_schedule", "follow_landings", "hold_stance"):
            if not isinstance(getattr(self, flag), bool):
                raise ConfigError(f"timing.{flag}", getattr(self, flag), "true or false")
        v.real("timing.min_single_support", self.min_single_support, minimum=0.0, exclusive=True)
        v.real("timing.max_single_support", self.max_single_support, minimum=self.min_single_support)
        v.real("timing.min_double_support", self.min_double_support, minimum=0.0, exclusive=True)
        v.real("timing.freeze", self.freeze, minimum=0.0)
        v.real("timing.threshold", self.threshold, minimum=0.0)
        v.real("timing.deadband", self.deadband, minimum=0.0)
        v.real("timing.time_weight", self.time_weight, minimum=0.0)
        v.real("timing.offset_weight", self.offset_weight, minimum=0.0)

    def to_dict(self) -> dict[str, Any]:
        """The ``[timing]`` table."""
        return asdict(self)


class StepTiming:
    """Chooses each swing's landing time from the DCM (module docstring).

    Args:
        settings: The ``[timing]`` settings.
        schedule: The plan as given (its timing is the nominal one; its references give the
            nominal step and DCM offset), or, for an online planner whose plans change as the
            walk goes, a function that returns the plan with the gait's timing
            (:meth:`~vhwalkgen.footsteps.online.OnlineFootstepPlanner.nominal_plan`); its phases
            are then matched to the followed plan's by index (both are built from the planner's
            steps), or failing that by their start time.
        omega: Natural frequency of the nominal pendulum, sqrt(g / h) [1/s].
        tick: Control period [s]: candidate landing times lie on the tick grid.
        foot_distance: ``(2, 2)`` limits of left minus right foot along x and y [m].
    """

    def __init__(
        self,
        settings: TimingSettings,
        schedule: FootstepPlan | Callable[[], FootstepPlan],
        omega: float,
        tick: float,
        foot_distance: Any,
    ) -> None:
        self.settings = settings
        self.schedule = schedule
        self.omega = float(omega)
        self.tick = float(tick)
        self.foot_distance = np.asarray(foot_distance, dtype=float).reshape(2, 2)
        self._nominal: dict[Any, tuple[float, float, Array, Array]] = {}
        self.changes = 0  #: Landing times changed so far.

    def _targets(
        self, plan: FootstepPlan, index: int, stance: int, swing: int
    ) -> tuple[float, Array, Array] | None:
        """Nominal landing time [s], step from the stance foot ``(2,)`` and DCM offset ``(2,)`` [m].

        For single support ``index`` of ``plan``; ``None`` when the schedule has no such step.
        With ``keep_schedule`` the nominal landing is the schedule's; without it, the schedule's
        single support from the step's lift-off in ``plan`` (an earlier retime shifted the later
        steps, and the walk carries on from the shifted times rather than returning to the old ones).
        """
        phase = plan.phases[index]
        if isinstance(self.schedule, FootstepPlan):
            key: Any = index  # the followed plan is the schedule retimed: same phase indices
        else:  # an online plan: the step is its lift-off time and reference landing
            key = (round(phase.start, 9), *np.round(plan.phases[index + 1].feet[swing, :2], 9))
        found = self._nominal.get(key)
        if found is None:
            if isinstance(self.schedule, FootstepPlan):
                schedule, k = self.schedule, index
            else:
                schedule = self.schedule()
                matched = self._match(schedule, plan, index, swing)
                if matched is None:
                    return None
                k = matched
            phases = schedule.phases
            ours, after = phases[k], phases[k + 1]
            landing = after.feet[swing, :2]
            xi = schedule.capture_point(ours.end, self.omega, moving=True)
            found = (float(ours.start), float(ours.end), landing - ours.feet[stance, :2], xi - landing)
            self._nominal[key] = found
        start, end, step, offset = found
        if not self.settings.keep_schedule:
            end += phase.start - start
        return end, step, offset

    @staticmethod
    def _match(schedule: FootstepPlan, plan: FootstepPlan, index: int, swing: int) -> int | None:
        """The phase of ``schedule`` that is single support ``index`` of ``plan``, or ``None``.

        ``schedule`` is an online planner's plan with the gait's timing. Both are built from the
        planner's same steps, so a phase has the same index in both when the phases match in
        number, support and landing; a retime that shifted the later steps (``keep_schedule =
        false``, or a late landing's shortest double support) leaves their lift-off times apart.
        Otherwise the phase under way is matched by its lift-off time.
        """
        ours, theirs = schedule.phases, plan.phases
        if (
            len(ours) == len(theirs)
            and index + 1 < len(ours)
            and ours[index].support is theirs[index].support
            and np.allclose(ours[index + 1].feet[swing, :2], theirs[index + 1].feet[swing, :2], atol=1e-9)
        ):
            return index
        start = theirs[index].start
        k = int(schedule.phase_at(start + 1e-9))
        if ours[k].support is not theirs[index].support or abs(ours[k].start - start) > 1e-9:
            return None
        if k + 1 >= len(ours):
            return None
        return k

    def landing(
        self, t: float, state: Array, plan: FootstepPlan, index: int, stance_xy: Array
    ) -> float | None:
        """The landing time [s] for single support ``index`` of ``plan`` at ``t``; ``None``: keep it.

        Args:
            t: Now [s].
            state: ``(3, 3)`` COM state (rows x, y, z; columns position, velocity, acceleration).
            plan: The plan followed now (``schedule`` with earlier landings changed).
            index: The phase under way (a single support; same index in ``schedule``).
            stance_xy: ``(2,)`` where the stance foot stands [m].
        """
        s = self.settings
        phase = plan.phases[index]
        if phase.support is Support.DOUBLE or index + 1 >= len(plan.phases):
            return None
        if isinstance(self.schedule, FootstepPlan) and index >= len(self.schedule.phases) - 1:
            return None
        if t > phase.end - s.freeze - 1e-9:
            return None
        stance = LEFT if phase.support is Support.LEFT else RIGHT
        swing = 1 - stance
        targets = self._targets(plan, index, stance, swing)
        if targets is None:
            return None
        nominal_end, step, offset = targets
        tick = self.tick
        first = math.ceil((max(phase.start + s.min_single_support, t + s.freeze) - t) / tick - 1e-6)
        last = math.floor((phase.start + s.max_single_support - t) / tick + 1e-6)
        if last < first:
            return None
        ahead = tick * np.arange(first, last + 1, dtype=float)  # (K,) [s] from now
        f = np.asarray(stance_xy, dtype=float)
        omega = self.omega
        # The plan's DCM now (the pendulum with its ZMP on the stance foot reaches f + step +
        # offset at the nominal landing) and the measured one's deviation, less the dead band.
        target = step + offset
        deviation = state[:2, 0] + state[:2, 1] / omega - (f + target * math.exp(omega * (t - nominal_end)))
        deviation = np.sign(deviation) * np.maximum(np.abs(deviation) - s.deadband, 0.0)
        # Landings the foot-distance limits allow, relative to the stance foot (left minus right).
        low, high = self.foot_distance[:, 0], self.foot_distance[:, 1]
        reach_low, reach_high = (-high, -low) if swing == RIGHT else (low, high)
        latest = None
        if s.keep_schedule:
            # A deviation towards the stance foot's side of an axis on which the swing foot can
            # only land on the other side (sideways: the feet must not cross) is not the
            # landing's to absorb at any time: in the double support after it the ZMP reaches no
            # further than the stance foot's box, and the stance foot steps on its planned time
            # anyway, so an earlier landing does nothing for it (the pendulum limit of
            # docs/push-recovery.md). Without keep_schedule an earlier landing brings that step
            # earlier too (a quick step out), and the deviation counts.
            held = ((reach_high <= 0.0) & (deviation > 0.0)) | ((reach_low >= 0.0) & (deviation < 0.0))
            deviation = np.where(held, 0.0, deviation)
            if s.hold_stance and held.any():
                # ... but a later one keeps the ZMP on the stance box's edge longer: in the
                # double support the generator's ZMP box moves on towards the landed foot.
                end = min(
                    phase.start + s.max_single_support, plan.phases[index + 1].end - s.min_double_support
                )
                k = math.floor((end - t) / tick + 1e-6)
                if k >= first:
                    latest = float(round(t + tick * k, 9))
        window = (phase.start + s.min_single_support, phase.start + s.max_single_support)
        if (
            latest is None
            and not deviation.any()
            and abs(phase.end - nominal_end) < 1e-9
            and window[0] <= nominal_end <= window[1]
        ):
            return None  # on the plan's DCM at the plan's time: the cost's minimum is the plan's
        times = t + ahead
        # (K, 2): the DCM at each landing time beyond its nominal offset from the nominal landing
        error = target * (np.exp(omega * (times - nominal_end))[:, None] - 1.0)
        error += deviation * np.exp(omega * ahead)[:, None]
        wb = s.offset_weight
        move = np.clip(wb * error / (1.0 + wb), reach_low - step, reach_high - step)
        cost = (move**2 + wb * (error - move) ** 2).sum(axis=1) + s.time_weight * (times - nominal_end) ** 2
        best = float(round(times[int(np.argmin(cost))], 9))
        if latest is not None and best >= nominal_end - 0.5 * tick:
            best = max(best, latest)  # nothing else wants it earlier than the plan's time
        if abs(best - phase.end) < s.threshold - 1e-9:
            return None
        self.changes += 1
        return best
