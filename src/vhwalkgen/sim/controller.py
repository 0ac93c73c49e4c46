"""The receding-horizon controller: every tick, sample the plan, solve, and keep the adapted feet.

Each tick (paper, Sec. III):

* the remaining footstep plan is sampled on the preview grid (N steps of dt from now);
* the committed feet are the feet of the current phase as the generator placed them earlier
  (a foot lands where the generator put it);
* the COM reference is the support centre of the previous tick's foot solution in x and y, and
  that centre's height plus the nominal COM height in z;
* the generator runs its capped SQP, hot-started from the previous tick's solution (its foot
  block shifted when a phase has ended);
* in a plan that turns, each ZMP sample's box is turned by the support's yaw and the foot
  distance limits hold in the feet's frame (:meth:`FootstepPlan.zmp_yaw`).

If a tick's solve fails, the previous plan is reused one tick later (its jerk at this time) and
the feet stay where they are; the status says so.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vhwalkgen.errors import ConfigError
from vhwalkgen.footsteps.online import OnlineFootstepPlanner
from vhwalkgen.footsteps.plan import FootstepPlan, HorizonWindow, wrap_angle
from vhwalkgen.footsteps.reference import PendulumComReference
from vhwalkgen.footsteps.support import LEFT, RIGHT, Support
from vhwalkgen.footsteps.swing import SwingProfile, swing_blend
from vhwalkgen.generator import GeneratorConfig, Plan, WalkingGenerator
from vhwalkgen.model.zmp import clamp_next_zmp, clamp_next_zmp_polygon
from vhwalkgen.mpc.horizon import HorizonInput
from vhwalkgen.mpc.hull import BOUND, NX, NY, ON, W_LEFT, W_RIGHT, RegionCache
from vhwalkgen.sim.mode import LoopMode
from vhwalkgen.sim.timing import StepTiming, TimingSettings
from vhwalkgen.sqp.status import SolveStatus

__all__ = ["WalkingController", "TickOutcome", "FALLBACK_SETTLE"]

#: Time constant [s] of the exhausted fallback, which only brings the COM acceleration to zero
#: (then, with ``clamp_next_zmp``, the ZMP is still kept in its box: a robot whose COM has left
#: its support cannot be saved without a new plan, and the status says so).
FALLBACK_SETTLE = 0.1

Array = NDArray[np.float64]


@dataclass(frozen=True)
class TickOutcome:
    """What one control tick decided.

    Attributes:
        jerk: ``(3,)`` jerk to apply over the tick [m/s^3].
        plan: The generator's plan (or the reused one, when ``fallback``).
        support: Support state now.
        support_centre: ``(3,)`` centre of the support region now [m].
        feet: ``(2, 3)`` left and right foot now [m] (a swinging foot: on its way to its landing).
        fallback: Whether this tick reused the previous plan.
        build_ms: Time to build the tick's problem [ms].
        jerk_correction: Largest change [m/s^3] that :func:`clamp_next_zmp` made to the planned
            jerk (0 when off or when the plan's next-tick ZMP was already inside).
        com_reference: ``(3,)`` the COM reference at this tick's time [m].
        consecutive_failures: Ticks in a row, this one included, whose solve failed.
        fallback_exhausted: The previous plan has run out (or failures exceeded
            ``max_fallback_ticks``): the jerk only settles the COM acceleration.
        solve_status: The status of this tick's own solve (also when ``fallback`` replaced it).
        support_yaw: Yaw of the ZMP box now [rad].
        feet_yaw: ``(2,)`` yaw of the left and right foot now [rad] (a swinging foot: turning
            towards its landing yaw).
        phase_end: End of the phase under way [s] as planned at this tick (in a single support:
            the swing foot's landing time, adapted when the timing is; ``inf`` standing for good).
    """

    jerk: Array
    plan: Plan
    support: Support
    support_centre: Array
    feet: Array
    fallback: bool
    build_ms: float
    jerk_correction: float = 0.0
    com_reference: Array | None = None
    consecutive_failures: int = 0
    fallback_exhausted: bool = False
    solve_status: SolveStatus | None = None
    support_yaw: float = 0.0
    feet_yaw: Array | None = None
    phase_end: float = float("nan")


class WalkingController:
    """Drives a :class:`WalkingGenerator` along a :class:`FootstepPlan`.

    Args:
        generator: The generator (its N, dt and M define the preview).
        plan: The footstep plan to follow, or an :class:`OnlineFootstepPlanner` asked for its
            plan at every tick (a velocity command that changes during the walk); see also
            :meth:`set_plan`.
        com_height: Nominal COM height above the support centre [m].
        moving_centre: Use the moving double-support centre (see
            :meth:`FootstepPlan.centre_weights`) for the ZMP box and the COM reference, and bound the
            ZMP at the generator's extra sample times (configure ``zmp_sample_times=(tick,)`` to
            keep the executed ZMP inside its box at every tick). ``False`` is the paper's loop.
        pendulum_reference: Track :class:`PendulumComReference` (a COM reference consistent with
            the pendulum dynamics of the plan) instead of the paper's support centre.
        tick: Control period [s].
        clamp_next_zmp: Clamp the jerk sent to the robot so that the ZMP at the next tick is in
            its box (:func:`vhwalkgen.model.zmp.clamp_next_zmp`).
        freeze_landing: In the last ``freeze_landing`` seconds of a swing, the landing position
            no longer adapts (a real swing leg cannot jump at the last moment) [s]; 0 for never.
        frozen_footholds: Hold every foothold at the plan's reference (no reactive stepping), for
            comparisons.
        max_fallback_ticks: Failed ticks in a row served by the previous plan before the fallback
            counts as exhausted (it is anyway once that plan's horizon has passed).
        swing_height: Apex of the logged swing foot above the higher foothold [m] (the default
            profile's ``height``; ignored when ``swing`` is given).
        swing: How the logged swing foot moves (:class:`~vhwalkgen.footsteps.swing.SwingProfile`:
            minimum-jerk lift, move and lower, the whole sole clear of the terrain); it does not
            affect the plan.
        timing: Online step-timing adaptation (:mod:`vhwalkgen.sim.timing`): each swing's landing
            time is chosen every tick from the DCM within the settings' bounds, and the plan is
            retimed (:meth:`FootstepPlan.retimed`; with an online planner, the planner's
            :meth:`~vhwalkgen.footsteps.online.OnlineFootstepPlanner.retime`, which keeps the new
            time through later commands). ``None`` or ``adapt = false``: the plan's timing. With a
            fixed plan, not with :meth:`set_plan`.
    """

    def __init__(
        self,
        generator: WalkingGenerator,
        plan: FootstepPlan | OnlineFootstepPlanner,
        com_height: float = 0.8,
        moving_centre: bool = False,
        pendulum_reference: bool = False,
        tick: float = 0.005,
        clamp_next_zmp: bool = False,
        freeze_landing: float = 0.0,
        frozen_footholds: bool = False,
        max_fallback_ticks: int = 100,
        swing_height: float = 0.05,
        swing: SwingProfile | None = None,
        timing: TimingSettings | None = None,
    ) -> None:
        self.max_fallback_ticks = max_fallback_ticks
        self.consecutive_failures = 0
        self.freeze_landing = freeze_landing
        self.frozen_footholds = frozen_footholds
        self.generator = generator
        self._tick_period = tick
        self.clamp_next_zmp = clamp_next_zmp
        self._moving_centre = moving_centre
        self.com_height = com_height
        self._pendulum_reference = pendulum_reference
        self.planner = plan if isinstance(plan, OnlineFootstepPlanner) else None
        if self.planner is not None:
            plan = self.planner.plan(0.0)
        assert isinstance(plan, FootstepPlan)
        self._use_plan(plan)
        self.swing = swing if swing is not None else SwingProfile(height=swing_height)
        self._apex_cache: tuple[tuple[float, ...], float] | None = None
        config = generator.config
        self._steps, self._dt, self._phases = config.steps, config.dt, config.phases
        self._terrain = config.terrain
        self._zmp_bounds, self._gravity = config.bounds.zmp, config.gravity
        self._hull, self._preview = config.bounds.hull, config.bounds.hull_preview
        self._regions = RegionCache(self._zmp_bounds)
        self._capture_omega = (
            None if config.capture_height is None else float(np.sqrt(config.gravity / config.capture_height))
        )
        # Each tick's window samples the plan at these offsets [s] from now, after the preview
        # steps: the generator's extra ZMP samples (moving centre only), now, and the next tick.
        self._samples = len(config.zmp_sample_times) if moving_centre else 0
        self._extra = (*config.zmp_sample_times[: self._samples], 0.0, tick)
        self._window: HorizonWindow | None = None
        self._plan: Plan | None = None
        self._plan_time = 0.0
        self._commit(plan.phases[0].feet[:, :2])
        self._window_start = -np.inf  # start time of the previous tick's first window phase
        # (plan, its phase at _window_start), kept until either changes
        self._window_first: tuple[FootstepPlan, int] | None = None
        self.timing: StepTiming | None = None
        if timing is not None and timing.adapt:
            bounds = config.bounds
            self.timing = StepTiming(
                timing,
                plan if self.planner is None else self.planner.nominal_plan,
                float(np.sqrt(config.gravity / com_height)),
                tick,
                (bounds.foot_distance_x, bounds.foot_distance_y),
            )

    @property
    def tick_period(self) -> float:
        """Control period [s] (fixed at construction: each window samples the next tick)."""
        return self._tick_period

    @property
    def moving_centre(self) -> bool:
        """Whether the double-support centre moves (fixed at construction, like the references)."""
        return self._moving_centre

    @classmethod
    def create(
        cls,
        config: GeneratorConfig,
        plan: FootstepPlan | OnlineFootstepPlanner,
        *,
        mode: LoopMode | None = None,
        com_height: float = 0.8,
        tick: float = 0.005,
        **options: Any,
    ) -> WalkingController:
        """A generator and its controller, set up for one of the two loops of docs/method.md.

        Args:
            config: The generator configuration (as given; the mode makes its own copy).
            plan: A footstep plan or an online planner.
            mode: Which loop (:class:`~vhwalkgen.sim.mode.LoopMode`): ``LoopMode.zmp_inside()``
                (the default: the ZMP kept inside its box at every tick) or ``LoopMode.paper()``.
            com_height: Nominal COM height above the support centre [m].
            tick: Control period [s].
            options: Further keyword arguments of the constructor (``freeze_landing``,
                ``frozen_footholds``, ``max_fallback_ticks``, ``swing_height``, ``swing``,
                ``timing``).
        """
        mode = mode or LoopMode.zmp_inside()
        switches: dict[str, Any] = mode.controller_switches()
        return cls(
            WalkingGenerator(mode.generator_config(config, tick)),
            plan,
            com_height,
            tick=tick,
            **switches,
            **options,
        )

    def _use_plan(self, plan: FootstepPlan) -> None:
        self.footsteps = plan
        self._turns = plan.turns
        self._pendulum = None
        if self._pendulum_reference:
            config = self.generator.config
            omega = float(np.sqrt(config.gravity / self.com_height))
            horizon = config.steps * config.dt
            self._pendulum = PendulumComReference(
                plan, omega, self.com_height, moving=self.moving_centre, until=plan.duration + horizon + 5.0
            )

    def set_plan(self, plan: FootstepPlan, t: float) -> None:
        """Follow ``plan`` from time ``t`` [s] on (a replanned walk).

        The phase under way at ``t`` must be the same in both plans (same support, start and end
        within 1 ns): a step in progress keeps its timing. Only a double support may change its end,
        and only to or from standing for good (an endless double support: a halt, or walking on
        after one), as long as both ends are still ahead. The feet, the committed feet and the hot
        start carry over; later phases may differ in every respect.

        Raises:
            ConfigError: The plans differ in the phase under way, or the timing is adapted online
                along a fixed plan (with an online planner, the planner retimes its own plans).
        """
        if self.timing is not None and self.planner is None:
            raise ConfigError("plan", "a replaced plan", "no replanning while the step timing adapts")
        old, new = self.footsteps.phases, plan.phases
        a, b = old[int(self.footsteps.phase_at(t))], new[int(plan.phase_at(t))]
        same_times = np.allclose([a.start, a.end], [b.start, b.end], rtol=0.0, atol=1e-9)  # inf == inf
        standing = (
            a.support is Support.DOUBLE
            and abs(a.start - b.start) <= 1e-9
            and (np.isinf(a.end) or np.isinf(b.end))
            and min(a.end, b.end) > t
        )
        if a.support is not b.support or not (same_times or standing):
            raise ConfigError(
                "plan",
                f"{b.support.value} phase {b.start:g}-{b.end:g} s at t={t:g} s",
                f"the phase under way in the current plan ({a.support.value} {a.start:g}-{a.end:g} s)",
            )
        self._use_plan(plan)

    def _window_at(self, t: float) -> HorizonWindow:
        """The plan's window at ``t`` [s], sampled at the preview steps and at ``_extra``."""
        return self.footsteps.window(
            t, self._steps, self._dt, self._phases, extra=self._extra, moving=self.moving_centre
        )

    def _commit(self, xy: Array) -> None:
        """Hold the feet at ``xy`` ``(2, 2)`` [m] during the current phase (and keep their height)."""
        self._committed = np.array(xy, dtype=float)
        height = self._terrain.height(self._committed[:, 0], self._committed[:, 1])
        self._committed_feet = np.column_stack([self._committed, height])  # (2, 3) [m]

    def _shift(self, window: HorizonWindow) -> tuple[int, Array | None]:
        """Phases elapsed since the previous window, and the previous feet re-indexed to this one.

        The feet are the previous plan's own ``(M, 2, 3)`` array when no phase has elapsed (not to
        be written to).
        """
        if self._window is None or self._plan is None:
            return 0, None
        # Matched by time, so that a replaced plan (other phase indices) shifts correctly.
        if self._window_first is None or self._window_first[0] is not self.footsteps:
            self._window_first = (self.footsteps, int(self.footsteps.phase_at(self._window_start)))
        shift = int(window.phase_index[0]) - self._window_first[1]
        if shift == 0:
            return 0, self._plan.feet
        index = np.minimum(np.arange(self._phases) + shift, self._phases - 1)
        return shift, self._plan.feet[index]

    def tick(self, t: float, state: Array) -> TickOutcome:
        """Plan at time ``t`` [s] from COM ``state`` ``(3, 3)`` and return the jerk to apply."""
        t0 = time.perf_counter()
        gen = self.generator
        window = self._window_at(t)
        shift, previous_feet = self._shift(window)
        if previous_feet is not None and shift > 0:
            self._commit(previous_feet[0, :, :2])
        if self.planner is not None:
            if shift > 0 and self._window is not None and window.support[0] is Support.DOUBLE:
                stance = self._window.support[0]  # the phase that just ended: a single support
                if stance is not Support.DOUBLE:
                    swing = RIGHT if stance is Support.LEFT else LEFT
                    self.planner.landed(t, swing, self._committed[swing])
            replanned = self.planner.plan(t)
            if replanned is not self.footsteps:
                self.set_plan(replanned, t)
                window = self._window_at(t)
                shift, previous_feet = self._shift(window)
        if self.timing is not None:
            if window.support[0] is not Support.DOUBLE:
                window, shift, previous_feet = self._adapt_timing(t, state, window, shift, previous_feet)
            elif (
                shift > 0
                and self.timing.settings.follow_landings
                and self._window is not None
                and self.planner is None  # a planner follows the landings itself (landed())
            ):
                window, shift, previous_feet = self._follow_landing(t, window, shift, previous_feet)
        feet_for_reference = previous_feet if previous_feet is not None else window.foot_reference
        first = int(window.phase_index[0])
        # The window's samples: the preview steps, the extra ZMP samples (K of them), now, next tick.
        steps, now = self._steps, self._steps + self._samples
        sample_phase = window.sample_phase[: self._samples]
        weights = window.centre_weights
        centre_weights = weights[:now] if self.moving_centre else None
        grid_weights, weights_now, weights_next = weights[:steps], weights[now], weights[now + 1]
        zmp_yaw = foot_yaw = None
        yaw_now = yaw_next = 0.0
        if window.zmp_yaw is not None:
            yaws = window.zmp_yaw
            zmp_yaw, yaw_now, yaw_next = yaws[:now], float(yaws[now]), float(yaws[now + 1])
            foot_yaw = window.foot_yaw
        capture_point = None
        if self._capture_omega is not None:
            capture_point = self.footsteps.capture_point(
                float(window.step_time[-1]), self._capture_omega, moving=self.moving_centre
            )
        if self._pendulum is not None:
            # The pendulum reference of the plan, moved by how far the adapted feet are from it.
            pendulum = self._pendulum(window.times)
            com_reference = pendulum[:steps]
            if previous_feet is not None:  # (otherwise the feet are the plan's: no move)
                moved = previous_feet - window.foot_reference  # (M, 2, 3)
                com_reference = com_reference + _weighted_feet(grid_weights, moved[window.preview_phase])
        else:
            com_reference = _weighted_feet(grid_weights, feet_for_reference[window.preview_phase])
            com_reference[:, 2] += self.com_height
        horizon = HorizonInput.trusted(
            com_state=state,
            com_reference=com_reference,
            support=window.support,
            preview_phase=window.preview_phase,
            foot_reference=window.foot_reference,
            feet_committed=self._committed,
            sample_phase=sample_phase,
            centre_weights=centre_weights,
            capture_point=capture_point,
            feet_pinned=self._pins(t, window, previous_feet),
            zmp_yaw=zmp_yaw,
            foot_yaw=foot_yaw,
            region_feet=None
            if previous_feet is None or not self._preview
            else previous_feet[:, :, :2].copy(),
        )
        start = None
        if self._plan is not None:
            start = self._plan.decision
            if shift > 0:
                start = self._shifted_decision(start, shift)
        build_ms = 1e3 * (time.perf_counter() - t0)
        plan = gen.solve(horizon, start=start)
        solve_status = plan.status
        fallback = not plan.status.ok and self._plan is not None
        exhausted = False
        if fallback:
            assert self._plan is not None
            self.consecutive_failures += 1
            plan = self._plan
            k = int((t - self._plan_time) / self._dt + 1e-9)
            exhausted = k >= self._steps or self.consecutive_failures > self.max_fallback_ticks
            # The previous plan one tick on; once it has run out, a jerk that only brings the
            # COM acceleration to zero within FALLBACK_SETTLE seconds (no new motion is started).
            jerk = -state[:, 2] / FALLBACK_SETTLE if exhausted else plan.jerk[k]
        else:
            self.consecutive_failures = 0 if plan.status.ok else self.consecutive_failures + 1
            jerk = plan.jerk[0]
            if plan.status.ok:
                self._plan, self._plan_time, self._window = plan, t, window
                window_start = self.footsteps.phases[first].start
                if window_start != self._window_start:
                    self._window_start, self._window_first = window_start, None
        support = window.support[0]
        feet = self._feet_now(t, window, plan.feet)
        centre_now = weights_now @ feet
        planned_jerk = jerk  # (clamp_next_zmp returns a new array)
        if self.clamp_next_zmp:
            next_centre = self._next_centre(window, plan.feet, weights_next)
            region = self._next_region(window, plan.feet)
            if region is None:
                jerk = clamp_next_zmp(
                    state,
                    jerk,
                    self.tick_period,
                    next_centre,
                    self._zmp_bounds,
                    self._gravity,
                    yaw=yaw_next,
                )
            else:
                jerk = clamp_next_zmp_polygon(
                    state, jerk, self.tick_period, float(next_centre[2]), *region, self._gravity
                )
        if self._pendulum is not None:
            feet_ref = self.footsteps.phases[first].feet
            reference_now = pendulum[now] + centre_now - weights_now @ feet_ref
        else:
            reference_now = centre_now + np.array([0.0, 0.0, self.com_height])
        return TickOutcome(
            jerk,
            plan,
            support,
            centre_now,
            feet,
            fallback,
            build_ms + plan.build_ms,
            float(np.abs(jerk - planned_jerk).max()),
            reference_now,
            self.consecutive_failures,
            exhausted,
            solve_status,
            yaw_now,
            self._feet_yaw_now(t, window),
            float(self.footsteps.phases[first].end),
        )

    def _follow_landing(
        self, t: float, window: HorizonWindow, shift: int, previous_feet: Array | None
    ) -> tuple[HorizonWindow, int, Array | None]:
        """A step has just landed: move the plan's later steps by its offset from the reference.

        Returns the window, the phase shift and the previous feet, recomputed for the new plan.
        """
        assert self._window is not None
        stance = self._window.support[0]  # the phase that just ended
        index = int(window.phase_index[0])
        if stance is Support.DOUBLE or previous_feet is None:
            return window, shift, previous_feet
        side = RIGHT if stance is Support.LEFT else LEFT
        offset = self._committed[side] - self.footsteps.phases[index].feet[side, :2]
        if float(np.max(np.abs(offset))) < 1e-3:  # [m]: on its reference (within a millimetre)
            return window, shift, previous_feet
        self._use_plan(self.footsteps.followed(index, side, offset, self._terrain))
        window = self._window_at(t)
        shift, previous_feet = self._shift(window)
        return window, shift, previous_feet

    def _adapt_timing(
        self, t: float, state: Array, window: HorizonWindow, shift: int, previous_feet: Array | None
    ) -> tuple[HorizonWindow, int, Array | None]:
        """Retime the single support under way if :class:`StepTiming` moves its landing.

        Returns the window, the phase shift and the previous feet, recomputed for the new plan.
        """
        assert self.timing is not None
        index = int(window.phase_index[0])
        stance = LEFT if window.support[0] is Support.LEFT else RIGHT
        end = self.timing.landing(t, state, self.footsteps, index, self._committed[stance])
        if end is None:
            return window, shift, previous_feet
        settings = self.timing.settings
        if self.planner is not None:
            self.planner.retime(
                t, end, keep_schedule=settings.keep_schedule, min_double_support=settings.min_double_support
            )
            plan = self.planner.plan(t)
        else:
            plan = self.footsteps.retimed(
                index, end, keep_schedule=settings.keep_schedule, min_next=settings.min_double_support
            )
        self._use_plan(plan)
        window = self._window_at(t)
        shift, previous_feet = self._shift(window)
        return window, shift, previous_feet

    def _next_centre(self, window: HorizonWindow, planned: Array, weights: Array) -> Array:
        """Support centre at the next tick, from that time's centre ``weights``.

        The feet are those of the next tick (a landing foot where the plan puts it).
        """
        phase = int(window.sample_phase[-1])  # the window's last sample: the next tick
        return weights @ (planned[phase] if phase > 0 else self._committed_feet)

    def _next_region(self, window: HorizonWindow, planned: Array) -> tuple[Array, Array] | None:
        """The next tick's soles' hull as edges, when the generator bounds it there; else ``None``.

        The hull bounds the next tick in the current double support (and in a later one with
        ``"hull-preview"``): ``(R, 2)`` unit normals and ``(R,)`` offsets [m] of ``n^T p <= o`` in
        the world, the hull of the two soles of the next tick's feet
        (:func:`vhwalkgen.mpc.hull.support_rows`, cached). ``None``: the box clamp.
        """
        phase = int(window.sample_phase[-1])  # the window's last sample: the next tick
        if not self._hull or window.support[phase] is not Support.DOUBLE:
            return None
        if phase > 0 and not self._preview:
            return None
        feet = (planned[phase] if phase > 0 else self._committed_feet)[:, :2]
        yaw = np.zeros(2) if window.foot_yaw is None else window.foot_yaw[phase]
        rows = self._regions.rows(Support.DOUBLE, feet, yaw)
        on = rows[ON] != 0.0
        normals = rows[[NX, NY]][:, on].T
        centres = rows[W_LEFT, on][:, None] * feet[0] + rows[W_RIGHT, on][:, None] * feet[1]
        return normals, rows[BOUND, on] + np.einsum("ij,ij->i", normals, centres)

    def _pins(self, t: float, window: HorizonWindow, previous_feet: Array | None) -> Array | None:
        """x, y to hold fixed per window phase and foot (NaN where free), or ``None``.

        Only a foot's first phase after a swing is pinned (later phases follow by no-slide, so
        pinning them too would repeat an equality).
        """
        if not self.frozen_footholds and self.freeze_landing <= 0.0:
            return None
        contact = np.array([s.contact for s in window.support], dtype=bool)  # (M, 2)
        landing = np.zeros_like(contact)
        landing[1:] = ~contact[:-1]  # a new position appears after a phase out of contact
        pins = np.full((self._phases, 2, 2), np.nan)
        if self.frozen_footholds:
            pins[landing] = window.foot_reference[:, :, :2][landing]
        elif previous_feet is not None and window.support[0] is not Support.DOUBLE:
            phase = self.footsteps.phases[int(window.phase_index[0])]
            if t >= phase.end - self.freeze_landing and self._phases > 1:
                swing = RIGHT if window.support[0] is Support.LEFT else LEFT
                pins[1, swing] = previous_feet[1, swing, :2]
        return pins if np.isfinite(pins).any() else None

    def _shifted_decision(self, chi: Array, shift: int) -> Array:
        """``chi`` with its feet moved ``shift`` phases earlier (the last phase's repeated)."""
        offset, M = self.generator.layout.foot_offset, self._phases
        out = chi.copy()
        index = np.minimum(np.arange(M) + shift, M - 1)
        out[offset:] = chi[offset:].reshape(3, 2, M)[:, :, index].ravel()  # (axis, side, phase)
        return out

    def _swing(self, t: float, window: HorizonWindow) -> tuple[int, float] | None:
        """The swinging foot at ``t`` and its progress in [0, 1]; ``None`` in double support."""
        support = window.support[0]
        if support is Support.DOUBLE:
            return None
        phase = self.footsteps.phases[int(window.phase_index[0])]
        s = min(max((t - phase.start) / (phase.end - phase.start), 0.0), 1.0)
        return (RIGHT if support is Support.LEFT else LEFT), s

    def _feet_now(self, t: float, window: HorizonWindow, planned: Array) -> Array:
        """Both feet at ``t``: stance feet at their committed place, a swing foot on its swing.

        The swing (:class:`~vhwalkgen.footsteps.swing.SwingProfile`) goes from the committed
        lift-off to the plan's current landing.
        """
        feet = self._committed_feet.copy()
        swinging = self._swing(t, window)
        if swinging is None:
            return feet
        swing, s = swinging
        lift_off = feet[swing]
        landing = planned[1, swing] if self._phases > 1 else lift_off
        yaw0 = float(window.foot_yaw[0, swing])
        yaw1 = float(window.foot_yaw[1, swing]) if self._phases > 1 else yaw0
        key = (*lift_off, *landing, yaw0, yaw1)
        if self._apex_cache is None or self._apex_cache[0] != key:
            self._apex_cache = (key, self.swing.apex(self._terrain, lift_off, landing, yaw0, yaw1))
        feet[swing] = self.swing.position(lift_off, landing, self._apex_cache[1], s)
        return feet

    def _feet_yaw_now(self, t: float, window: HorizonWindow) -> Array:
        """``(2,)`` yaw [rad] of both feet at ``t``: a swinging foot turns with its horizontal blend."""
        yaw = window.foot_yaw[0].copy()
        swinging = self._swing(t, window) if self._turns and self._phases > 1 else None
        if swinging is not None:
            swing, s = swinging
            blend = swing_blend(s, self.swing.lift, self.swing.lower)
            yaw[swing] += blend * float(wrap_angle(window.foot_yaw[1, swing] - yaw[swing]))
        return yaw


def _weighted_feet(weights: Array, feet: Array) -> Array:
    """``(N, 3)`` support centres from ``(N, 2)`` foot weights and ``(N, 2, 3)`` feet."""
    return weights[:, 0, None] * feet[:, 0] + weights[:, 1, None] * feet[:, 1]
