"""The benchmark's report: ``report.md`` for people, ``results.csv`` and ``ticks.csv`` for tools."""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from vhwalkgen.benchmark.suite import BenchResult

__all__ = ["write_report", "markdown", "targets"]

#: Identifying (non-numeric) fields of each section's rows, in CSV order.
_KEYS = {
    "ticks": ("scenario", "mode"),
    "backends": ("backend",),
    "gradients": ("variant",),
    "structure": ("variant",),
    "peers": ("solver",),
    "convergence": (),
    "wholebody": ("scenario",),
    "scaling": ("label", "value"),
    "growth": ("over", "cost"),
    "instructions": ("scenario", "mode"),
    "compare": ("scenario", "mode"),
}


def _f(x: Any, digits: int = 3) -> str:
    if isinstance(x, str):
        return x
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "n/a"
    if isinstance(x, (int,)) and not isinstance(x, bool):
        return str(x)
    x = float(x)
    if x != 0 and (abs(x) < 10 ** (-digits) or abs(x) >= 1e6):
        return f"{x:.2e}"
    return f"{x:.{digits}f}"


def _msp(row: dict[str, Any], prefix: str) -> str:
    return " / ".join(_f(row.get(f"{prefix}_{k}")) for k in ("median", "p99", "worst"))


def _table(header: Sequence[str], lines: Sequence[Sequence[str]]) -> str:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(line) + " |" for line in lines]
    return "\n".join(out) + "\n"


def targets(result: BenchResult) -> list[tuple[str, str, str, bool | None]]:
    """``(target, measured, how, met)`` for each target of issue 4 (``met`` is None when not measured)."""
    sec = result.sections
    out: list[tuple[str, str, str, bool | None]] = []
    ref = next(
        (r for r in sec.get("ticks", []) if r["scenario"] == "paper-sim1" and r["mode"] == "default"), None
    )
    if ref:
        out.append(
            (
                "whole tick, N = 16, 2 iterations: median < 0.3 ms",
                f"{_f(ref['tick_median'])} ms",
                "paper-sim1, default mode, closed loop",
                ref["tick_median"] < 0.3,
            )
        )
        floor = (
            f"; per-tick CPU floor over {ref['rounds']} rounds: median {_f(ref['floor_median'])}, "
            f"p99 {_f(ref['floor_p99'])}, worst {_f(ref['floor_worst'])} ms"
            if "floor_median" in ref
            else ""
        )
        out.append(
            (
                "99th percentile < 0.6 ms",
                f"{_f(ref['tick_p99'])} ms",
                "same ticks" + floor,
                ref["tick_p99"] < 0.6,
            )
        )
        out.append(
            (
                f"worst over the walk ({ref['ticks']} ticks) < 1 ms",
                f"{_f(ref['tick_worst'])} ms wall, {_f(ref['cpu_worst'])} ms CPU",
                "same ticks; host not idle",
                ref["tick_worst"] < 1.0,
            )
        )
        out.append(
            (
                "everything outside the QP solver <= half the QP time",
                f"{_f(ref['outside_median'])} ms vs QP {_f(ref['qp_median'])} ms (ratio "
                f"{_f(ref['outside_over_qp'], 2)})",
                "medians per tick",
                ref["outside_over_qp"] <= 0.5,
            )
        )
    conv = next(iter(sec.get("convergence", [])), None)
    if conv:
        out.append(
            (
                "converged (KKT 1e-6), N = 16: median < 1 ms",
                f"{_f(conv['converged_ms_median'])} ms",
                f"{conv['horizons']} recorded horizons",
                conv["converged_ms_median"] < 1.0,
            )
        )
    ipopt = next(
        (r for r in sec.get("peers", []) if r["solver"].startswith("CasADi") and r.get("horizons")), None
    )
    if ipopt:
        out.append(
            (
                "converged >= 10x faster than IPOPT",
                f"{_f(ipopt['ratio_to_converged'], 1)}x",
                f"median times, {ipopt['horizons']} horizons, CasADi build excluded",
                ipopt["ratio_to_converged"] >= 10,
            )
        )
        out.append(
            (
                "2-iteration solve >= 30x faster than IPOPT",
                f"{_f(ipopt['ratio_to_realtime'], 1)}x",
                "same horizons",
                ipopt["ratio_to_realtime"] >= 30,
            )
        )
    n64 = next((r for r in sec.get("scaling", []) if r["label"] == "N" and r["value"] == 64), None)
    if n64:
        out.append(
            (
                "N = 64 within 5 ms per tick",
                f"{_f(n64['tick_ms'])} ms median (QP {_f(n64['qp_ms'])} ms)",
                f"{n64['ticks']} closed-loop ticks",
                n64["tick_ms"] <= 5.0,
            )
        )
    return out


