"""One self-contained HTML report of a run (plotly, the ``report`` extra).

plotly.js is inlined once, so the file opens offline and can be mailed. Sections: the scenario,
the outcome (``summary["outcome"]`` when the run has one), the COM in 3D and per axis with its
reference, the ZMP against the support region per axis, the footholds planned vs landed from
above, the COM height over the terrain, the tick times and the Table II row; pushes are marked
on every time axis. With a second run, each section shows both side by side.

Every text that comes from a scenario file (names, descriptions, outcome strings) is escaped.
"""

from __future__ import annotations

import html
import json
from pathlib import Path
from typing import Any

import numpy as np

from vhwalkgen._extras import require
from vhwalkgen.io.atomic import write_atomic
from vhwalkgen.viz.scene import (
    FOOT_SIZE,
    RunData,
    box_outline,
    extent,
    landed_footholds,
    planned_footholds,
    pushes,
)
from vhwalkgen.viz.table import timing_table

__all__ = ["write_report", "report_html", "require_plotly", "support_extent"]

PLOT_HEIGHT = 420
COLOURS = {
    "com": "#222222",
    "ref": "#999999",
    "zmp": "#2ca02c",
    "left": "#1f77b4",
    "right": "#d62728",
    "push": "#e6007a",
}


def require_plotly() -> Any:
    """Import plotly, or explain how to install it."""
    return require("plotly.graph_objects", "report", "report")


def _esc(text: Any) -> str:
    return html.escape(str(text), quote=True)


def support_extent(data: RunData) -> dict[str, np.ndarray]:
    """Per tick, the support region's extent along world x and y [m].

    Returns:
        ``{"x_min", "x_max", "y_min", "y_max"}``, each ``(ticks,)``: the bounding interval of the
        region (the ZMP box around the support centre turned by ``support_yaw``; in double support
        the hull of both feet's boxes).
    """
    log = data.log

    def boxes(prefix: str) -> np.ndarray:  # (ticks, 4, 2)
        centres = np.column_stack([log[f"{prefix}_x"], log[f"{prefix}_y"]])
        return box_outline(centres, log[f"{prefix}_yaw"], *data.zmp_bounds)

    single, double = boxes("support"), (log["support"] == "double")[:, None, None]
    corners = np.where(
        double, np.concatenate([boxes("left"), boxes("right")], axis=1), np.tile(single, (1, 2, 1))
    )
    low, high = corners.min(axis=1), corners.max(axis=1)
    return {"x_min": low[:, 0], "x_max": high[:, 0], "y_min": low[:, 1], "y_max": high[:, 1]}


def _push_lines(fig: Any, data: RunData, rows: int = 1) -> None:
    """Mark each push on the time axes of ``fig`` (a vertical line, or a band for a force), and a fall."""
    cells = [{"row": row, "col": 1} for row in range(1, rows + 1)] if rows > 1 else [{}]
    fall = data.summary.get("fall") or {}
    if isinstance(fall.get("time"), (int, float)):
        for cell in cells:
            fig.add_vline(x=fall["time"], line_color="#cf222e", line_width=2, **cell)
        fig.add_annotation(
            x=fall["time"], y=0.0, yref="paper", text="fell", showarrow=False, font={"color": "#cf222e"}
        )
    for push in pushes(data):
        for cell in cells:
            if push.end > push.start:
                fig.add_vrect(
                    x0=push.start, x1=push.end, fillcolor=COLOURS["push"], opacity=0.15, line_width=0, **cell
                )
            else:
                fig.add_vline(x=push.start, line_color=COLOURS["push"], line_dash="dot", **cell)
        font = {"color": COLOURS["push"]}
        fig.add_annotation(
            x=push.start, y=1.0, yref="paper", text=_esc(push.label), showarrow=False, font=font
        )


def _layout(fig: Any, title: str, height: int = PLOT_HEIGHT) -> Any:
    fig.update_layout(
        title={"text": _esc(title), "font": {"size": 14}},
        height=height,
        margin={"l": 55, "r": 15, "t": 60, "b": 45},
        legend={"orientation": "h", "y": -0.15},
        template="plotly_white",
    )
    return fig


def _line(go: Any, x: Any, y: Any, name: str, colour: str, **style: Any) -> Any:
    """A 2-D line trace: ``style`` goes into its ``line`` (``dash``, ``width``)."""
    return go.Scatter(x=x, y=y, name=name, line={"color": colour, **style})


