"""The whole benchmark: every measurement of ``vhwalkgen bench``, in one run, into one result.

Sections (each a list of rows, plain data, so that :mod:`vhwalkgen.benchmark.report` can write
Markdown and CSV from it):

1. ``ticks``: closed-loop per-tick cost on paper-sim1 and paper-sim2 (default and paper-faithful
   mode) and on flat ground (default mode); then paper-sim1 with step timing adaptation
   (:data:`TIMING_CASES`: unpushed, and pushed beside the same push with the plan's timing);
2. ``backends``: paper-sim1's recorded ticks (default mode) solved by every QP backend;
3. ``gradients``: the same ticks with finite-difference constraint Jacobians;
   ``structure``: the same ticks with each structural speed-up switched off in turn (the foot
   elimination, the factored QP form, the Numba kernels), and N = 64 closed loop with and
   without the foot elimination: the speed-ups as ratios measured in one run;
4. ``peers``: a subset of those horizons solved by our converged SQP, by CasADi + IPOPT and by
   SciPy SLSQP, next to our 2-iteration solve of each;
5. ``convergence``: converged (KKT 1e-6) against 2 iterations on a subset of the horizons;
6. ``scaling``: preview length N and previewed steps;
7. ``instructions`` and 8. ``compare`` (instructions per tick under valgrind, this tree against
   another git revision) are developer tools of the repository's ``benchmarks/bench.py``, which
   runs this suite and adds them.
"""

from __future__ import annotations

import dataclasses
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from vhwalkgen.benchmark.closed_loop import LoopTiming, RecordedTick, time_closed_loop
from vhwalkgen.benchmark.convergence import compare_convergence, converged_settings
from vhwalkgen.benchmark.environment import environment
from vhwalkgen.benchmark.finite_difference import use_finite_differences
from vhwalkgen.benchmark.peers import IpoptPeer, SlsqpPeer
from vhwalkgen.benchmark.replay import ReplayTiming, replay
from vhwalkgen.benchmark.scaling import growth_of, preview_scaling, step_scaling
from vhwalkgen.benchmark.stats import summarise
from vhwalkgen.errors import ConfigError
from vhwalkgen.generator import WalkingGenerator
from vhwalkgen.qp import available_backends
from vhwalkgen.scenario import load_scenario
from vhwalkgen.sim.loop import run_config

__all__ = [
    "BenchSettings",
    "BenchResult",
    "run_benchmarks",
    "LOOP_CASES",
    "TIMING_CASES",
    "TIMING_PUSH",
    "ROBOT_CASES",
]

#: (scenario, paper_faithful) of the closed-loop section; the first is the reference case.
LOOP_CASES = (
    ("paper-sim1", False),
    ("paper-sim1", True),
    ("paper-sim2", False),
    ("paper-sim2", True),
    ("flat", False),
)

#: (mode label, timing adapted, pushed) of the step-timing rows of the closed-loop section
#: (paper-sim1, default mode; docs/push-recovery.md).
TIMING_CASES = (
    ("default, adapted timing", True, False),
    ("default, pushed, plan's timing", False, True),
    ("default, pushed, adapted timing", True, True),
)
#: Scenarios of the robot rows (Talos, default mode): the tick with and without the reach rows,
#: and the whole-body IK's own time per tick beside it (docs/robot.md).
ROBOT_CASES = ("paper-sim1", "flat")
ROBOT = "talos"

#: Their push: (time [s], velocity change (3,) [m/s]): rightwards at the right foot's lift-off,
#: the largest the plan's timing recovers (docs/push-recovery.md), so both walks keep walking.
TIMING_PUSH = (2.0, (0.0, -0.25, 0.0))