def markdown(result: BenchResult, command: str) -> str:
    """The report as Markdown."""
    sec, env = result.sections, result.environment
    md = io.StringIO()
    w = md.write
    w("# vhwalkgen benchmark\n\n")
    w(
        f"Produced by `{command}` in {result.wall_s:.0f} s. Times in ms: median / 99th percentile / worst; "
        "wall clock unless marked CPU (thread time). The host is shared: maxima are the host's as "
        "much as ours.\n\n"
    )
    w(_table(("item", "value"), [(k, v) for k, v in env.items()]))
    w("\n## Targets of issue 4\n\n")
    w(
        _table(
            ("target", "measured", "how", "met"),
            [
                (t, m, h, "n/a" if ok is None else ("yes" if ok else "**no**"))
                for t, m, h, ok in targets(result)
            ],
        )
    )
    w("\n## 1. Per control tick, closed loop\n\n")
    w(
        "Build: the controller's horizon and the generator's tick data. Linearise: constraint evaluation, "
        "Jacobians, line search and checks, preparing the QPs (the foot reduction) and mapping their "
        "solutions back. QP: inside the backend. Outside QP: whole tick minus QP. Each walk ran "
        "several times (rounds); the middle round by median tick is shown, and CPU floor is each "
        "tick's fastest CPU time over the rounds (the walks are deterministic, so what is left there "
        "is the tick's own cost, not the host's).\n\n"
    )
    w(
        _table(
            (
                "scenario",
                "mode",
                "ticks",
                "whole tick",
                "CPU",
                "CPU floor",
                "build",
                "linearise",
                "QP",
                "outside QP",
                "tick / QP",
                "SQP its",
                "statuses",
            ),
            [
                (
                    r["scenario"],
                    r["mode"],
                    str(r["ticks"]),
                    _msp(r, "tick"),
                    _msp(r, "cpu"),
                    _msp(r, "floor") if "floor_median" in r else "n/a",
                    _msp(r, "build"),
                    _msp(r, "linearize"),
                    _msp(r, "qp"),
                    _f(r["outside_median"]),
                    _f(r["tick_over_qp"], 2),
                    _f(r["iterations_mean"], 2),
                    ", ".join(f"{k} {v}" for k, v in r["statuses"].items()),
                )
                for r in sec["ticks"]
            ],
        )
    )
    if sec.get("wholebody"):
        w("\n### The whole-body IK beside the tick\n\n")
        w(
            "With a robot, the rows above marked with its name walk with the robot's sole, COM height and "
            "mass, and in double support the soles' hull; \"reach on\" with its legs' reach rows "
            '(docs/robot.md), "reach off" the same walk without them, "double-support box" with the '
            "reach rows and the former sliding sole box in double support instead of the hull. Below, "
            "the same walks with the whole-body inverse kinematics (joint "
            "trajectories, `joints.csv`): its own time per control tick, which runs beside the "
            "generator's tick, not inside it.\n\n"
        )
        w(
            _table(
                ("scenario", "ticks", "IK per tick", "generator tick", "IK / tick (median)"),
                [
                    (
                        r["scenario"],
                        str(r["ticks"]),
                        _msp(r, "ik") if "ik_median" in r else "n/a",
                        _msp(r, "tick") if "tick_median" in r else "n/a",
                        _f(r.get("ik_over_tick"), 2),
                    )
                    for r in sec["wholebody"]
                ],
            )
        )
    w("\n## 2. QP backends on the same ticks\n\n")
    w(
        "paper-sim1 (default mode): the horizons and starts recorded in the walk above, solved in "
        "order by each "
        "backend (each with its own warm start). Call: the generator's whole `solve`.\n\n"
    )
    w(
        _table(
            (
                "backend",
                "horizons",
                "call",
                "QP",
                "ok",
                "objective rel. diff to daqp (max)",
                "decision diff to daqp (max)",
                "worst violation",
            ),
            [
                (
                    r["backend"],
                    str(r["horizons"]),
                    _msp(r, "call"),
                    _msp(r, "qp"),
                    str(r["ok"]),
                    _f(r.get("objective_rel_diff_max")),
                    _f(r.get("decision_diff_max")),
                    _f(r["max_violation_worst"]),
                )
                for r in sec["backends"]
            ],
        )
    )
    w("\n## 3. Analytic against finite-difference constraint Jacobians\n\n")
    w(
        "Same SQP, same ticks; forward differences (n + 1 evaluations of the nonlinear rows per "
        "linearisation).\n\n"
    )
    w(
        _table(
            (
                "Jacobians",
                "horizons",
                "solved",
                "call",
                "linearise",
                "objective rel. diff (max)",
                "decision diff (max)",
            ),
            [
                (
                    r["variant"],
                    str(r["horizons"]),
                    str(r["ok"]),
                    _msp(r, "call"),
                    _msp(r, "linearize"),
                    _f(r.get("objective_rel_diff_max")),
                    _f(r.get("decision_diff_max")),
                )
                for r in sec["gradients"]
            ],
        )
    )
    if sec.get("structure"):
        w("\n### 3b. The structure's speed-ups, side by side\n\n")
        w(
            "The same ticks again with one speed-up switched off per row (see docs/benchmarks.md), then "
            "paper-sim1 in closed loop at N = 64 with and without the foot elimination. Ratio: median "
            "time over the default's, measured in this run.\n\n"
        )
        w(
            _table(
                ("variant", "horizons", "call", "QP", "x default", "decision diff (max)"),
                [
                    (
                        r["variant"],
                        str(r["horizons"]),
                        _msp(r, "call"),
                        _msp(r, "qp"),
                        _f(r.get("ratio_to_default"), 2),
                        _f(r.get("decision_diff_max")),
                    )
                    for r in sec["structure"]
                ],
            )
        )
    w("\n## 4. The same horizons, other tools\n\n")
    w(
        "Horizons spread over the paper-sim1 walk, each solver from the walk's start. Objective: relative "
        "excess over our converged solution's. Ratios: the peer's median time over ours (converged, "
        "2-iteration).\n\n"
    )
    w(
        _table(
            (
                "solver",
                "horizons",
                "time per horizon",
                "x ours converged",
                "x ours 2-it",
                "objective rel. (median / max)",
                "worst violation",
                "success",
                "iterations (median)",
            ),
            [
                (
                    r["solver"],
                    str(r.get("horizons", 0)),
                    _msp(r, "ms") if r.get("horizons") else "",
                    _f(r.get("ratio_to_converged"), 1),
                    _f(r.get("ratio_to_realtime"), 1),
                    f"{_f(r.get('objective_rel_median'))} / {_f(r.get('objective_rel_max'))}"
                    if r.get("horizons")
                    else "",
                    _f(r.get("violation_max")),
                    str(r.get("success", "")),
                    _f(r.get("iterations_median"), 1),
                )
                for r in sec["peers"]
            ],
        )
    )
    ipopt = next((r for r in sec["peers"] if r["solver"].startswith("CasADi") and r.get("horizons")), None)
    if ipopt:
        w(
            f"\nCasADi's one-off build of the parametric problem (excluded above): "
            f"{_f(ipopt['build_ms'], 1)} ms.\n"
        )
    c = sec["convergence"][0]
    w("\n## 5. Converged against 2 iterations\n\n")
    w(
        f"{c['horizons']} horizons; converged = step and violations <= 1e-6 ({c['converged']} reached it). "
        "KKT residual at the converged point (one more QP there gives the multipliers).\n\n"
    )
    w(
        _table(
            ("quantity", "value"),
            [
                ("converged solve [ms]", _msp(c, "converged_ms")),
                ("2-iteration solve on the same horizons [ms]", _msp(c, "realtime_ms")),
                (
                    "SQP iterations to converge (median / max)",
                    f"{_f(c['iterations_median'], 1)} / {c['iterations_max']}",
                ),
                (
                    "KKT stationarity, relative (median / max)",
                    f"{_f(c['stationarity_median'])} / {_f(c['stationarity_max'])}",
                ),
                ("KKT primal residual (max)", _f(c["primal_max"])),
                ("KKT complementarity (max)", _f(c["complementarity_max"])),
                (
                    "2-iteration objective gap, relative (median / max)",
                    f"{_f(c['objective_gap_median'])} / {_f(c['objective_gap_max'])}",
                ),
                (
                    "2-iteration max constraint violation (median / max)",
                    f"{_f(c['realtime_violation_median'])} / {_f(c['realtime_violation_max'])}",
                ),
            ],
        )
    )
    w("\n## 6. Scaling\n\n")
    w(
        "Closed loop, paper-sim1 default mode, 0.2 s standing start; N: preview steps of 0.1 s; "
        "steps: k steps "
        "inside the 1.6 s preview (shorter steps at the same speed).\n\n"
    )
    w(
        _table(
            (
                "varies",
                "value",
                "N",
                "M",
                "n",
                "m",
                "ticks",
                "tick median",
                "tick p99",
                "QP median",
                "outside QP",
                "statuses",
            ),
            [
                (
                    r["label"],
                    str(r["value"]),
                    str(r["steps"]),
                    str(r["phases"]),
                    str(r["variables"]),
                    str(r["rows"]),
                    str(r["ticks"]),
                    _f(r["tick_ms"]),
                    _f(r["tick_p99_ms"]),
                    _f(r["qp_ms"]),
                    _f(r["outside_ms"]),
                    ", ".join(f"{k} {v}" for k, v in r["statuses"].items()),
                )
                for r in sec["scaling"]
            ],
        )
    )
    w(
        "\nFitted growth (least squares in log-log over the points without failures): cost ~ "
        "size^exponent.\n\n"
    )
    w(
        _table(
            ("over", "cost", "exponent", "points"),
            [(r["over"], r["cost"], _f(r["exponent"], 2), r["points"]) for r in sec["growth"]],
        )
    )
    if "instructions" in sec:
        w("\n## 7. Instructions per tick (valgrind callgrind)\n\n")
        w(
            "Noise-free cost: the difference of two `simulate` runs (20 and 420 ticks, logging "
            "included) over 400 ticks, with one BLAS thread. A one-tick run under valgrind first "
            "fills Numba's cache for valgrind's CPU, so that both counted runs load the kernels "
            "alike.\n\n"
        )
        w(
            _table(
                ("scenario", "mode", "instructions per tick"),
                [
                    (
                        r["scenario"],
                        r["mode"],
                        _f(r["instructions_per_tick"] / 1e6, 2) + " M",
                    )
                    for r in sec["instructions"]
                ],
            )
        )
    if "compare" in sec:
        rows = sec["compare"]
        w(f"\n## 8. Before/after: this tree against {rows[0]['against']}\n\n")
        w("The same walks in alternating processes, medians over the rounds; wall clock, CPU agrees.\n\n")
        w(
            _table(
                (
                    "scenario",
                    "mode",
                    "tick before",
                    "tick after",
                    "ratio",
                    "CPU ratio",
                    "QP before / after",
                    "end state difference",
                ),
                [
                    (
                        r["scenario"],
                        r["mode"],
                        " / ".join(_f(r[f"before_tick_{k}"]) for k in ("median", "p99", "worst")),
                        " / ".join(_f(r[f"after_tick_{k}"]) for k in ("median", "p99", "worst")),
                        _f(r["ratio"], 2),
                        _f(r["cpu_ratio"], 2),
                        f"{_f(r['before_qp_median'])} / {_f(r['after_qp_median'])}",
                        _f(r["final_state_difference"]),
                    )
                    for r in rows
                ],
            )
        )
    return md.getvalue()


def _csv_rows(result: BenchResult) -> list[dict[str, Any]]:
    rows = []
    for section, items in result.sections.items():
        keys = _KEYS.get(section, ())
        for item in items:
            case = " ".join(str(item[k]) for k in keys if k in item)
            for metric, value in item.items():
                if metric in keys or isinstance(value, (dict, str)):
                    continue
                rows.append({"section": section, "case": case, "metric": metric, "value": value})
    for key, value in result.environment.items():
        rows.append({"section": "environment", "case": "", "metric": key, "value": value})
    return rows


def write_report(result: BenchResult, out: Path, command: str) -> list[Path]:
    """Write ``report.md``, ``results.csv`` and ``ticks.csv`` into ``out``; returns the paths."""
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / "report.md", out / "results.csv", out / "ticks.csv"]
    paths[0].write_text(markdown(result, command))
    with paths[1].open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=["section", "case", "metric", "value"])
        writer.writeheader()
        writer.writerows(_csv_rows(result))
    with paths[2].open("w", newline="") as handle:
        fields = list(result.raw_ticks[0]) if result.raw_ticks else ["tick"]
        writer = csv.DictWriter(handle, fieldnames=fields)
        writer.writeheader()
        writer.writerows(result.raw_ticks)
    return paths
