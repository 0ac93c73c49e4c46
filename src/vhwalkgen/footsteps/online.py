"""Footsteps replanned online from a velocity command that arrives as it comes (a joystick).

:class:`OnlineFootstepPlanner` keeps the gait's timing fixed (landings every step period) and
places each step by the feed-forward rule of :mod:`vhwalkgen.footsteps.velocity` from the body
pose integrated under the latest command. A new command at time ``t`` replans every step that
lands after ``t`` (the swinging foot's reference landing too: the generator adapts it anyway);
nothing that has landed moves, so every phase that started before ``t`` is unchanged.

The planner always plans ``lookahead`` seconds beyond now, so the generator's horizon never sees
the walk end, and it forgets steps that landed more than ``history`` seconds ago, so its plans
stay the same size however long the walk: each :class:`FootstepPlan` it returns starts at the
double support after the last forgotten step.

With online step-timing adaptation (:mod:`vhwalkgen.sim.timing`) the controller moves the landing
of the swing under way with :meth:`OnlineFootstepPlanner.retime`: that step keeps its position and
lands then, its double support ends on its planned time (or later ones shift, as
:meth:`FootstepPlan.retimed` does), and a later command keeps the new timing of the step in the air.
:meth:`OnlineFootstepPlanner.nominal_plan` is the plan with the gait's timing, from which the
timing rule takes the step and DCM offset the gait meant.

Typical use, with :class:`~vhwalkgen.sim.controller.WalkingController` (which asks the planner for
its plan every tick)::

    planner = OnlineFootstepPlanner(terrain)
    controller = WalkingController(generator, planner, ...)
    ...
    planner.command(t, forward=0.3, lateral=0.0, yaw_rate=0.2)   # whenever the joystick moves
    outcome = controller.tick(t, state)
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from vhwalkgen import _validate as v
from vhwalkgen.errors import ConfigError
from vhwalkgen.footsteps.plan import Footstep, FootstepPlan, check_gait
from vhwalkgen.footsteps.support import FOOT_NAMES, LEFT, RIGHT
from vhwalkgen.footsteps.velocity import advance_pose, check_yaw_rate, initial_feet, place_footstep
from vhwalkgen.terrain.base import Terrain

__all__ = ["OnlineFootstepPlanner", "Gait"]


@dataclass(frozen=True)
class Gait:
    """Timing and width of the steps an online planner places.

    Attributes:
        step_width: Lateral distance between the feet [m].
        single_support: [s].
        double_support: [s].
        initial_double_support: Standing time before the first step [s].
        first_swing: ``"left"`` or ``"right"``.
    """

    step_width: float = 0.2
    single_support: float = 0.8
    double_support: float = 0.2
    initial_double_support: float = 1.0
    first_swing: str = "left"

    def __post_init__(self) -> None:
        check_gait("gait", self)

    @classmethod
    def of(cls, source: Any) -> Gait:
        """The gait of ``source``, anything with these five fields (a ``VelocityCommand``, say)."""
        return cls(**{f.name: getattr(source, f.name) for f in dataclasses.fields(cls)})

    @property
    def period(self) -> float:
        """Step period [s]."""
        return self.single_support + self.double_support


@dataclass(frozen=True)
class _PlannedStep:
    step: Footstep
    landing: float  # [s]


class OnlineFootstepPlanner:
    """Footstep plans from a velocity command that may change at any tick.

    Args:
        terrain: Terrain the feet stand on.
        gait: Step timing and width.
        start: ``(x, y)`` [m] of the body at time 0 (the feet stand half the width to each side).
        yaw: Heading at time 0 [rad].
        lookahead: How far beyond now steps are always planned [s]; keep it above the
            generator's horizon plus one step period.
        history: How long landed steps are kept in the plans [s] (enough for the COM reference
            filter, which looks about 1.5 s back).
        follow_landings: When told where a foot really landed (:meth:`landed`, which the
            controller calls), move the body by the landing's offset from its plan, so that a
            walk pushed off its path carries on from where it is, as a velocity command means,
            instead of walking back to the old path. ``False`` keeps the integrated path.
    """

    def __init__(
        self,
        terrain: Terrain,
        gait: Gait | None = None,
        *,
        start: Sequence[float] = (0.0, 0.0),
        yaw: float = 0.0,
        lookahead: float = 4.0,
        history: float = 3.0,
        follow_landings: bool = True,
    ) -> None:
        self.terrain = terrain
        self.gait = Gait() if gait is None else gait
        origin = v.array("planner.start", start, (2,))
        self.lookahead = v.real("planner.lookahead", lookahead, minimum=0.0, exclusive=True)
        self.history = v.real("planner.history", history, minimum=0.0)
        if not isinstance(follow_landings, bool):
            raise ConfigError("planner.follow_landings", follow_landings, "true or false")
        self.follow_landings = follow_landings
        #: Body pose (x, y, heading) at ``_anchor_time`` and the command since then.
        self._anchor_time = 0.0
        self._anchor = np.array([origin[0], origin[1], v.real("planner.yaw", yaw)])
        self._velocity = np.zeros(3)
        self._steps: list[_PlannedStep] = []
        # The stance the kept steps start from: feet after the last forgotten step.
        start_feet = np.array(initial_feet(self._anchor, self.gait.step_width))
        self._base_feet = start_feet[:, :2].copy()
        self._base_yaw = start_feet[:, 2].copy()
        self._base_start, self._base_double = 0.0, self.gait.initial_double_support
        self._plan: FootstepPlan | None = None
        self._forgotten = 0  # steps dropped from the front so far
        self._halted = False
        #: Lift-off time (rounded to 1 ns) -> (single support, double support, the nominal pair) [s]
        #: of a step whose landing was moved (:meth:`retime`); kept when the step is replanned.
        self._retimed: dict[float, tuple[float, float, float, float]] = {}
        self.replans = 0  #: Plans built so far (each command change or extension builds one).

    @property
    def velocity(self) -> np.ndarray:
        """``(3,)`` current command: forward [m/s], lateral [m/s], yaw rate [rad/s] (body frame)."""
        return self._velocity.copy()

    def command(self, t: float, forward: float, lateral: float = 0.0, yaw_rate: float = 0.0) -> None:
        """Walk at this body-frame velocity from time ``t`` [s] on (forward, lateral [m/s], [rad/s]).

        Steps landing after ``t`` are replanned at the next :meth:`plan`. Times must not go back.

        Raises:
            ConfigError: A value that is not finite, a yaw rate the gait cannot turn at, or ``t``
                before the previous command.
        """
        velocity = np.array(
            [
                v.real("command.forward", forward),
                v.real("command.lateral", lateral),
                v.real("command.yaw_rate", yaw_rate),
            ]
        )
        check_yaw_rate("command.yaw_rate", float(velocity[2]), self.gait.period)
        t = v.real("command.t", t, minimum=self._anchor_time)
        if self._halted:
            self._resume(t)
        elif np.array_equal(velocity, self._velocity):
            return
        self._anchor = advance_pose(self._anchor, self._velocity, t - self._anchor_time)
        self._anchor_time, self._velocity = t, velocity
        self._steps = [s for s in self._steps if s.landing <= t]
        self._plan = None

    @property
    def halted(self) -> bool:
        """Whether the walk has been told to stop (:meth:`halt`) and not resumed since."""
        return self._halted

    def halt(self, t: float) -> None:
        """Stop walking at time ``t`` [s]: the feet come together and stand.

        A foot in the air lands beside the standing one, then both feet stand (the plan ends in
        an endless double support).

        A later :meth:`command` resumes walking: the first foot lifts off one double support
        (``gait.double_support``) after the command, time for the weight to shift.
        """
        t = v.real("halt.t", t, minimum=self._anchor_time)
        if self._halted:
            return
        self._anchor = advance_pose(self._anchor, self._velocity, t - self._anchor_time)
        self._anchor_time, self._velocity = t, np.zeros(3)
        keep = [
            s for s in self._steps if s.landing - s.step.single_support <= t + 1e-9
        ]  # landed or in the air
        self._steps = keep
        if keep and keep[-1].landing > t + 1e-9:  # in the air: land beside the standing foot
            planned = keep[-1]
            side = FOOT_NAMES.index(planned.step.side)
            del self._steps[-1]
            sx, sy, yaw = self._foot(1 - side)
            toward = self.gait.step_width if side == LEFT else -self.gait.step_width
            x, y = sx - math.sin(yaw) * toward, sy + math.cos(yaw) * toward  # beside, same heading
            moved = dataclasses.replace(planned.step, x=x, y=y, yaw=yaw)
            self._steps.append(_PlannedStep(moved, planned.landing))
        self._halted = True
        self._plan = None

    def _resume(self, t: float) -> None:
        """Leave the halt: the standing double support ends one double support after ``t``."""
        gait = self.gait
        if self._steps:
            last = self._steps[-1]
            lift_off = max(t, last.landing) + gait.double_support
            longer = dataclasses.replace(last.step, double_support=lift_off - last.landing)
            self._steps[-1] = _PlannedStep(longer, last.landing)
        else:
            lift_off = max(t + gait.double_support, self._base_start + self._base_double)
            self._base_double = lift_off - self._base_start
        self._halted = False

    def retime(
        self, t: float, landing: float, *, keep_schedule: bool = True, min_double_support: float = 0.0
    ) -> None:
        """The step in the air at ``t`` [s] lands at ``landing`` [s] instead (step timing adaptation).

        Its position is kept. With ``keep_schedule`` its double support ends on its planned time
        (at least ``min_double_support`` [s] after the landing; otherwise the later steps shift by
        as much), without it every later step shifts by the change. Later steps are replanned at
        the next :meth:`plan`; a later :meth:`command` keeps this step's timing.

        Raises:
            ConfigError: No step is in the air at ``t``, or ``landing`` is not after its lift-off.
        """
        t = v.real("retime.t", t)
        airborne = [
            k for k, p in enumerate(self._steps) if p.landing - p.step.single_support <= t + 1e-9 < p.landing
        ]
        if not airborne:
            raise ConfigError("retime.t", t, "a time at which a foot is in the air")
        k = airborne[-1]
        planned = self._steps[k]
        lift_off = planned.landing - planned.step.single_support
        landing = v.real("retime.landing", landing, minimum=lift_off, exclusive=True)
        step = planned.step
        key = round(lift_off, 9)
        nominal = self._retimed.get(key, (0.0, 0.0, step.single_support, step.double_support))[2:]
        end = planned.landing + step.double_support  # the planned lift-off of the next step
        if keep_schedule:
            double = max(end - landing, min_double_support)
        else:
            double = step.double_support
        single = landing - lift_off
        self._retimed[key] = (single, double, *nominal)
        moved = dataclasses.replace(step, single_support=single, double_support=double)
        self._steps[k] = _PlannedStep(moved, landing)
        del self._steps[k + 1 :]  # replanned from the new times
        self._plan = None

    def nominal_plan(self) -> FootstepPlan:
        """The steps planned so far with the gait's timing (no :meth:`retime`), from the same start.

        Raises:
            ConfigError: Nothing planned yet (call :meth:`plan` first).
        """
        if self._plan is None and not self._steps:
            raise ConfigError("planner.nominal_plan", "no steps", "a plan built by plan() first")
        steps = []
        for planned in self._steps:
            step = planned.step
            found = self._retimed.get(round(planned.landing - step.single_support, 9))
            if found is not None:
                step = dataclasses.replace(step, single_support=found[2], double_support=found[3])
            steps.append(step)
        return self._build(steps)

    def landed(self, t: float, side: int, position: Sequence[float]) -> None:
        """Foot ``side`` (0 left, 1 right) has landed at ``position`` ``(x, y)`` [m] by time ``t`` [s].

        With ``follow_landings``, the body (and so every step still to land) moves by the
        landing's offset from the planned one; the next :meth:`plan` has the foot where it is.
        """
        if not self.follow_landings:
            return
        name = FOOT_NAMES[side]
        for k in range(len(self._steps) - 1, -1, -1):
            planned = self._steps[k]
            if planned.step.side == name and planned.landing <= t + 1e-9:
                break
        else:
            return  # not a step of this planner's memory (the initial stance, or forgotten)
        offset = np.asarray(position, dtype=float)[:2] - (planned.step.x, planned.step.y)
        if not np.all(np.isfinite(offset)) or float(np.max(np.abs(offset))) < 1e-12:
            return
        self._anchor[:2] += offset
        moved = dataclasses.replace(planned.step, x=float(position[0]), y=float(position[1]))
        self._steps[k] = _PlannedStep(moved, planned.landing)
        del self._steps[k + 1 :]  # later landings: replanned from the moved body
        self._plan = None

    def plan(self, t: float) -> FootstepPlan:
        """The plan to follow at ``t`` [s]; the same object until a command or the lookahead changes it."""
        gait = self.gait
        horizon_end = t + self.lookahead
        if self._plan is not None and (self._halted or self._last_landing() >= horizon_end):
            return self._plan
        # Plan further: landings every period, from the body pose under the current command.
        period = gait.period
        count = len(self._steps) + self._forgotten
        side = FOOT_NAMES.index(gait.first_swing) ^ (count % 2)
        if self._steps:
            last = self._steps[-1]
            landing = last.landing + last.step.double_support + gait.single_support
        else:
            landing = self._base_start + self._base_double + gait.single_support
        while not self._halted and landing < horizon_end + period:
            single, double = gait.single_support, gait.double_support
            retimed = self._retimed.get(round(landing - single, 9))
            if retimed is not None:  # a step in the air, replanned: it keeps its moved landing
                single, double = retimed[0], retimed[1]
                landing += single - gait.single_support
            pose = advance_pose(self._anchor, self._velocity, landing - self._anchor_time)
            standing = self._foot(1 - side)
            x, y, yaw = place_footstep(side, pose, self._velocity, period, gait.step_width, standing)
            step = Footstep(FOOT_NAMES[side], x, y, single, double, yaw)
            self._steps.append(_PlannedStep(step, landing))
            side, landing = 1 - side, landing + double + gait.single_support
        self._forget(t)
        self._plan = self._build([s.step for s in self._steps])
        self.replans += 1
        return self._plan

    def _build(self, steps: list[Footstep]) -> FootstepPlan:
        """The plan of ``steps`` from the stance after the last forgotten step."""
        return FootstepPlan.from_footsteps(
            steps,
            self.terrain,
            left=self._base_feet[LEFT],
            right=self._base_feet[RIGHT],
            initial_double_support=self._base_double,
            yaw=(float(self._base_yaw[LEFT]), float(self._base_yaw[RIGHT])),
            start=self._base_start,
        )

    def _foot(self, side: int) -> tuple[float, float, float]:
        """Where foot ``side`` stands after the steps planned so far: x [m], y [m], yaw [rad]."""
        name = FOOT_NAMES[side]
        for planned in reversed(self._steps):
            if planned.step.side == name:
                return planned.step.x, planned.step.y, planned.step.yaw
        return float(self._base_feet[side, 0]), float(self._base_feet[side, 1]), float(self._base_yaw[side])

    def _last_landing(self) -> float:
        return self._steps[-1].landing if self._steps else -np.inf

    def _forget(self, t: float) -> None:
        """Drop steps that landed before ``t - history``; the plan restarts after the last of them."""
        while len(self._steps) > 1 and self._steps[0].landing < t - self.history:
            old = self._steps.pop(0)
            side = FOOT_NAMES.index(old.step.side)
            self._base_feet[side] = (old.step.x, old.step.y)
            self._base_yaw[side] = old.step.yaw
            self._base_start, self._base_double = old.landing, old.step.double_support
            self._retimed.pop(round(old.landing - old.step.single_support, 9), None)
            self._forgotten += 1
