"""``vhwalkgen report RUN_DIR [-o FILE] [--compare OTHER_RUN]``: one self-contained HTML report."""

from __future__ import annotations

from pathlib import Path

import click


@click.command()
@click.argument("run_dir", type=click.Path(exists=True, file_okay=False, path_type=Path))
@click.option(
    "-o",
    "--out",
    "out",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="The HTML file [default: RUN_DIR/report.html].",
)
@click.option(
    "--compare",
    type=click.Path(exists=True, file_okay=False, path_type=Path),
    default=None,
    help="A second run folder, shown side by side with RUN_DIR.",
)
def report(run_dir: Path, out: Path | None, compare: Path | None) -> None:
    """Write RUN_DIR's report: one HTML file (plotly inlined) that opens offline. Needs the report extra."""
    from vhwalkgen.viz.report import write_report

    path = write_report(run_dir, out, compare)
    click.echo(f"wrote {path}")
