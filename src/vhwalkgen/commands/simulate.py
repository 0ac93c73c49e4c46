"""``vhwalkgen simulate SCENARIO|FILE --out DIR``: one closed-loop run.

The last line on stdout is the run's verdict (``verdict: completed``, or ``verdict: fell at T s
(criterion): reason``; :mod:`vhwalkgen.sim.verdict`). Exit status 0 when the robot completed the
run, 1 when it fell (with ``fell at ...`` on one line of stderr too; the run folder is written either
way), 2 for bad input.
"""

from __future__ import annotations

from pathlib import Path

import click

from vhwalkgen.commands import options
from vhwalkgen.qp import BACKENDS


class Fell(click.ClickException):
    """The robot fell: exit status 1, the verdict on one line of stderr."""

    exit_code = 1

    def show(self, file: object = None) -> None:
        """Print the verdict (``fell at T s (criterion): reason``) on stderr."""
        click.echo(self.message, err=True)


@click.command()
@click.argument("scenario")
@click.option(
    "--out",
    type=options.NEW_FOLDER,
    required=True,
    help="Folder for trajectory.csv, summary.json and the figures.",
)
@click.option(
    "--paper-faithful/--inside",
    "paper_faithful",
    default=None,
    help="Override the scenario's mode: the paper's formulation, or ZMP kept inside at every tick.",
)
@click.option("--iterations", type=click.IntRange(min=1), default=None, help="SQP iterations per tick.")
@click.option("--backend", type=click.Choice(sorted(BACKENDS)), default=None, help="QP backend.")
@click.option(
    "--duration", type=click.FloatRange(min=0.0, min_open=True), default=None, help="Simulated time [s]."
)
@click.option(
    "--plot/--no-plot", default=True, show_default=True, help="Draw the figures (needs matplotlib)."
)
@options.quiet
@options.unsafe
@options.force("an earlier run")
@click.option(
    "--robot",
    default=None,
    help="Walk a robot (talos, g1 or a robot TOML file): its sole, COM height and mass; adds joints.csv.",
)
@click.option(
    "--plant",
    type=click.Choice(["point_mass", "mujoco"]),
    default=None,
    help="What the plan drives: the paper's point mass, or the robot in MuJoCo (needs --robot and the "
    "physics extra; docs/physics.md).",
)
def simulate(
    scenario: str,
    out: Path,
    paper_faithful: bool | None,
    iterations: int | None,
    backend: str | None,
    duration: float | None,
    plot: bool,
    quiet: bool,
    unsafe: bool,
    force: bool,
    robot: str | None,
    plant: str | None,
) -> None:
    """Walk SCENARIO (a shipped name such as paper-sim1, or a TOML file) and write the run to --out.

    The last line printed is the verdict; the exit status is 1 when the robot fell.
    """
    import dataclasses

    from tqdm import tqdm

    from vhwalkgen._compiled import compile_all
    from vhwalkgen.run_folder import check_run_folder, write_run
    from vhwalkgen.scenario import load_scenario
    from vhwalkgen.sim.run import simulate as run
    from vhwalkgen.sim.verdict import Verdict

    sc = load_scenario(scenario, unsafe=unsafe)
    check_run_folder(out, force=force)
    given = {
        "paper_faithful": paper_faithful,
        "duration": duration,
        "backend": backend,
        "robot": robot,
        "plant": plant,
    }
    changes: dict[str, object] = {key: value for key, value in given.items() if value is not None}
    if iterations is not None:
        changes["sqp"] = dataclasses.replace(sc.generator.sqp, max_iterations=iterations)
    sc = sc.replace(**changes)
    compile_all()  # before the progress bar: its one line "compiling kernels" stands alone
    with tqdm(total=sc.ticks, desc=sc.name, unit="tick", disable=quiet, leave=False) as bar:
        done = [0]

        def progress(k: int) -> None:
            bar.update(k - done[0])
            done[0] = k

        result = run(sc, progress=progress)
    write_run(result, out, plot=plot, force=force)
    s = result.summary
    tick = s["timing"]["tick"]
    exc = s["zmp_excursion"]
    click.echo(
        f"{sc.name}: {s['ticks']} ticks, {s['steps_landed']}/{s['steps_planned']} steps landed; tick "
        f"{tick['mean_ms']:.3f} ms mean, {tick['max_ms']:.3f} ms max; ZMP worst excursion "
        f"{1e3 * exc['worst_m']:.2f} mm ({exc['ticks_out']} ticks > 1 mm); wrote {out}"
    )
    if "physics" in s:
        ph = s["physics"]
        checks = ", ".join(
            f"{name} {c['value']:.4g} ({'ok' if c['holds'] else 'FAILS'})" for name, c in ph["checks"].items()
        )
        click.echo(
            f"physics (MuJoCo): {checks}; tick {ph['tick_ms']['median']:.1f} ms median, real-time factor "
            f"{ph['real_time_factor']:.2f}"
        )
    if "robot" in s:
        body = s["robot"]["wholebody"]
        click.echo(
            f"robot {s['robot']['name']} ({s['robot']['model']}): COM by FK within "
            f"{1e3 * body['com_error_max_m']:.2f} mm, multibody ZMP up to "
            f"{1e3 * body['multibody_zmp_excursion']['worst_m']:.1f} mm out of the sole, IK "
            f"{body['ik_time_ms']['mean']:.2f} ms per tick"
        )
    verdict = Verdict.of_summary(s)
    assert verdict is not None
    click.echo(f"verdict: {verdict.line()}")
    if verdict.fell:
        raise Fell(verdict.line())
