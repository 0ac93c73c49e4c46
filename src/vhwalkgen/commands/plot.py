"""``vhwalkgen plot DIR [--compare DIR]``: redraw a run's figures."""

from __future__ import annotations

from pathlib import Path

import click

from vhwalkgen.commands import options


@click.command()
@click.argument("folder", type=options.FOLDER)
@options.compare("A loose-bound run to superimpose on FOLDER's (Fig. 4).")
def plot(folder: Path, compare: Path | None) -> None:
    """Redraw Fig. 2 and 3 of FOLDER (from trajectory.csv and summary.json); with --compare, Fig. 4 too."""
    from vhwalkgen.run_folder import draw_run_figures, load_run
    from vhwalkgen.viz.figures import figure_bounds_comparison

    written = draw_run_figures(folder)
    if compare is not None:
        tight, s_tight = load_run(folder)
        loose, s_loose = load_run(compare)
        path = folder / "fig4_bounds.png"
        figure_bounds_comparison(
            tight,
            loose,
            path,
            f"{s_tight['scenario']['name']} vs {s_loose['scenario']['name']}",
            (s_tight["scenario"]["name"], s_loose["scenario"]["name"]),
        )
        written.append(path)
    for path in written:
        click.echo(f"wrote {path}")
