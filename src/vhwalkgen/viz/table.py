"""The timing table in the layout of the paper's Table II."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

__all__ = ["timing_table"]

PAPER_ROWS = (
    ("Paper Sim 1 (C++, i7-4770)", 0.1, 2, 3.83, 2.31, 4.51),
    ("Paper Sim 2 (C++, i7-4770)", 0.04, 2, 4.01, 2.51, 4.81),
)


def timing_table(rows: Sequence[tuple[str, dict[str, Any]]], *, with_paper: bool = True) -> str:
    """Markdown table: ZMP bound, SQP runs, average/min/max tick time (building + solving) [ms].

    Args:
        rows: ``(label, summary)`` pairs, ``summary`` as in ``summary.json``.
        with_paper: Add the paper's own rows for comparison.
    """
    lines = [
        "| Simulation | ZMP bound [m] | SQP runs | Avg [ms] | Min [ms] | Max [ms] | Median [ms] | p99 [ms] "
        "| ZMP worst excursion [mm] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for label, s in rows:
        bound = max(abs(b) for b in s["scenario"]["bounds"]["zmp_x"])
        tick = s["timing"]["tick"]
        lines.append(
            f"| {label} | {bound:g} | {s['scenario']['sqp']['max_iterations']} | {tick['mean_ms']:.3f} | "
            f"{tick['min_ms']:.3f} | {tick['max_ms']:.3f} | {tick['median_ms']:.3f} | {tick['p99_ms']:.3f} | "
            f"{1e3 * s['zmp_excursion']['worst_m']:.2f} |"
        )
    if with_paper:
        for label, bound, runs, avg, low, high in PAPER_ROWS:
            lines.append(f"| {label} | {bound:g} | {runs} | {avg:.2f} | {low:.2f} | {high:.2f} | - | - | - |")
    return "\n".join(lines) + "\n"