def _time_axes(fig: Any, data: RunData, axes: str, title: str, height: int) -> Any:
    """Label ``fig``'s one row per axis of ``axes`` (``[m]``) over time, mark the pushes, lay it out."""
    for row, axis in enumerate(axes, start=1):
        fig.update_yaxes(title_text=f"{axis} [m]", row=row, col=1)
    fig.update_xaxes(title_text="t [s]", row=len(axes), col=1)
    _push_lines(fig, data, rows=len(axes))
    return _layout(fig, f"{data.name}: {title}", height)


def figure_com_3d(data: RunData) -> Any:
    """The COM path and its reference in 3D over the terrain, the landed footholds and the pushes."""
    go = require_plotly()
    log = data.log
    (xa, xb), (ya, yb) = extent(data, margin=0.3)
    gx, gy = np.meshgrid(np.linspace(xa, xb, 80), np.linspace(ya, yb, 30))
    gz = np.asarray(data.terrain.height(gx.ravel(), gy.ravel())).reshape(gx.shape)
    fig = go.Figure()
    surface = {
        "colorscale": "Greens",
        "showscale": False,
        "opacity": 0.7,
        "name": "terrain",
        "hoverinfo": "skip",
    }
    fig.add_trace(go.Surface(x=gx, y=gy, z=gz, **surface))

    def path(xyz: Any, mode: str, name: str, **style: Any) -> None:
        fig.add_trace(go.Scatter3d(x=xyz[0], y=xyz[1], z=xyz[2], mode=mode, name=name, **style))

    for prefix, name, line in (
        ("com", "COM", {"color": COLOURS["com"], "width": 5}),
        ("com_ref", "COM reference", {"color": COLOURS["ref"], "width": 3, "dash": "dash"}),
    ):
        path([log[f"{prefix}_{a}"] for a in "xyz"], "lines", name, line=line)
    for side in ("left", "right"):
        feet = [f.position for f in landed_footholds(log) if f.side == side]
        if feet:
            marker = {"size": 4, "color": COLOURS[side]}
            path(np.array(feet).T, "markers", f"{side} foot landed", marker=marker)
    for push in pushes(data):
        arrow = {
            "line": {"color": COLOURS["push"], "width": 8},
            "marker": {"size": [0, 6], "color": COLOURS["push"]},
        }
        ends = list(zip(push.origin, push.origin + push.vector, strict=True))
        path(ends, "lines+markers", _esc(push.label), showlegend=True, **arrow)
    dz = max(float(np.ptp(gz)), float(log["com_z"].max() - gz.min()), 0.5)
    scale = max(xb - xa, yb - ya, dz)
    ratio = {"x": 2.0 * (xb - xa) / scale, "y": 2.0 * (yb - ya) / scale, "z": max(2.0 * dz / scale, 0.5)}
    fig.update_layout(
        scene={
            "aspectmode": "manual",
            "aspectratio": ratio,
            "camera": {"eye": {"x": -1.0, "y": -1.6, "z": 0.9}},
            "xaxis_title": "x [m]",
            "yaxis_title": "y [m]",
            "zaxis_title": "z [m]",
        }
    )
    return _layout(fig, f"{data.name}: COM in 3D with its reference, over the terrain", 520)


def figure_com_axes(data: RunData) -> Any:
    """COM x, y, z against time with the reference."""
    go = require_plotly()
    from plotly.subplots import make_subplots

    log = data.log
    fig = make_subplots(rows=3, cols=1, shared_xaxes=True, vertical_spacing=0.05)
    for row, axis in enumerate("xyz", start=1):
        for key, name, group, style in (
            (f"com_{axis}", "COM", "com", {}),
            (f"com_ref_{axis}", "reference", "ref", {"dash": "dash"}),
        ):
            trace = _line(go, log["t"], log[key], name, COLOURS[group], **style)
            fig.add_trace(trace.update(showlegend=row == 1, legendgroup=group), row=row, col=1)
    return _time_axes(fig, data, "xyz", "COM per axis (x, y, z) and its reference vs time", 620)


