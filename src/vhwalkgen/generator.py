"""The walking pattern generator: built once, called every control tick.

>>> from vhwalkgen import GeneratorConfig, WalkingGenerator
>>> generator = WalkingGenerator(GeneratorConfig(steps=16, dt=0.1, phases=4))  # doctest: +SKIP
>>> plan = generator.solve(horizon)                                             # doctest: +SKIP
>>> plan.status, plan.jerk[0]                                                   # doctest: +SKIP
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vhwalkgen import _validate as v
from vhwalkgen._compiled import compile_all
from vhwalkgen.errors import ConfigError, InfeasibleStepError, SolverError
from vhwalkgen.model.integrator import prediction_matrices, sample_matrices
from vhwalkgen.model.zmp import zmp_from_state
from vhwalkgen.mpc.bounds import Bounds
from vhwalkgen.mpc.constraints import HorizonConstraints
from vhwalkgen.mpc.factor import GoalFactor
from vhwalkgen.mpc.families.reach import LegReach
from vhwalkgen.mpc.goal import QuadraticGoal
from vhwalkgen.mpc.horizon import HorizonInput
from vhwalkgen.mpc.layout import DecisionLayout
from vhwalkgen.mpc.weights import Weights
from vhwalkgen.qp import BACKENDS, DEFAULT_BACKEND, make_backend
from vhwalkgen.sqp.settings import SQPSettings
from vhwalkgen.sqp.solver import SQPSolver
from vhwalkgen.sqp.status import IterationStats, SolveStatus
from vhwalkgen.terrain.base import Terrain
from vhwalkgen.terrain.flat import FlatTerrain

__all__ = ["GeneratorConfig", "WalkingGenerator", "Plan"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class GeneratorConfig:
    """Everything that stays fixed while the generator runs.

    Attributes:
        steps: Preview steps N (paper: 16).
        dt: Preview step [s] (paper: 0.1).
        phases: Support phases M in the decision vector; every horizon passed to
            :meth:`WalkingGenerator.solve` must have exactly this many (trailing phases that no
            preview step reaches are fine).
        gravity: [m/s^2].
        weights: Goal weights (paper's Table I by default).
        bounds: ZMP box, foot-distance limits and contact margin.
        terrain: The ground the feet stand on.
        constant_height: Hold the z jerk at zero (the linear-MPC special case).
        zmp_sample_times: Extra times after now [s], in ``(0, steps * dt]``, at which the ZMP is
            bounded too, besides the grid steps; ``(tick,)`` bounds it at the next control tick,
            the state the robot actually reaches. Each horizon then gives their phases
            (``HorizonInput.sample_phase``).
        capture_height: When set [m], bound the DCM at step N (``xi = p + v / omega`` with
            ``omega = sqrt(gravity / capture_height)``) to the ZMP box around a target (see
            ``HorizonInput.capture_point``), so that the horizon ends in a recoverable state.
        sqp: Iteration cap and tolerances.
        backend: QP backend name (see :mod:`vhwalkgen.qp`).
        reach: The legs' reach (hips in the pelvis frame, least and largest hip-to-sole
            distance): adds the ``reach`` rows, each supporting foot within its leg's reach of
            its hip at every preview step (docs/robot.md). ``None`` (the default): no such rows,
            the point mass of the paper. A robot scenario sets it from the robot.
    """

    steps: int = 16
    dt: float = 0.1
    phases: int = 5
    gravity: float = 9.81
    weights: Weights = field(default_factory=Weights)
    bounds: Bounds = field(default_factory=Bounds)
    terrain: Terrain = field(default_factory=FlatTerrain)
    constant_height: bool = False
    zmp_sample_times: tuple[float, ...] = ()
    capture_height: float | None = None
    sqp: SQPSettings = field(default_factory=SQPSettings)
    backend: str = DEFAULT_BACKEND
    reach: LegReach | None = None

    def __repr__(self) -> str:
        # The generated repr, without ``reach`` while it is unset (so the repr of every
        # configuration without a reach, as recorded in snapshots, is what it was).
        shown = [f for f in dataclasses.fields(self) if f.name != "reach" or self.reach is not None]
        return f"{type(self).__name__}({', '.join(f'{f.name}={getattr(self, f.name)!r}' for f in shown)})"

    def __post_init__(self) -> None:
        object.__setattr__(self, "steps", v.integer("horizon.steps", self.steps, minimum=1))
        object.__setattr__(self, "dt", v.real("horizon.dt", self.dt, minimum=0.0, exclusive=True))
        object.__setattr__(self, "phases", v.integer("phases", self.phases, minimum=1))
        object.__setattr__(self, "gravity", v.real("gravity", self.gravity, minimum=0.0, exclusive=True))
        for name, cls in (
            ("weights", Weights),
            ("bounds", Bounds),
            ("terrain", Terrain),
            ("sqp", SQPSettings),
        ):
            if not isinstance(getattr(self, name), cls):
                raise ConfigError(name, getattr(self, name), f"a {cls.__name__}")
        times = tuple(
            v.real(f"zmp_sample_times[{k}]", t, minimum=0.0, exclusive=True)
            for k, t in enumerate(self.zmp_sample_times)
        )
        for k, t in enumerate(times):
            if t > self.steps * self.dt + 1e-12:
                raise ConfigError(
                    f"zmp_sample_times[{k}]", t, f"a time in (0, {self.steps * self.dt:g}] s (the horizon)"
                )
        object.__setattr__(self, "zmp_sample_times", times)
        if self.capture_height is not None:
            object.__setattr__(
                self,
                "capture_height",
                v.real("capture_height", self.capture_height, minimum=0.0, exclusive=True),
            )
        if self.reach is not None and not isinstance(self.reach, LegReach):
            raise ConfigError("reach", self.reach, "a LegReach or None")
        if self.backend not in BACKENDS:
            raise ConfigError("backend", self.backend, f"one of {sorted(BACKENDS)}")


@dataclass(frozen=True)
class Plan:
    """What the generator planned for one horizon.

    Attributes:
        status: Outcome of the solve; ``status.ok`` tells whether the QPs succeeded.
        iterations: SQP iterations done.
        objective: Goal value, constant terms included.
        max_violation: Worst constraint violation (metres; m/s^2 for the contact margin).
        violations: Worst violation per constraint family.
        jerk: ``(N, 3)`` jerk over each preview interval [m/s^3]; ``jerk[0]`` drives the robot now.
        com_position: ``(N, 3)`` COM at preview steps 1..N [m].
        com_velocity: ``(N, 3)`` [m/s].
        com_acceleration: ``(N, 3)`` [m/s^2].
        zmp: ``(N, 2)`` ZMP at steps 1..N by eq. 2 [m].
        support_centre: ``(N, 3)`` support-polygon centre at steps 1..N [m]: each step's phase's
            feet (``feet``) weighted by the horizon's centre weights.
        feet: ``(M, 2, 3)`` position of each foot (left, right) in each phase [m].
        decision: ``(n,)`` the decision vector chi (for hot starts).
        stats: One row per SQP iteration.
        build_ms: Time to set up the tick's problem [ms].
        linearize_ms: Time evaluating and linearising constraints [ms].
        qp_ms: Time in the QP backend [ms].
        infeasible_families: When ``status`` is ``INFEASIBLE``: the constraint families whose rows,
            dropped alone, make the first QP feasible (the ones at fault), e.g. ``("zmp",)``.
        com_state: ``(3, 3)`` the COM state the plan starts from (rows x, y, z; columns p, v, a).
        horizon: The horizon planned (its phases and centre weights place the support centre).
        motion_maps: ``(3, 3 N)`` and ``(N, 3 N)`` matrices taking ``com_state`` and ``jerk`` to the
            positions, velocities and accelerations at steps 1..N.
        gravity: [m/s^2], for ``zmp``.

    The COM trajectory, the support centre and the ZMP are computed on first use (a control loop
    rarely reads them), from the decision vector and the horizon alone.
    """

    status: SolveStatus
    iterations: int
    objective: float
    max_violation: float
    violations: dict[str, float]
    jerk: Array
    feet: Array
    decision: Array
    stats: tuple[IterationStats, ...]
    build_ms: float
    linearize_ms: float
    qp_ms: float
    com_state: Array
    motion_maps: tuple[Array, Array] = field(repr=False, compare=False)
    horizon: HorizonInput | None = field(default=None, repr=False, compare=False)
    infeasible_families: tuple[str, ...] = ()
    gravity: float = 9.81

    @cached_property
    def _motion(self) -> Array:
        """``(3, 3 N)``: rows x, y, z; the positions, then velocities, then accelerations."""
        free, forced = self.motion_maps
        return self.com_state @ free + self.jerk.T @ forced

    @property
    def com_position(self) -> Array:
        """``(N, 3)`` COM at preview steps 1..N [m]."""
        return self._motion[:, : self.jerk.shape[0]].T

    @property
    def com_velocity(self) -> Array:
        """``(N, 3)`` COM velocity at preview steps 1..N [m/s]."""
        N = self.jerk.shape[0]
        return self._motion[:, N : 2 * N].T

    @property
    def com_acceleration(self) -> Array:
        """``(N, 3)`` COM acceleration at preview steps 1..N [m/s^2]."""
        return self._motion[:, 2 * self.jerk.shape[0] :].T

    @cached_property
    def support_centre(self) -> Array:
        """``(N, 3)`` support-polygon centre at steps 1..N [m]."""
        h = self.horizon
        assert h is not None
        N = self.jerk.shape[0]
        if h.centre_weights is None:
            weights = np.array([s.centre_weights for s in h.support])[h.preview_phase]
        else:
            weights = h.centre_weights[:N]
        feet = self.feet[h.preview_phase]  # (N, 2, 3): each step's phase's feet
        return weights[:, 0, None] * feet[:, 0] + weights[:, 1, None] * feet[:, 1]

    @cached_property
    def zmp(self) -> Array:
        """``(N, 2)`` ZMP at steps 1..N by eq. 2 [m]."""
        centre_height = self.support_centre[:, 2]
        return zmp_from_state(self.com_position, self.com_acceleration, centre_height, self.gravity)

    @property
    def solve_ms(self) -> float:
        """Time spent after building: linearising plus QP solving [ms]."""
        return self.linearize_ms + self.qp_ms

    def raise_for_status(self) -> Plan:
        """Return the plan if its status is ``ok``; raise otherwise (for callers who prefer exceptions).

        Raises:
            InfeasibleStepError: ``INFEASIBLE``; the message names the families at fault.
            SolverError: ``QP_FAILURE`` or ``NUMERICAL_FAILURE``; ``last_iterate`` is the decision
                vector the solver ended on.
        """
        if self.status.ok:
            return self
        if self.status is SolveStatus.INFEASIBLE:
            at_fault = ", ".join(self.infeasible_families) or "not diagnosed"
            raise InfeasibleStepError(f"infeasible horizon (constraint families at fault: {at_fault})")
        raise SolverError(f"solve failed: {self.status.value}", last_iterate=self.decision)

    def to_dict(self) -> dict[str, Any]:
        """The solution-file form (see ``docs/problem-format.md``)."""
        return {
            "status": self.status.value,
            "iterations": self.iterations,
            "objective": self.objective,
            "max_violation": self.max_violation,
            "violations": dict(self.violations),
            "jerk": self.jerk.tolist(),
            "com": {
                "position": self.com_position.tolist(),
                "velocity": self.com_velocity.tolist(),
                "acceleration": self.com_acceleration.tolist(),
            },
            "zmp": self.zmp.tolist(),
            "support_centre": self.support_centre.tolist(),
            "feet": {"left": self.feet[:, 0].tolist(), "right": self.feet[:, 1].tolist()},
            "stats": [s._asdict() for s in self.stats],
            "timing_ms": {"build": self.build_ms, "linearize": self.linearize_ms, "qp": self.qp_ms},
            "infeasible_families": list(self.infeasible_families),
        }


class WalkingGenerator:
    """Variable-height COM and footstep generator (the paper's QCQP, solved by SQP).

    Built once: prediction matrices, the goal Hessian and its factorisation, the constraint
    structure. Each :meth:`solve` then only writes what the tick changes.

    Args:
        config: Fixed parameters.
    """

    def __init__(self, config: GeneratorConfig | None = None) -> None:
        self.config = config or GeneratorConfig()
        c = self.config
        compile_all()  # here, never in a control tick
        self.layout = DecisionLayout(c.steps, c.phases)
        self.prediction = prediction_matrices(c.steps, c.dt)
        self.goal = QuadraticGoal(self.layout, self.prediction, c.weights)
        samples = sample_matrices(np.array(c.zmp_sample_times), c.steps, c.dt) if c.zmp_sample_times else None
        self.backend = make_backend(c.backend)
        # A backend that takes least-distance QPs gets them in the goal's factored coordinates.
        factor = GoalFactor(self.layout, self.goal.hessian) if self.backend.solves_least_distance else None
        self.constraints = HorizonConstraints(
            self.layout,
            self.prediction,
            c.bounds,
            c.terrain,
            c.gravity,
            c.constant_height,
            samples,
            None if c.capture_height is None else float(np.sqrt(c.gravity / c.capture_height)),
            factor,
            c.reach,
        )
        self.sqp = SQPSolver(self.goal, self.constraints, self.backend)
        P = self.prediction  # the plan's states at steps 1..N: position, velocity, acceleration rows
        self._plan_free = np.ascontiguousarray(np.vstack([P.pos_s, P.vel_s, P.acc_s]).T)  # (3, 3 N)
        self._plan_forced = np.ascontiguousarray(np.vstack([P.pos_u, P.vel_u, P.acc_u]).T)  # (N, 3 N)
        self._last: Array | None = None

    def check(self, horizon: HorizonInput) -> None:
        """Raise :class:`ConfigError` when ``horizon`` does not fit this generator's N and M."""
        if horizon.steps != self.config.steps:
            raise ConfigError(
                "com_reference", f"{horizon.steps} rows", f"{self.config.steps} rows (horizon.steps)"
            )
        if horizon.phases != self.config.phases:
            raise ConfigError("support", f"{horizon.phases} phases", f"{self.config.phases} phases (phases)")
        if len(horizon.sample_phase) != len(self.config.zmp_sample_times):
            raise ConfigError(
                "sample_phase",
                list(horizon.sample_phase),
                f"{len(self.config.zmp_sample_times)} phases (zmp_sample_times)",
            )

    def initial_guess(self, horizon: HorizonInput) -> Array:
        """A cold start: zero jerks, feet at their references (committed in phase 0), z on the terrain."""
        feet = np.array(horizon.foot_reference, dtype=float)
        feet[0, :, :2] = horizon.feet_committed
        feet[:, :, 2] = self.config.terrain.height(feet[:, :, 0], feet[:, :, 1])
        return self.layout.pack(np.zeros((self.config.steps, 3)), feet)

    def reset(self) -> None:
        """Forget the hot start (and the QP warm start)."""
        self._last = None
        self.backend.reset()

    def solve(
        self, horizon: HorizonInput, *, start: Array | None = None, settings: SQPSettings | None = None
    ) -> Plan:
        """Plan one horizon.

        Args:
            horizon: The tick's data; its N and M must match the configuration.
            start: ``(n,)`` decision vector to start from; by default the previous plan's when
                ``sqp.hot_start`` is on and there is one, else :meth:`initial_guess`.
            settings: Override the configured SQP settings for this call.

        Returns:
            The plan. Numerical trouble is reported in ``plan.status``, never raised.
        """
        t0 = time.perf_counter()
        self.check(horizon)
        settings = settings or self.config.sqp
        if start is not None:
            n = self.layout.size
            if type(start) is np.ndarray and start.dtype == np.float64 and start.shape == (n,):
                chi0 = start  # the control loop's hot start: only checked (the SQP copies it)
                if not np.isfinite(chi0).all():
                    chi0 = v.array("start", start, (n,))  # raises, naming the field
            else:
                chi0 = v.array("start", start, (n,))
        elif settings.hot_start and self._last is not None:
            chi0 = self._last
        else:
            chi0 = self.initial_guess(horizon)
        self.goal.set_tick(horizon.com_state, horizon.com_reference, horizon.foot_reference)
        self.constraints.set_tick(horizon)
        build_ms = 1e3 * (time.perf_counter() - t0)
        result = self.sqp.run(chi0, settings)
        families: tuple[str, ...] = ()
        if result.status is SolveStatus.INFEASIBLE and settings.diagnose_infeasibility:
            families = self.sqp.infeasible_families()
        if result.status.ok:
            self._last = result.chi
        return self._plan(horizon, result, build_ms, families)

    def _plan(
        self, horizon: HorizonInput, result: Any, build_ms: float, families: tuple[str, ...] = ()
    ) -> Plan:
        L, chi = self.layout, result.chi
        jerks = L.jerks_of(chi)
        feet = L.feet_of(chi)
        return Plan(
            status=result.status,
            iterations=result.iterations,
            objective=result.objective,
            max_violation=result.max_violation,
            violations=result.violations,
            jerk=jerks.copy(),
            feet=feet.copy(),
            decision=chi.copy(),
            stats=tuple(result.stats),
            build_ms=build_ms,
            linearize_ms=result.linearize_ms,
            qp_ms=result.qp_ms,
            com_state=horizon.com_state,
            motion_maps=(self._plan_free, self._plan_forced),
            horizon=horizon,
            infeasible_families=families,
            gravity=self.config.gravity,
        )
