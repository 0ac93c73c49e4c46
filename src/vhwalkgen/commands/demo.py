"""``vhwalkgen demo --out DIR``: the paper's two simulations, figures 2-4 and Table II.

Each run's verdict (:mod:`vhwalkgen.sim.verdict`) is printed as it ends and shown in its
figures' titles; the exit status is 1 when any run fell (everything is written first).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click

from vhwalkgen.commands import options


@click.command()
@click.option("--out", type=options.NEW_FOLDER, default=Path("out"), show_default=True)
@click.option("--plot/--no-plot", default=True, show_default=True)
@click.option("--quiet", is_flag=True, help="No progress bars.")
@options.force("an earlier demo")
@click.option(
    "--duration",
    type=click.FloatRange(min=0.0, min_open=True),
    default=None,
    help="Simulated time of each run [s] (default: the scenarios' 15 s).",
)
def demo(out: Path, plot: bool, quiet: bool, force: bool, duration: float | None) -> None:
    """Run paper-sim1 and paper-sim2 in both modes; write figures and the Table II timing table.

    Prints each run's verdict; exits 1 when any run fell. The whole of --out is written anew and
    swapped in at the end (an earlier demo there is replaced whole, never mixed with this one).
    """
    from vhwalkgen.io.atomic import check_replaceable, replace_folder

    check_replaceable(out, _foreign_demo, force=force)
    verdicts = replace_folder(
        out, lambda folder: _write_demo(folder, plot, quiet, duration), _foreign_demo, force=force
    )
    click.echo(f"wrote {out}/ (runs, figures, table_ii.md)")
    fell = [f"{name} ({mode})" for (name, mode), v in verdicts.items() if v.fell]
    if fell:
        raise click.ClickException(f"the robot fell in {', '.join(fell)}")


_MODES = (("paper", True), ("inside", False))
_RUNS = ("paper-sim1", "paper-sim2")


def _foreign_demo(folder: Path) -> str | None:
    """Why ``folder`` is not (empty or) an earlier demo's folder, or ``None`` if it is."""
    runs = {f"{name}-{mode}" for name in _RUNS for mode, _ in _MODES}
    for path in sorted(folder.iterdir()):
        if path.name == "table_ii.md" or path.suffix == ".png" or (path.is_dir() and path.name in runs):
            continue
        if path.name.startswith(".") and path.suffix == ".tmp":
            continue
        return f"it holds {path.name}, which the demo does not write"
    return None


def _write_demo(out: Path, plot: bool, quiet: bool, duration: float | None) -> dict[tuple[str, str], Any]:
    """The demo's runs, figures and table, written into ``out``; each run's verdict."""
    from tqdm import tqdm

    from vhwalkgen._compiled import compile_all
    from vhwalkgen.io.atomic import write_atomic
    from vhwalkgen.run_folder import write_run
    from vhwalkgen.scenario import load_scenario
    from vhwalkgen.sim.run import simulate
    from vhwalkgen.sim.verdict import Verdict
    from vhwalkgen.viz.table import timing_table

    modes = _MODES
    rows = []
    results = {}
    verdicts: dict[tuple[str, str], Verdict] = {}
    compile_all()  # before the progress bars: its one line "compiling kernels" stands alone
    for mode, faithful in modes:
        for name in _RUNS:
            sc = load_scenario(name).replace(paper_faithful=faithful)
            if duration is not None:
                sc = sc.replace(duration=duration)
            with tqdm(
                total=sc.ticks, desc=f"{name} ({mode})", unit="tick", disable=quiet, leave=False
            ) as bar:

                def progress(done: int, bar: tqdm = bar) -> None:
                    bar.update(done - bar.n)

                result = simulate(sc, progress=progress)
            folder = out / f"{name}-{mode}"
            write_run(result, folder, plot=plot)
            results[(name, mode)] = folder
            verdict = Verdict.of_summary(result.summary)
            assert verdict is not None
            verdicts[(name, mode)] = verdict
            click.echo(f"{name} ({mode}): {verdict.line()}")
            mode_label = "paper-faithful" if faithful else "ZMP inside"
            label = f"{'Sim 1' if name.endswith('1') else 'Sim 2'} ({mode_label})"
            rows.append((label, result.summary))
    if plot:
        from vhwalkgen.run_folder import load_run
        from vhwalkgen.viz.figures import figure_bounds_comparison

        for mode, _ in modes:
            tight, _s = load_run(results[("paper-sim2", mode)])
            loose, _s = load_run(results[("paper-sim1", mode)])
            figure_bounds_comparison(
                tight,
                loose,
                out / f"fig4_bounds_{mode}.png",
                f"Fig. 4 ({mode}): ZMP with 0.04 m bounds over the 0.1 m run; Sim 2 "
                f"{verdicts[('paper-sim2', mode)].outcome}, Sim 1 {verdicts[('paper-sim1', mode)].outcome}",
            )
    table = timing_table(rows)
    write_atomic(
        out / "table_ii.md",
        "# Table II: ZMP bound and calculation time (building + solving, per tick)\n\n" + table,
    )
    click.echo(table)
    return verdicts