@dataclass(frozen=True)
class BenchSettings:
    """How much of everything to measure.

    Attributes:
        duration: Simulated time of each closed-loop walk [s].
        loop_rounds: Times each closed-loop walk is run (the middle one, by median tick, is
            reported; each tick's fastest CPU time over the rounds is its noise floor).
        backend_ticks: Recorded ticks replayed by each backend (``None``: all).
        fd_ticks: Ticks replayed with finite differences.
        ipopt_horizons: Horizons solved by IPOPT (evenly spread over the walk).
        slsqp_horizons: Horizons solved by SLSQP.
        convergence_horizons: Horizons solved to convergence.
        preview_sizes: N of the scaling run.
        preview_ticks: ``(ticks, warmup)`` per N.
        step_counts: Previewed steps of the scaling run.
        step_ticks: ``(ticks, warmup)`` of each step count.
    """

    duration: float = 15.0
    loop_rounds: int = 5  # (host bursts last seconds and can hit two rounds in a row)
    backend_ticks: int | None = None
    fd_ticks: int = 600
    ipopt_horizons: int = 60
    slsqp_horizons: int = 8
    convergence_horizons: int = 300
    preview_sizes: tuple[int, ...] = (8, 16, 32, 64, 128)
    preview_ticks: Callable[[int], tuple[int, int]] = field(
        default=lambda N: (300, 40) if N <= 64 else (8, 2)
    )
    step_counts: tuple[int, ...] = (2, 3, 4, 5, 6, 7, 8)
    step_ticks: tuple[int, int] = (300, 40)

    @classmethod
    def quick(cls) -> BenchSettings:
        """About a minute on a 2-core machine."""
        return cls(
            duration=3.0,
            loop_rounds=1,
            backend_ticks=300,
            fd_ticks=100,
            ipopt_horizons=8,
            slsqp_horizons=1,
            convergence_horizons=60,
            preview_ticks=lambda N: (40, 20) if N <= 64 else (2, 1),
            step_ticks=(40, 20),
        )


@dataclass
class BenchResult:
    """Everything measured: ``sections`` maps a section name to its rows (dicts)."""

    environment: dict[str, str]
    settings: dict[str, Any]
    sections: dict[str, list[dict[str, Any]]]
    raw_ticks: list[dict[str, Any]]
    wall_s: float


def _stats(prefix: str, values: Any) -> dict[str, float]:
    s = summarise(values)
    return {f"{prefix}_median": s.median, f"{prefix}_p99": s.p99, f"{prefix}_worst": s.worst}


def _loop_row(name: str, faithful: bool, t: LoopTiming) -> dict[str, Any]:
    qp_median = summarise(t.qp).median
    row: dict[str, Any] = {
        "scenario": name,
        "mode": "paper-faithful" if faithful else "default",
        "ticks": len(t.tick),
    }
    for prefix, values in (
        ("tick", t.tick),
        ("cpu", t.tick_cpu),
        ("build", t.build),
        ("linearize", t.linearize),
        ("qp", t.qp),
        ("outside", t.outside_qp),
    ):
        row.update(_stats(prefix, values))
    row["tick_over_qp"] = summarise(t.tick).median / qp_median if qp_median > 0 else float("nan")
    row["outside_over_qp"] = summarise(t.outside_qp).median / qp_median if qp_median > 0 else float("nan")
    row["iterations_mean"] = float(np.mean(t.iterations))
    row["statuses"] = dict(Counter(t.status))
    return row


def _timing_case(adapt: bool, pushed: bool, duration: float) -> Any:
    """paper-sim1 (default mode) with the step timing adapted or not, pushed by TIMING_PUSH or not."""
    from vhwalkgen.sim.plant import Impulse
    from vhwalkgen.sim.timing import TimingSettings

    scenario = load_scenario("paper-sim1").replace(duration=duration, timing=TimingSettings(adapt=adapt))
    if pushed:
        scenario = scenario.replace(disturbances=(*scenario.disturbances, Impulse(*TIMING_PUSH)))
    return scenario


def _rounds_row(name: str, mode: str, scenario: Any, s: BenchSettings, swing: Any = None) -> dict[str, Any]:
    """A closed-loop row of ``scenario`` walked ``s.loop_rounds`` times.

    The middle round by median tick, with each tick's fastest CPU time over the rounds as its floor.
    """
    rounds = [time_closed_loop(scenario, swing=swing) for _ in range(s.loop_rounds)]
    row = _loop_row(name, False, _middle(rounds, lambda r: float(np.median(r.tick))))
    row["mode"] = mode
    row["rounds"] = len(rounds)
    row.update(_stats("floor", np.min([r.tick_cpu for r in rounds], axis=0)))
    return row


