"""``vhwalkgen sweep SPEC.toml --out DIR``: a grid or random samples of scenario keys, one walk per cell."""

from __future__ import annotations

from pathlib import Path

import click

from vhwalkgen.commands import options


@click.command("sweep")
@click.argument("spec", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--out", type=options.NEW_FOLDER, required=True)
@options.ray
@click.option("--no-plot", is_flag=True, help="Write sweep.csv only.")
@options.quiet
def sweep(
    spec: Path, out: Path, engine: str, address: str | None, jobs: int | None, no_plot: bool, quiet: bool
) -> None:
    """Walk one closed loop per cell of SPEC (docs/scenarios.md, "Sweeps") and write DIR/sweep.csv.

    One row per cell (its verdict, worst ZMP excursion, steps, SQP statistics, tick times, its
    parameters) and DIR/sweep.png. Cells already in DIR/sweep.csv are not run again: an
    interrupted sweep resumes, and a grown one runs only its new cells.
    """
    from tqdm import tqdm

    from vhwalkgen._compiled import compile_all
    from vhwalkgen.sweep import load_spec, run_sweep

    parsed = load_spec(spec)
    compile_all()  # before the progress bar (a serial sweep walks in this process)
    with tqdm(total=len(parsed.cells), desc="sweep", unit="cell", disable=quiet, leave=False) as bar:
        rows, ran = run_sweep(
            parsed, out, engine=engine, address=address, num_cpus=jobs, progress=bar.update, plot=not no_plot
        )
        bar.update(len(parsed.cells) - bar.n)
    fell = sum(1 for r in rows if r["outcome"] == "fell")
    click.echo(
        f"{len(rows)} cells ({ran} run now, {len(rows) - ran} kept), {fell} fell; wrote {out / 'sweep.csv'}"
    )
