"""Seeded builder of varied, feasible test horizons (``HorizonInput`` + ``GeneratorConfig``).

A case is one tick of a plausible walk (PAPER-NOTES' gait): single support 0.8 s, double support
0.2 s, each swing moves the swinging foot 0.25 m forward (so it lands half a step ahead of the
other foot), feet at y = +-0.1 m. The current phase is single or double support, some time into
it; the COM starts near the current support centre with some velocity and acceleration; the COM
reference is the support centre of the foot references at each preview step, 0.8 m above it in z.

Phase ends fall half-way between preview grid points (no ties). When the horizon outlasts the M
phases, the last phase is extended (its steps all map to phase M - 1); when M is larger than
needed, trailing phases no step touches remain (both are allowed by the problem definition).

Everything is a plain function of its arguments and a seed, so a failing case can be rebuilt
exactly from its name.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from vhwalkgen import (
    Bounds,
    FlatTerrain,
    GeneratorConfig,
    HorizonInput,
    SineTerrain,
    SQPSettings,
    Terrain,
    Weights,
)

__all__ = [
    "Case",
    "make_case",
    "varied_cases",
    "reference_cases",
    "linear_cases",
    "backend_cases",
    "support_weights",
    "DT",
    "SINGLE",
    "DOUBLE",
    "STEP",
    "HALF_WIDTH",
    "COM_HEIGHT",
]

DT = 0.1  # preview step [s]
SINGLE = 0.8  # single-support duration [s]
DOUBLE = 0.2  # double-support duration [s]
STEP = 0.25  # swing length of one foot [m]
HALF_WIDTH = 0.1  # |y| of the feet [m]
COM_HEIGHT = 0.8  # COM reference above the support centre [m]


def support_weights(name: str) -> tuple[float, float]:
    """Support-centre weights (left, right) of a phase, written here independently of the package."""
    return {"left": (1.0, 0.0), "right": (0.0, 1.0), "double": (0.5, 0.5)}[name]


@dataclass(frozen=True)
class Case:
    """One test horizon and the generator configuration it is meant for.

    Attributes:
        name: Unique, descriptive id (also a pytest id).
        config: Generator configuration (converged SQP by default).
        horizon: The tick's data.
        terrain: ``"flat"`` or ``"sine"``.
        zmp: Half-width of the symmetric ZMP box [m].
        first: Support of the current phase (``"left"``, ``"right"`` or ``"double"``).
        supports: Support names of all phases.
        phase_ends: End time [s] of each phase after now (the last may be exceeded by the
            horizon, whose steps past it stay in the last phase).
    """

    name: str
    config: GeneratorConfig
    horizon: HorizonInput
    terrain: str
    zmp: float
    first: str
    supports: tuple[str, ...]
    phase_ends: tuple[float, ...]

    def phase_at(self, times: np.ndarray) -> np.ndarray:
        """Phase index of each time [s] after now (``(0, N dt]``), by the rule of ``preview_phase``."""
        phase = np.searchsorted(np.array(self.phase_ends), np.asarray(times))
        return np.minimum(phase, len(self.supports) - 1)

    def with_config(self, **changes: object) -> Case:
        """The same case with some configuration fields replaced."""
        return replace(self, config=replace(self.config, **changes))


def _terrain(kind: str, flat_height: float) -> Terrain:
    if kind == "flat":
        return FlatTerrain(flat_height)
    if kind == "sine":
        return SineTerrain(amplitude=0.3, wavenumber=1.0)
    raise ValueError(kind)


def make_case(
    seed: int,
    *,
    steps: int = 16,
    phases: int = 4,
    terrain: str = "flat",
    zmp: float = 0.1,
    start: str = "single",
    constant_height: bool = False,
    flat_height: float = 0.0,
    backend: str | None = None,
    sqp: SQPSettings | None = None,
    weights: Weights | None = None,
) -> Case:
    """Build one feasible-by-construction walking horizon.

    Args:
        seed: Seeds every random choice (support foot, timing, start position, perturbations).
        steps: Preview steps N.
        phases: Support phases M.
        terrain: ``"flat"`` or ``"sine"`` (amplitude 0.3 m, wavenumber 1 rad/m).
        zmp: Half-width of the ZMP box [m] (x and y).
        start: ``"single"`` or ``"double"``: the kind of the current phase.
        constant_height: Linear-MPC special case: z jerk held at zero, and the COM starts with zero
            vertical velocity and acceleration at exactly 0.8 m above the floor.
        flat_height: Height of the flat floor [m].
        backend: QP backend name (default: the package default).
        sqp: SQP settings (default: run to convergence).
        weights: Goal weights (default: Table I).
    """
    rng = np.random.default_rng(seed)
    ground = _terrain(terrain, flat_height)
    # --- support sequence and timing -----------------------------------------------------------
    first_single = "left" if rng.random() < 0.5 else "right"  # the next (or current) single support
    if start == "single":
        elapsed = 0.05 + DT * rng.integers(0, 7)  # 0.05 .. 0.65 s into the 0.8 s phase
        seq = [first_single]
        durations = [SINGLE - elapsed]
    elif start == "double":
        # 0.05 or 0.15 s into the 0.2 s phase. With a tight box the latter (step 1 already in
        # single support, the ZMP to move ~0.1 m within 0.1 s) needs jerks of several hundred
        # m/s^3, and the full-step SQP with the goal-only Hessian then cycles between two
        # iterates (IPOPT still solves it): such horizons are not plausible, so tight boxes
        # start 0.05 s into double support.
        elapsed = 0.05 + DT * (rng.integers(0, 2) if zmp >= 0.1 else 0)
        seq = ["double", first_single]
        durations = [DOUBLE - elapsed, SINGLE]
    else:
        raise ValueError(start)
    while len(seq) < phases:
        if seq[-1] == "double":
            seq.append("left" if seq[-2] == "right" else "right")
            durations.append(SINGLE)
        else:
            seq.append("double")
            durations.append(DOUBLE)
    seq, durations = seq[:phases], durations[:phases]
    ends = np.cumsum(durations)
    t = DT * np.arange(1, steps + 1)
    preview_phase = np.minimum(np.searchsorted(ends, t), phases - 1)
    # --- foot references -------------------------------------------------------------------------
    # Before the first single support listed, the stance foot of it is half a step ahead of the
    # swing foot when the walk starts in single support; in double support the foot that is to
    # swing next is the one behind.
    x0 = rng.uniform(-0.4, 1.2) if terrain == "sine" else rng.uniform(-0.2, 0.2)
    side = {"left": 0, "right": 1}
    x = np.zeros(2)
    stance = side[first_single]
    x[stance] = x0 + 0.5 * STEP
    x[1 - stance] = x0
    y = np.array([HALF_WIDTH, -HALF_WIDTH]) + rng.uniform(-0.01, 0.01, 2)
    refs = np.zeros((phases, 2, 3))
    prev = None
    for k, s in enumerate(seq):
        if prev is not None and prev != "double" and s == "double":
            swing = 1 - side[prev]  # the foot that swung during the previous single support lands
            x[swing] += STEP + rng.uniform(-0.02, 0.02)
            y[swing] = (HALF_WIDTH if swing == 0 else -HALF_WIDTH) + rng.uniform(-0.01, 0.01)
        refs[k, :, 0] = x
        refs[k, :, 1] = y
        prev = s
    refs[:, :, 2] = ground.height(refs[:, :, 0], refs[:, :, 1])
    committed = refs[0, :, :2].copy()
    # --- COM reference and state ----------------------------------------------------------------
    w = np.array([support_weights(s) for s in seq])[preview_phase]  # (N, 2)
    centre = np.einsum("js,jsa->ja", w, refs[preview_phase])
    com_ref = centre + np.array([0.0, 0.0, COM_HEIGHT])
    w0 = np.array(support_weights(seq[0]))
    c0 = w0 @ refs[0]
    state = np.zeros((3, 3))
    state[0] = [c0[0] + rng.uniform(-0.03, 0.03), rng.uniform(0.1, 0.35), rng.uniform(-0.3, 0.3)]
    state[1] = [c0[1] + rng.uniform(-0.02, 0.02), rng.uniform(-0.15, 0.15), rng.uniform(-0.3, 0.3)]
    if constant_height:
        state[2] = [c0[2] + COM_HEIGHT, 0.0, 0.0]
    else:
        state[2] = [
            c0[2] + COM_HEIGHT + rng.uniform(-0.01, 0.01),
            rng.uniform(-0.05, 0.05),
            rng.uniform(-0.3, 0.3),
        ]
    horizon = HorizonInput(state, com_ref, seq, preview_phase, refs, committed)
    config_kwargs: dict[str, object] = dict(
        steps=steps,
        dt=DT,
        phases=phases,
        bounds=Bounds.symmetric(zmp),
        terrain=ground,
        constant_height=constant_height,
        sqp=sqp or SQPSettings.converged(),
    )
    if backend is not None:
        config_kwargs["backend"] = backend
    if weights is not None:
        config_kwargs["weights"] = weights
    config = GeneratorConfig(**config_kwargs)  # type: ignore[arg-type]
    name = f"{terrain}-{start}-{seq[0]}-zmp{zmp:g}-N{steps}-M{phases}-s{seed}" + (
        "-const" if constant_height else ""
    )
    return Case(name, config, horizon, terrain, zmp, seq[0], tuple(seq), tuple(float(e) for e in ends))


#: (seed, steps, phases, terrain, zmp, start) of the standard varied set.
_VARIED = [
    (1, 16, 4, "flat", 0.1, "single"),
    (2, 16, 4, "sine", 0.1, "single"),
    (3, 16, 4, "flat", 0.05, "single"),
    (4, 16, 4, "sine", 0.05, "single"),
    (5, 16, 5, "flat", 0.1, "double"),
    (6, 16, 5, "sine", 0.1, "double"),
    (7, 16, 5, "sine", 0.05, "double"),
    (8, 8, 3, "flat", 0.1, "single"),
    (9, 8, 3, "sine", 0.05, "single"),
    (10, 8, 3, "sine", 0.1, "double"),
    (11, 12, 4, "flat", 0.05, "double"),
    (12, 16, 3, "sine", 0.1, "single"),
]


def varied_cases(**kwargs: object) -> list[Case]:
    """The standard set of 12 varied horizons: flat / sine, single / double support start,
    0.1 m and 0.05 m ZMP boxes, N in {8, 12, 16}, M in {3, 4, 5}."""
    return [
        make_case(seed, steps=n, phases=m, terrain=ter, zmp=z, start=st, **kwargs)  # type: ignore[arg-type]
        for seed, n, m, ter, z, st in _VARIED
    ]


def reference_cases() -> list[Case]:
    """Horizons for the comparison with the independent nonlinear solver (all 12 varied ones)."""
    return varied_cases()


def linear_cases() -> list[Case]:
    """Constant-height cases on flat floors (the linear MPC special case)."""
    spec = [
        (21, 16, 4, 0.1, "single", 0.0),
        (22, 16, 4, 0.05, "single", 0.0),
        (23, 16, 5, 0.05, "double", 0.15),
        (24, 8, 3, 0.1, "single", -0.1),
        (25, 12, 4, 0.05, "double", 0.0),
    ]
    return [
        make_case(
            seed, steps=n, phases=m, terrain="flat", zmp=z, start=st, constant_height=True, flat_height=h
        )
        for seed, n, m, z, st, h in spec
    ]


def backend_cases() -> list[Case]:
    """A few varied horizons for the backend comparison."""
    chosen = {1, 4, 6, 9, 11}
    return [c for c, spec in zip(varied_cases(), _VARIED, strict=True) if spec[0] in chosen]


def closed_loop_difference(name: str, prepare: Any, ticks: int = 300) -> tuple[float, list[Any]]:
    """Walk scenario ``name`` twice side by side, ``prepare(generator, k)`` for walk k = 0, 1.

    Returns the largest difference of the COM states over ``ticks`` ticks (every plan must be ok)
    and the two controllers.
    """
    from vhwalkgen.scenario import load_scenario
    from vhwalkgen.sim.loop import closed_loop

    scenario = load_scenario(name)
    loops = []
    for k in range(2):
        controller, plant = closed_loop(scenario)
        prepare(controller.generator, k)
        loops.append((controller, plant))
    worst = 0.0
    for i in range(ticks):
        states = []
        for controller, plant in loops:
            outcome = controller.tick(i * scenario.tick, plant.state)
            assert outcome.plan.status.ok
            plant.advance(outcome.jerk)
            states.append(np.array(plant.state, dtype=float))
        worst = max(worst, float(np.abs(states[0] - states[1]).max()))
    return worst, [controller for controller, _ in loops]