def _robot_rows(
    s: BenchSettings, say: Callable[[str], None]
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """The robot's closed-loop rows (reach on and off, the sliding box) and its whole-body IK rows.

    Without Pinocchio or the robot's model, one IK row says why and no tick rows are made.
    """
    from vhwalkgen.robot import load_robot

    try:
        robot = load_robot(ROBOT)
    except ConfigError as error:  # (the robot extra missing: Pinocchio or the model package)
        return [], [{"scenario": f"not run ({error})", "ticks": 0}]
    from vhwalkgen.robot.scenario import swing_profile, with_robot
    from vhwalkgen.sim.run import simulate

    ticks, ik = [], []
    swing = swing_profile(robot.description)
    for name in ROBOT_CASES:
        base = load_scenario(name).replace(duration=s.duration)
        with_reach = with_robot(base, robot.description)
        boxed = with_reach.replace(
            bounds=dataclasses.replace(with_reach.generator.bounds, double_support="box")
        )
        for label, scenario in (
            ("reach on", with_reach),
            ("reach off", with_reach.replace(reach=None)),
            ("double-support box", boxed),
        ):
            say(f"closed loop: {name} ({ROBOT}, {label}), {s.duration:g} s x {s.loop_rounds}")
            ticks.append(_rounds_row(name, f"default, {ROBOT}, {label}", scenario, s, swing))
        say(f"whole-body IK: {name} ({ROBOT}), {s.duration:g} s")
        result = simulate(base.replace(robot=ROBOT))
        timing = result.summary["timing"]
        ik.append(
            {
                "scenario": name,
                "ticks": int(result.log.size),
                **{f"ik_{k}": timing["ik"][f"{k2}_ms"] for k, k2 in _MSW},
                **{f"tick_{k}": timing["tick"][f"{k2}_ms"] for k, k2 in _MSW},
                "ik_over_tick": timing["ik"]["median_ms"] / timing["tick"]["median_ms"],
            }
        )
    return ticks, ik


#: (row suffix, summary.json timing key) of median, 99th percentile and worst.
_MSW = (("median", "median"), ("p99", "p99"), ("worst", "max"))


def _replay_row(label: str, r: ReplayTiming, reference: ReplayTiming | None) -> dict[str, Any]:
    row: dict[str, Any] = {"variant": label, "horizons": len(r.call)}
    for prefix, values in (("call", r.call), ("cpu", r.call_cpu), ("linearize", r.linearize), ("qp", r.qp)):
        row.update(_stats(prefix, values))
    row["ok"] = int(r.ok.sum())
    row["iterations_mean"] = float(np.mean(r.iterations))
    row["max_violation_worst"] = float(np.max(r.max_violation))
    if reference is not None:
        both = r.ok & reference.ok
        rel = np.abs(r.objective - reference.objective)[both] / np.maximum(
            np.abs(reference.objective[both]), 1e-12
        )
        row["objective_rel_diff_max"] = float(rel.max()) if rel.size else float("nan")
        if r.decisions is not None and reference.decisions is not None and both.any():
            row["decision_diff_max"] = float(np.max(np.abs(r.decisions[both] - reference.decisions[both])))
    return row


#: (label, change to the generator) of the structure section; the first is the default.
_STRUCTURE_VARIANTS: tuple[tuple[str, Callable[[WalkingGenerator], None] | None], ...] = (
    ("default: factored QP, feet eliminated", None),
    ("feet not eliminated", lambda g: setattr(g.sqp, "eliminate_feet", False)),
    ("general QP form (DAQP forms A R^-1 itself)", lambda g: setattr(g.sqp, "least_distance", False)),
)


def _middle(rounds: list[Any], key: Any) -> Any:
    """The middle one of ``rounds`` by ``key`` (the round least touched by the host's bursts)."""
    return sorted(rounds, key=key)[(len(rounds) - 1) // 2]


def _structure_rows(config: Any, ticks: list[RecordedTick], s: BenchSettings) -> list[dict[str, Any]]:
    """The ``structure`` section: one row per variant, then N = 64 with and without the reduction.

    The variants run in turn, ``s.loop_rounds`` times over, and each reports its middle round.
    """
    replays: list[list[ReplayTiming]] = [[] for _ in _STRUCTURE_VARIANTS]
    for _ in range(s.loop_rounds):
        for k, (_label, prepare) in enumerate(_STRUCTURE_VARIANTS):
            generator = WalkingGenerator(config)
            timing = replay(config, ticks, prepare=prepare, keep_decisions=True, generator=generator)
            replays[k].append(timing)
    chosen = [_middle(r, lambda t: float(np.median(t.call))) for r in replays]
    default = chosen[0]
    rows = []
    for (label, _prepare), timing in zip(_STRUCTURE_VARIANTS, chosen, strict=True):
        row = _replay_row(label, timing, None if timing is default else default)
        row["ratio_to_default"] = float(np.median(timing.call) / np.median(default.call))
        rows.append(row)
    scenario = load_scenario("paper-sim1")
    ticks_64, warmup_64 = s.preview_ticks(64)
    variants_64 = (
        ("N = 64 closed loop, feet eliminated (default)", None),
        ("N = 64 closed loop, feet not eliminated", _STRUCTURE_VARIANTS[1][1]),
    )
    points: list[list[Any]] = [[] for _ in variants_64]
    for _ in range(s.loop_rounds):
        for k, (_label, prepare) in enumerate(variants_64):
            points[k].append(
                preview_scaling(scenario, [64], lambda _N: ticks_64, lambda _N: warmup_64, prepare=prepare)[0]
            )
    middle = [_middle(p, lambda point: point.tick_ms) for p in points]
    for (label, _prepare), point in zip(variants_64, middle, strict=True):
        rows.append(
            {
                "variant": label,
                "horizons": point.ticks,
                "call_median": point.tick_ms,
                "call_p99": point.tick_p99_ms,
                "qp_median": point.qp_ms,
                "ratio_to_default": point.tick_ms / middle[0].tick_ms,
            }
        )
    return rows


def _spread(count: int, total: int, skip: int = 0) -> np.ndarray:
    """``count`` indices evenly over ``skip..total-1``."""
    count = max(1, min(count, total - skip))
    return np.unique(np.linspace(skip, total - 1, count).round().astype(int))


def run_benchmarks(
    settings: BenchSettings | None = None, progress: Callable[[str], None] | None = None
) -> BenchResult:
    """Run every section; ``progress`` receives one line per step."""
    s = settings or BenchSettings()
    say = progress or (lambda _line: None)
    t_start = time.perf_counter()
    env = environment()
    sections: dict[str, list[dict[str, Any]]] = {}
    raw: list[dict[str, Any]] = []

    # 1. Closed loop: each walk loop_rounds times, the middle round reported (host bursts last
    # seconds, sometimes two rounds in a row), with each tick's fastest round as the noise floor.
    rows, recorded = [], None
    for name, faithful in LOOP_CASES:
        say(
            f"closed loop: {name} ({'paper-faithful' if faithful else 'default'}), {s.duration:g} s"
            f" x {s.loop_rounds}"
        )
        scenario = load_scenario(name).replace(paper_faithful=faithful, duration=s.duration)
        first = recorded is None
        rounds = [time_closed_loop(scenario, record=first and k == 0) for k in range(s.loop_rounds)]
        if recorded is None:
            recorded, reference_scenario = rounds[0].ticks, scenario
        timing = _middle(rounds, lambda r: float(np.median(r.tick)))
        loop_row = _loop_row(name, faithful, timing)
        loop_row["rounds"] = len(rounds)
        loop_row.update(_stats("floor", np.min([r.tick_cpu for r in rounds], axis=0)))
        rows.append(loop_row)
        mode = "paper-faithful" if faithful else "default"
        raw += [
            {
                "scenario": name,
                "mode": mode,
                "tick": i,
                "tick_ms": timing.tick[i],
                "cpu_ms": timing.tick_cpu[i],
                "build_ms": timing.build[i],
                "linearize_ms": timing.linearize[i],
                "qp_ms": timing.qp[i],
                "iterations": int(timing.iterations[i]),
                "status": timing.status[i],
            }
            for i in range(len(timing.tick))
        ]
    for label, adapt, pushed in TIMING_CASES:
        say(f"closed loop: paper-sim1 ({label}), {s.duration:g} s x {s.loop_rounds}")
        rows.append(_rounds_row("paper-sim1", label, _timing_case(adapt, pushed, s.duration), s))
    robot_ticks, sections["wholebody"] = _robot_rows(s, say)
    sections["ticks"] = rows + robot_ticks
    assert recorded is not None
    config = run_config(reference_scenario)

    # 2. Backends on the same ticks.
    ticks: list[RecordedTick] = recorded if s.backend_ticks is None else recorded[: s.backend_ticks]
    rows, replays = [], {}
    for backend in available_backends():
        say(f"backends: {backend} on {len(ticks)} recorded ticks")
        replays[backend] = replay(dataclasses.replace(config, backend=backend), ticks, keep_decisions=True)
    reference = replays.get("daqp")
    for backend, r in replays.items():
        rows.append({"backend": backend, **_replay_row(backend, r, None if backend == "daqp" else reference)})
    sections["backends"] = rows

    # 3. Finite-difference gradients.
    fd_ticks = recorded[: s.fd_ticks]
    say(f"gradients: analytic and finite differences on {len(fd_ticks)} ticks")
    analytic = replay(config, fd_ticks, keep_decisions=True)
    numeric = replay(config, fd_ticks, prepare=use_finite_differences, keep_decisions=True)
    sections["gradients"] = [
        _replay_row("analytic", analytic, None),
        _replay_row("finite differences", numeric, analytic),
    ]

    # 3b. The structural speed-ups, each switched off in turn on the same ticks.
    say(f"structure: {len(fd_ticks)} ticks with each speed-up off; N = 64 with and without elimination")
    sections["structure"] = _structure_rows(config, fd_ticks, s)

    # 5 (first: the peers reuse its solutions). Converged against 2 iterations.
    realtime = replays.get("daqp") or replay(config, recorded, keep_decisions=True)
    if len(realtime.call) < len(recorded):
        realtime = replay(config, recorded, keep_decisions=True)
    chosen = _spread(s.convergence_horizons, len(recorded), skip=1)
    say(f"convergence: {len(chosen)} horizons to KKT 1e-6")
    conv = compare_convergence(
        WalkingGenerator(config),
        [recorded[i] for i in chosen],
        realtime.objective[chosen],
        realtime.max_violation[chosen],
    )
    row: dict[str, Any] = {"horizons": len(chosen), "converged": int(conv.converged.sum())}
    row.update(_stats("converged_ms", conv.converged_ms))
    row.update(_stats("realtime_ms", realtime.call[chosen]))
    row.update(
        {
            "iterations_median": float(np.median(conv.iterations)),
            "iterations_max": int(conv.iterations.max()),
            "stationarity_max": float(np.nanmax(conv.stationarity)),
            "stationarity_median": float(np.nanmedian(conv.stationarity)),
            "primal_max": float(np.max(conv.primal)),
            "complementarity_max": float(np.nanmax(conv.complementarity)),
            "objective_gap_median": float(np.median(conv.objective_gap)),
            "objective_gap_max": float(np.max(conv.objective_gap)),
            "realtime_violation_median": float(np.median(conv.realtime_violation)),
            "realtime_violation_max": float(np.max(conv.realtime_violation)),
        }
    )
    sections["convergence"] = [row]

    # 4. Peers on the same horizons.
    rows = []
    picks = _spread(s.ipopt_horizons, len(recorded), skip=1)
    ours = WalkingGenerator(config)
    conv_settings = converged_settings(config.sqp)
    ours_ms, ours_obj, ours_viol, ours_chi = [], [], [], []
    for i in picks:
        t0 = time.perf_counter()
        plan = ours.solve(recorded[i].horizon, start=recorded[i].start, settings=conv_settings)
        ours_ms.append(1e3 * (time.perf_counter() - t0))
        ours_obj.append(plan.objective)
        ours_viol.append(plan.max_violation)
        ours_chi.append(plan.decision)
    ours_ms_a, ours_obj_a = np.array(ours_ms), np.array(ours_obj)
    realtime_ms = realtime.call[picks]
    rows.append(
        {
            "solver": "vhwalkgen SQP, converged (1e-6)",
            "horizons": len(picks),
            **_stats("ms", ours_ms_a),
            "ratio_to_converged": 1.0,
            "ratio_to_realtime": float(np.median(ours_ms_a) / np.median(realtime_ms)),
            "objective_rel_median": 0.0,
            "objective_rel_max": 0.0,
            "violation_max": float(np.max(ours_viol)),
            "success": len(picks),
            "iterations_median": float("nan"),
        }
    )
    rows.append(
        {
            "solver": "vhwalkgen SQP, 2 iterations (real time)",
            "horizons": len(picks),
            **_stats("ms", realtime_ms),
            "ratio_to_converged": float(np.median(realtime_ms) / np.median(ours_ms_a)),
            "ratio_to_realtime": 1.0,
            "objective_rel_median": float(
                np.median((realtime.objective[picks] - ours_obj_a) / np.abs(ours_obj_a))
            ),
            "objective_rel_max": float(np.max((realtime.objective[picks] - ours_obj_a) / np.abs(ours_obj_a))),
            "violation_max": float(np.max(realtime.max_violation[picks])),
            "success": int(realtime.ok[picks].sum()),
            "iterations_median": float(np.median(realtime.iterations[picks])),
        }
    )
    for label, factory, count in (
        ("CasADi + IPOPT (exact Hessian, tol 1e-6)", IpoptPeer, len(picks)),
        ("SciPy SLSQP (finite differences)", SlsqpPeer, s.slsqp_horizons),
    ):
        if count <= 0:
            continue
        try:
            peer = factory(WalkingGenerator(config))
        except (ImportError, NotImplementedError) as error:
            rows.append({"solver": f"{label}: not run ({error})", "horizons": 0})
            continue
        subset = picks[_spread(count, len(picks))] if count < len(picks) else picks
        say(f"peers: {label} on {len(subset)} horizons")
        ms, rel, viol, ok, its = [], [], [], 0, []
        for i in subset:
            k = int(np.flatnonzero(picks == i)[0])
            res = peer.solve(recorded[i].horizon, recorded[i].start)
            ms.append(res.wall_ms)
            rel.append((res.objective - ours_obj_a[k]) / abs(ours_obj_a[k]))
            viol.append(res.max_violation)
            ok += int(res.success)
            its.append(res.iterations)
        ms_a = np.array(ms)
        index = np.searchsorted(picks, subset)
        rows.append(
            {
                "solver": label,
                "horizons": len(subset),
                **_stats("ms", ms_a),
                "ratio_to_converged": float(np.median(ms_a) / np.median(ours_ms_a[index])),
                "ratio_to_realtime": float(np.median(ms_a) / np.median(realtime_ms[index])),
                "objective_rel_median": float(np.median(rel)),
                "objective_rel_max": float(np.max(rel)),
                "violation_max": float(np.max(viol)),
                "success": ok,
                "iterations_median": float(np.median(its)),
                "build_ms": getattr(peer, "build_ms", float("nan")),
            }
        )
    sections["peers"] = rows

    # 6. Scaling.
    base = load_scenario("paper-sim1")
    points = preview_scaling(
        base,
        s.preview_sizes,
        lambda N: s.preview_ticks(N)[0],
        lambda N: s.preview_ticks(N)[1],
        progress=lambda x: say(f"scaling: {x}"),
    )
    steps = step_scaling(
        base, s.step_counts, s.step_ticks[0], s.step_ticks[1], progress=lambda x: say(f"scaling: {x}")
    )
    sections["scaling"] = [p.__dict__ for p in points + steps]
    fits = []
    for label, group in (("N", points), ("steps", steps)):
        ok_points = [p for p in group if p.statuses.get("qp_failure", 0) + p.statuses.get("fallback", 0) == 0]
        for cost in ("tick_ms", "qp_ms", "outside_ms"):
            g = growth_of(ok_points, "value", cost)
            fits.append(
                {
                    "over": label,
                    "cost": cost,
                    "exponent": g.exponent,
                    "scale": g.scale,
                    "points": ", ".join(str(p.value) for p in ok_points),
                }
            )
        g = growth_of(ok_points, "variables", "qp_ms")
        fits.append(
            {
                "over": f"{label} (as n)",
                "cost": "qp_ms",
                "exponent": g.exponent,
                "scale": g.scale,
                "points": ", ".join(str(p.variables) for p in ok_points),
            }
        )
    sections["growth"] = fits

    settings_dict = {k: v for k, v in s.__dict__.items() if not callable(v)}
    settings_dict["preview_ticks"] = {N: s.preview_ticks(N) for N in s.preview_sizes}
    return BenchResult(env, settings_dict, sections, raw, time.perf_counter() - t_start)
