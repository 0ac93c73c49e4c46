"""``vhwalkgen push-map SCENARIO --out DIR``: the largest recoverable push, reactive vs frozen footholds."""

from __future__ import annotations

import csv
import io
import os
from pathlib import Path

import click


@click.command("push-map")
@click.argument("scenario")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), required=True)
@click.option("--quick", is_flag=True, help="4 directions, 2 push times, 4 bisection steps (about a minute).")
@click.option(
    "--jobs", type=click.IntRange(min=1), default=None, help="Worker processes (default: CPU count)."
)
@click.option(
    "--directions",
    type=click.FloatRange(0.0, 360.0),
    multiple=True,
    help="Push direction [deg] (0 forward, 90 left); repeat for several. Overrides the default set.",
)
@click.option(
    "--push-times",
    type=click.FloatRange(0.0),
    multiple=True,
    help="Push time [s]; repeat for several. Overrides the default spread over one gait cycle.",
)
@click.option(
    "--iterations",
    type=click.IntRange(1, 12),
    default=None,
    help="Bisection steps (default 6; 4 with --quick).",
)
@click.option("--quiet", is_flag=True)
@click.option(
    "--unsafe",
    is_flag=True,
    help="Run values beyond the plausible ranges of docs/scenarios.md (research runs).",
)
@click.option("--force", is_flag=True, help="Replace --out even if it is not an earlier push map's folder.")
def push_map(
    scenario: str,
    out: Path,
    quick: bool,
    jobs: int | None,
    directions: tuple[float, ...],
    push_times: tuple[float, ...],
    iterations: int | None,
    quiet: bool,
    unsafe: bool,
    force: bool,
) -> None:
    """Bisect the largest velocity change [m/s] SCENARIO recovers from, per direction and push time.

    Recovered: no fall from the push on (the verdict of `vhwalkgen simulate`) and back to the
    unpushed walk's speed 2 s after it.
    """
    import numpy as np
    from tqdm import tqdm

    from vhwalkgen.io.atomic import check_replaceable, replace_folder, write_atomic
    from vhwalkgen.run_folder import foreign_files
    from vhwalkgen.scenario import load_scenario
    from vhwalkgen.sim.push import push_map as compute

    def foreign(folder: Path) -> str | None:
        return foreign_files(folder, ("push_map.csv", "push_map.png"), figures=False)

    sc = load_scenario(scenario, unsafe=unsafe)
    check_replaceable(out, foreign, force=force)
    plan = sc.footstep_plan()
    # One gait cycle (two steps) from the second single support on: the walk is under way.
    singles = [p for p in plan.phases if p.support.value != "double"]
    if len(singles) < 4:
        raise click.UsageError("the scenario needs at least four steps for a push map")
    cycle_start = singles[1].start
    cycle = 2.0 * (sc.walk.single_support + sc.walk.double_support)
    if quick:
        chosen = [0.0, 90.0, 180.0, 270.0]
        times = [cycle_start + 0.25 * cycle, cycle_start + 0.75 * cycle]
        steps, duration = 4, min(sc.duration, cycle_start + cycle + 2.5)
    else:
        chosen = [float(d) for d in range(0, 360, 45)]
        times = [cycle_start + f * cycle for f in np.linspace(0.0, 1.0, 8, endpoint=False)]
        steps, duration = 6, min(sc.duration, cycle_start + cycle + 3.0)
    chosen = [float(d) for d in directions] or chosen
    times = [float(t) for t in push_times] or times
    if max(times) + 2.5 > sc.duration:
        raise click.UsageError(
            f"--push-times: {max(times):g} s leaves less than the 2.5 s the recovery check needs "
            f"before the scenario ends ({sc.duration:g} s)"
        )
    duration = max(duration, max(times) + 2.5)
    sc = sc.replace(duration=duration)
    jobs = jobs or os.cpu_count() or 1
    total = len(chosen) * len(times) * 2
    bisections = iterations or steps
    with tqdm(total=total, desc="push map", unit="bisection", disable=quiet, leave=False) as bar:
        rows = compute(sc, chosen, times, iterations=bisections, jobs=jobs, progress=bar.update)
    buffer = io.StringIO()
    writer = csv.DictWriter(
        buffer, fieldnames=["direction_deg", "push_time_s", "max_dv_reactive", "max_dv_frozen", "lip_limit"]
    )
    writer.writeheader()
    writer.writerows(rows)

    def fill(folder: Path) -> None:
        write_atomic(folder / "push_map.csv", buffer.getvalue())
        _polar(rows, folder / "push_map.png", f"{sc.name}: largest recoverable push [m/s]")

    replace_folder(out, fill, foreign, force=force)  # an earlier map at --out is replaced whole
    for row in rows:
        click.echo(
            f"{row['direction_deg']:5.0f} deg  t={row['push_time_s']:.2f} s"
            f"  reactive {row['max_dv_reactive']:.3f}"
            f"  frozen {row['max_dv_frozen']:.3f}"
            f"  pendulum limit {row['lip_limit']:.3f} m/s"
        )
    click.echo(f"wrote {out / 'push_map.csv'} and {out / 'push_map.png'}")


def _polar(rows: list[dict[str, float]], path: Path, title: str) -> None:
    import numpy as np

    from vhwalkgen.viz.figures import require_matplotlib

    plt = require_matplotlib()
    fig = plt.figure(figsize=(6, 6))
    ax = fig.add_subplot(projection="polar")
    directions = sorted({r["direction_deg"] for r in rows})
    for key, label, colour in (
        ("max_dv_reactive", "reactive stepping", "C0"),
        ("max_dv_frozen", "frozen footholds", "C3"),
    ):
        worst = [min(r[key] for r in rows if r["direction_deg"] == d) for d in directions]
        angles = np.radians(directions + directions[:1])
        ax.plot(angles, worst + worst[:1], "o-", color=colour, label=f"{label} (worst over push times)")
    limits = [
        float(np.nanmin([r.get("lip_limit", np.nan) for r in rows if r["direction_deg"] == d] + [np.inf]))
        for d in directions
    ]
    if all(np.isfinite(limits)):
        angles = np.radians(directions + directions[:1])
        label = "pendulum limit (worst over push times)"
        ax.plot(angles, limits + limits[:1], "--", color="0.4", label=label)
    ax.set_title(title)
    ax.legend(loc="upper left", fontsize=8, bbox_to_anchor=(0.0, -0.06))
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