def figure_zmp(data: RunData) -> Any:
    """ZMP x and y against time, inside the support region's extent along each axis."""
    go = require_plotly()
    from plotly.subplots import make_subplots

    log, band = data.log, support_extent(data)
    fig = make_subplots(rows=2, cols=1, shared_xaxes=True, vertical_spacing=0.07)
    edge = {"width": 0, "shape": "hv"}
    for row, axis in enumerate("xy", start=1):
        t, first = log["t"], row == 1
        upper = go.Scatter(x=t, y=band[f"{axis}_max"], line=edge, showlegend=False, hoverinfo="skip")
        lower = go.Scatter(
            x=t, y=band[f"{axis}_min"], fill="tonexty", fillcolor="rgba(148,103,189,0.25)", line=edge
        )
        lower.update(name="support region", showlegend=first)
        zmp = _line(go, t, log[f"zmp_{axis}"], "ZMP", COLOURS["zmp"]).update(showlegend=first)
        for trace, group in ((upper, "band"), (lower, "band"), (zmp, "zmp")):
            fig.add_trace(trace.update(legendgroup=group), row=row, col=1)
    return _time_axes(fig, data, "xy", "ZMP vs the support region, per axis (x, y) vs time", 520)


def _outline_trace(go: Any, footholds: list[Any], side: str, name: str, dash: str, width: float) -> Any:
    length, width_m = FOOT_SIZE
    xs: list[float | None] = []
    ys: list[float | None] = []
    for f in footholds:
        if f.side != side:
            continue
        corners = box_outline(
            f.position[:2], f.yaw, (-0.5 * length, 0.5 * length), (-0.5 * width_m, 0.5 * width_m)
        )
        closed = np.vstack([corners, corners[:1]])
        xs += [*closed[:, 0].tolist(), None]
        ys += [*closed[:, 1].tolist(), None]
    return _line(go, xs, ys, name, COLOURS[side], dash=dash, width=width).update(mode="lines")


def figure_footholds(data: RunData) -> Any:
    """Top view: footholds planned (dashed) and landed (solid), the COM and ZMP paths, the pushes."""
    go = require_plotly()
    log = data.log
    planned, landed = planned_footholds(data.summary), landed_footholds(log)
    fig = go.Figure()
    for side in ("left", "right"):
        fig.add_trace(_outline_trace(go, planned, side, f"{side} planned", "dash", 1))
        fig.add_trace(_outline_trace(go, landed, side, f"{side} landed", "solid", 2.5))
    for key, name, width in (("zmp", "ZMP", 1), ("com", "COM", 2)):
        trace = _line(go, log[f"{key}_x"], log[f"{key}_y"], name, COLOURS[key], width=width)
        fig.add_trace(trace.update(mode="lines"))
    for push in pushes(data):
        (x0, y0), (x1, y1) = push.origin[:2], push.origin[:2] + push.vector[:2]
        axes = {"xref": "x", "yref": "y", "axref": "x", "ayref": "y"}
        style = {"arrowhead": 3, "arrowcolor": COLOURS["push"], "font": {"color": COLOURS["push"]}}
        fig.add_annotation(x=x1, y=y1, ax=x0, ay=y0, showarrow=True, text=_esc(push.label), **axes, **style)
    fig.update_xaxes(title_text="x [m]")
    fig.update_yaxes(title_text="y [m]", scaleanchor="x", scaleratio=1)
    return _layout(fig, f"{data.name}: footholds planned (dashed) vs landed (solid), top view", 520)


def figure_height(data: RunData) -> Any:
    """COM height above the terrain under it, and above the support centre (with its bounds)."""
    go = require_plotly()
    log = data.log
    ground = np.asarray(data.terrain.height(log["com_x"], log["com_y"]), dtype=float)
    fig = go.Figure()
    fig.add_trace(_line(go, log["t"], log["com_z"] - ground, "COM z - terrain under the COM", COLOURS["com"]))
    centre = log["com_z"] - log["support_z"]
    fig.add_trace(_line(go, log["t"], centre, "COM z - support centre z", COLOURS["ref"]))
    for value in data.summary.get("scenario", {}).get("bounds", {}).get("com_height") or ():
        fig.add_hline(y=value, line_dash="dot", line_color="#9467bd", annotation_text=f"bound {value:g} m")
    _push_lines(fig, data)
    fig.update_xaxes(title_text="t [s]")
    fig.update_yaxes(title_text="height [m]")
    return _layout(fig, f"{data.name}: COM height over the terrain vs time")


def figure_ticks(data: RunData) -> Any:
    """Histogram of the tick time (building + solving) with the control period."""
    go = require_plotly()
    total = data.log["build_ms"] + data.log["solve_ms"]
    fig = go.Figure(go.Histogram(x=total, nbinsx=60, name="ticks", marker={"color": "#1f77b4"}))
    period = 1e3 * data.tick
    fig.add_vline(
        x=period, line_dash="dash", line_color="#d62728", annotation_text=f"tick period {period:g} ms"
    )
    fig.update_xaxes(title_text="tick time: build + solve [ms]")
    fig.update_yaxes(title_text="ticks")
    return _layout(fig, f"{data.name}: tick time histogram ({len(total)} ticks)")


