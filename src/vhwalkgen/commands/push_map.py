"""``vhwalkgen push-map SCENARIO --out DIR``: the largest recoverable push per mode, on Ray or serially.

Modes: adapted step timing, reactive footholds with the plan's timing, frozen footholds.
"""

from __future__ import annotations

import csv
import io
import os
from pathlib import Path

import click

from vhwalkgen.commands import options


@click.command("push-map")
@click.argument("scenario")
@click.option("--out", type=options.NEW_FOLDER, required=True)
@click.option("--quick", is_flag=True, help="4 directions, 2 push times, 4 bisection steps (about a minute).")
@options.ray
@click.option(
    "--mode",
    "modes",
    type=click.Choice(["adaptive", "reactive", "frozen"]),
    multiple=True,
    help="Which modes to bisect (repeatable; default all three): adaptive = [timing] adapt on.",
)
@click.option(
    "--mass",
    type=click.FloatRange(min=0.0, min_open=True),
    default=39.0,
    show_default=True,
    help="Robot mass [kg] for the impulse columns (N s = kg * m/s); 39 kg is HRP-4's.",
)
@click.option(
    "--push-duration",
    type=click.FloatRange(min=0.0),
    default=0.0,
    show_default=True,
    help="0: impulses; else constant forces over this long [s] (force columns in N for --mass).",
)
@click.option(
    "--resume", is_flag=True, help="Keep the bisections already done in --out (an interrupted map)."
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
@options.quiet
@options.unsafe
@options.force("an earlier push map")
def push_map(
    scenario: str,
    out: Path,
    quick: bool,
    jobs: int | None,
    engine: str,
    address: str | None,
    modes: tuple[str, ...],
    mass: float,
    push_duration: float,
    resume: bool,
    directions: tuple[float, ...],
    push_times: tuple[float, ...],
    iterations: int | None,
    quiet: bool,
    unsafe: bool,
    force: bool,
) -> None:
    """Bisect the largest velocity change [m/s] SCENARIO recovers from, per direction and push time.

    Recovered: no fall from the push on (the verdict of `vhwalkgen simulate`) and back to the
    unpushed walk's speed 2 s after it. Each bisection is one task on Ray (a local one, or the
    cluster at --address) or in this process; finished bisections are kept in --out as they
    arrive, so that --resume carries on an interrupted map.
    """
    import numpy as np
    from tqdm import tqdm

    from vhwalkgen._compiled import compile_all
    from vhwalkgen.io.atomic import check_replaceable, replace_folder, write_atomic
    from vhwalkgen.parallel import run_tasks
    from vhwalkgen.run_folder import foreign_files
    from vhwalkgen.scenario import load_scenario
    from vhwalkgen.sim.push import MODES, push_map_rows, push_map_task, push_map_tasks

    def foreign(folder: Path) -> str | None:
        if [p.name for p in folder.iterdir()] == [PARTIAL]:
            return None  # an interrupted map's folder
        return foreign_files(folder, ("push_map.csv", "push_map.png", TASKS, PARTIAL), figures=False)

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
    bisections = iterations or steps
    chosen_modes = tuple(m for m in MODES if m in modes) if modes else MODES
    tasks = push_map_tasks(
        sc, chosen, times, modes=chosen_modes, iterations=bisections, duration=push_duration, mass=mass
    )
    done: dict[tuple[float, float, str], float] = {}
    partial = out / PARTIAL
    if resume:
        for name in (TASKS, PARTIAL):
            done.update(_read_tasks(out / name, bisections, push_duration))
    else:
        partial.unlink(missing_ok=True)
    todo = [task for task in tasks if (task[1], task[2], task[3]) not in done]
    out.mkdir(parents=True, exist_ok=True)
    compile_all()  # before the progress bar (a serial map walks in this process)
    with (
        tqdm(total=len(todo), desc="push map", unit="bisection", disable=quiet, leave=False) as bar,
        open(partial, "a", newline="", encoding="utf-8") as handle,
    ):
        log = csv.writer(handle)

        def arrived(_: int, result: tuple[float, float, str, float]) -> None:
            done[(result[0], result[1], result[2])] = result[3]
            log.writerow([*result, bisections, push_duration])
            handle.flush()
            bar.update(1)

        run_tasks(push_map_task, todo, engine=engine, address=address, num_cpus=jobs, on_result=arrived)
    results = [(t[1], t[2], t[3], done[(t[1], t[2], t[3])]) for t in tasks]
    rows = push_map_rows(sc, results, mass=mass, duration=push_duration)
    buffer = io.StringIO()
    fields = ["direction_deg", "push_time_s"]
    fields += [f"max_dv_{m}" for m in chosen_modes] + [f"impulse_{m}_Ns" for m in chosen_modes]
    fields += [f"force_{m}_N" for m in chosen_modes] if push_duration > 0.0 else []
    fields += ["lip_limit", "lip_limit_adapted"]
    writer = csv.DictWriter(buffer, fieldnames=fields)
    writer.writeheader()
    writer.writerows(rows)
    record = io.StringIO()
    csv.writer(record).writerows(
        [["direction_deg", "push_time_s", "mode", "max_dv", "iterations", "push_duration_s"]]
    )
    csv.writer(record).writerows([[*r, bisections, push_duration] for r in results])

    def fill(folder: Path) -> None:
        write_atomic(folder / "push_map.csv", buffer.getvalue())
        write_atomic(folder / TASKS, record.getvalue())
        _polar(rows, folder / "push_map.png", f"{sc.name}: largest recoverable push [m/s]")

    replace_folder(out, fill, foreign, force=force)  # an earlier map at --out is replaced whole
    for row in rows:
        modes_text = "".join(f"  {m} {row[f'max_dv_{m}']:.3f}" for m in chosen_modes)
        click.echo(
            f"{row['direction_deg']:5.0f} deg  t={row['push_time_s']:.2f} s{modes_text}"
            f"  pendulum limit {row['lip_limit']:.3f} (adapted timing {row['lip_limit_adapted']:.3f}) m/s"
        )
    click.echo(f"wrote {out / 'push_map.csv'} and {out / 'push_map.png'}")


#: Every bisection's result (``direction_deg, push_time_s, mode, max_dv, iterations, push_duration_s``),
#: for --resume.
TASKS = "push_map_tasks.csv"
#: The same, appended as bisections finish during a run (hidden; gone once the map is written).
PARTIAL = ".push_map_tasks.partial.tmp"


def _read_tasks(path: Path, iterations: int, duration: float) -> dict[tuple[float, float, str], float]:
    """Bisections recorded in ``path`` with these ``iterations`` and push ``duration`` (none if absent)."""
    if not path.is_file():
        return {}
    out: dict[tuple[float, float, str], float] = {}
    with open(path, newline="", encoding="utf-8") as handle:
        for row in csv.reader(handle):
            try:
                direction, when, mode, dv, steps, length = row
                if int(steps) == iterations and float(length) == duration:
                    out[(float(direction), float(when), mode)] = float(dv)
            except ValueError:
                continue  # the header, or a line cut short by an interruption
    return out


def _polar(rows: list[dict[str, float]], path: Path, title: str) -> None:
    import numpy as np

    from vhwalkgen.viz.figures import require_matplotlib

    plt = require_matplotlib()
    fig = plt.figure(figsize=(6, 6))
    ax = fig.add_subplot(projection="polar")
    directions = sorted({r["direction_deg"] for r in rows})
    for key, label, colour in (
        ("max_dv_adaptive", "adapted timing", "C2"),
        ("max_dv_reactive", "reactive stepping", "C0"),
        ("max_dv_frozen", "frozen footholds", "C3"),
    ):
        if key not in rows[0]:
            continue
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
    adapted = [
        float(
            np.nanmin(
                [r.get("lip_limit_adapted", np.nan) for r in rows if r["direction_deg"] == d] + [np.inf]
            )
        )
        for d in directions
    ]
    if all(np.isfinite(adapted)):
        angles = np.radians(directions + directions[:1])
        ax.plot(angles, adapted + adapted[:1], ":", color="0.2", label="pendulum limit, adapted timing")
    ax.set_title(title)
    ax.legend(loc="upper left", fontsize=8, bbox_to_anchor=(0.0, -0.06))
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
