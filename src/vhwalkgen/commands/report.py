"""``vhwalkgen report RUN_DIR [-o FILE] [--compare OTHER_RUN]``: one self-contained HTML report."""

from __future__ import annotations

from pathlib import Path

import click

from vhwalkgen.commands import options


@click.command()
@options.run_dir
@click.option(
    "-o", "--out", type=options.NEW_FILE, default=None, help="The HTML file [default: RUN_DIR/report.html]."
)
@options.compare("A second run folder, shown side by side with RUN_DIR.")
def report(run_dir: Path, out: Path | None, compare: Path | None) -> None:
    """Write RUN_DIR's report: one HTML file (plotly inlined) that opens offline. Needs the report extra."""
    from vhwalkgen.viz.report import write_report

    path = write_report(run_dir, out, compare)
    click.echo(f"wrote {path}")