FIGURES = (
    ("com3d", "COM in 3D", figure_com_3d),
    ("com", "COM per axis", figure_com_axes),
    ("zmp", "ZMP and the support region", figure_zmp),
    ("footholds", "Footholds planned vs landed", figure_footholds),
    ("height", "COM height over the terrain", figure_height),
    ("ticks", "Tick times", figure_ticks),
)


def _table(rows: list[tuple[str, Any]]) -> str:
    body = "".join(f"<tr><th>{_esc(k)}</th><td>{_esc(v)}</td></tr>" for k, v in rows)
    return f"<table class='kv'>{body}</table>"


def _details(summary: str, value: Any) -> str:
    """``value`` as indented JSON, folded under ``summary``."""
    text = html.escape(json.dumps(value, indent=2, default=str))
    return f"<details><summary>{summary}</summary><pre>{text}</pre></details>"


def _scenario_html(data: RunData) -> str:
    s = data.summary.get("scenario", {})
    horizon = s.get("horizon", {})
    disturbances = s.get("disturbance", []) or []
    rows = [
        ("name", data.name),
        ("description", data.description),
        ("folder", data.folder.name),
        ("mode", "paper-faithful" if s.get("paper_faithful") else "ZMP kept inside"),
        ("duration [s]", s.get("duration")),
        ("tick [s]", s.get("tick")),
        ("horizon", f"N = {horizon.get('steps')}, dt = {horizon.get('dt')} s, M = {horizon.get('phases')}"),
        ("terrain", json.dumps(s.get("terrain"))[:300]),
        ("ZMP box [m]", f"x {s.get('bounds', {}).get('zmp_x')}, y {s.get('bounds', {}).get('zmp_y')}"),
        ("pushes", "; ".join(p.label for p in pushes(data)) or "none"),
        ("disturbance entries", len(disturbances)),
    ]
    return _table(rows) + _details("the whole scenario as run", s)


def _outcome_html(data: RunData) -> str:
    s = data.summary
    parts = []
    outcome = s.get("outcome")
    if isinstance(outcome, str):  # the run verdict: "completed", or "fell" with a "fall" object
        fall = s.get("fall") or {}
        line = outcome
        if fall:
            line = f"{outcome} at {fall.get('time')} s ({fall.get('criterion')}): {fall.get('reason')}"
        css = "fell" if outcome == "fell" else "ok"
        parts.append(f"<p class='verdict {css}'>verdict: {_esc(line)}</p>")
    elif outcome is not None:
        if isinstance(outcome, dict):
            rows = [
                (k, v if isinstance(v, (str, int, float, bool)) or v is None else json.dumps(v, default=str))
                for k, v in outcome.items()
            ]
            parts.append("<h3>verdict</h3>" + _table(rows))
        else:
            parts.append(f"<h3>verdict</h3><p class='verdict'>{_esc(outcome)}</p>")
    exc, sqp = s.get("zmp_excursion", {}), s.get("sqp_iterations", {})
    timing = s.get("timing", {}).get("tick", {})
    tick_ms = " / ".join(f"{timing.get(k, 0):.3f}" for k in ("mean_ms", "p99_ms", "max_ms"))
    rows = [
        ("ticks", s.get("ticks")),
        ("steps landed / planned", f"{s.get('steps_landed')} / {s.get('steps_planned')}"),
        (
            "ZMP worst excursion [mm]",
            f"{1e3 * exc.get('worst_m', 0.0):.2f} ({exc.get('ticks_out', 0)} ticks > 1 mm)",
        ),
        ("tick time mean / p99 / max [ms]", tick_ms),
        ("statuses", ", ".join(f"{k}: {v}" for k, v in s.get("status_counts", {}).items())),
        ("SQP iterations mean / max", f"{sqp.get('mean', 0):.2f} / {sqp.get('max', 0)}"),
    ]
    parts.append(_table(rows))
    if "fall_checks" in s:
        parts.append(_details("fall criterion: tolerances and worst values", s["fall_checks"]))
    return "".join(parts)


def _markdown_table(text: str) -> str:
    """An HTML table from a markdown table (cells escaped)."""
    lines = [line.strip() for line in text.strip().splitlines() if line.strip()]
    rows = [[c.strip() for c in line.strip("|").split("|")] for line in lines if not set(line) <= set("|-: ")]
    if not rows:
        return ""
    head = "".join(f"<th>{_esc(c)}</th>" for c in rows[0])
    body = "".join("<tr>" + "".join(f"<td>{_esc(c)}</td>" for c in row) + "</tr>" for row in rows[1:])
    return f"<table class='grid'><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _table_ii_html(data: RunData) -> str:
    try:
        return _markdown_table(timing_table([(data.name, data.summary)], with_paper=True))
    except (KeyError, TypeError, ValueError):
        return "<p>(this run's summary lacks the fields of Table II)</p>"


STYLE = """
body{font-family:system-ui,-apple-system,'Segoe UI',sans-serif;margin:1.5em;color:#222;background:#fff}
h1{font-size:1.5em} h2{font-size:1.2em;margin-top:1.6em;border-bottom:1px solid #ddd}
.row{display:grid;grid-template-columns:repeat(var(--runs),minmax(0,1fr));gap:1em}
.cell{min-width:0} .cell h3.run{font-size:1em;color:#555;margin:.3em 0}
table.kv th{text-align:left;padding:2px 12px 2px 0;vertical-align:top;color:#555;font-weight:600}
table.kv td{padding:2px 0;white-space:pre-wrap}
table.grid{border-collapse:collapse;font-size:.9em}
table.grid td,table.grid th{border:1px solid #ccc;padding:3px 6px}
pre{background:#f6f6f6;padding:.6em;overflow:auto;max-height:30em} .verdict{font-weight:600}
.verdict.ok{color:#1a7f37} .verdict.fell{color:#cf222e}
footer{margin-top:2em;color:#777;font-size:.85em}
"""


def report_html(runs: list[RunData]) -> str:
    """The report of one run, or of two side by side, as one HTML document (plotly.js inlined)."""
    require_plotly()
    from plotly.offline import get_plotlyjs

    names = " vs ".join(r.name for r in runs)
    sections = []

    def row(cells: list[str]) -> str:
        inner = ""
        for r, c in zip(runs, cells, strict=True):
            label = f"<h3 class=run>{_esc(r.name)} ({_esc(r.folder.name)})</h3>" if len(runs) > 1 else ""
            inner += f"<div class='cell'>{label}{c}</div>"
        return f"<div class='row'>{inner}</div>"

    sections.append(f"<h2 id='scenario'>Scenario</h2>{row([_scenario_html(r) for r in runs])}")
    sections.append(f"<h2 id='outcome'>Outcome</h2>{row([_outcome_html(r) for r in runs])}")
    config = {"displaylogo": False, "responsive": True}
    for key, title, make in FIGURES:
        cells = []
        for k, r in enumerate(runs):
            fig = make(r)
            cells.append(
                fig.to_html(full_html=False, include_plotlyjs=False, div_id=f"fig-{key}-{k}", config=config)
            )
        sections.append(f"<h2 id='{key}'>{_esc(title)}</h2>{row(cells)}")
    sections.append(
        f"<h2 id='table2'>Timing (the paper's Table II layout)</h2>{row([_table_ii_html(r) for r in runs])}"
    )
    import vhwalkgen

    return (
        "<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'>"
        "<meta name='viewport' content='width=device-width, initial-scale=1'>"
        f"<title>vhwalkgen report: {_esc(names)}</title><style>{STYLE}</style>"
        f"<script>{get_plotlyjs()}</script></head>"
        f"<body style='--runs:{len(runs)}'><h1>vhwalkgen report: {_esc(names)}</h1>"
        + "".join(sections)
        + f"<footer>written by vhwalkgen {_esc(vhwalkgen.__version__)}; self-contained "
        "(plotly.js inlined).</footer>"
        "</body></html>\n"
    )


def write_report(folder: Path, out: Path | None = None, compare: Path | None = None) -> Path:
    """Write the report of run ``folder`` (beside ``compare``'s, when given) to ``out``.

    Args:
        folder: A run folder.
        out: The HTML file; default ``folder / "report.html"``.
        compare: A second run folder, shown side by side.

    Returns:
        The path written.
    """
    from vhwalkgen.run_folder import load_run_data

    runs = [load_run_data(folder)] + ([load_run_data(compare)] if compare is not None else [])
    target = Path(out) if out is not None else Path(folder) / "report.html"
    return write_atomic(target, report_html(runs))
