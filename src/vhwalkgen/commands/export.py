"""``vhwalkgen export RUN_DIR --mcap FILE``: the run as an MCAP file for Foxglove."""

from __future__ import annotations

from pathlib import Path

import click

from vhwalkgen.commands import options


@click.command()
@options.run_dir
@click.option(
    "--mcap",
    "mcap_file",
    type=options.NEW_FILE,
    required=True,
    help="The MCAP file to write (Foxglove's JSON schemas; opens without ROS).",
)
def export(run_dir: Path, mcap_file: Path) -> None:
    """Write RUN_DIR as an MCAP file (scene, poses, transforms, per-tick scalars). Needs the mcap extra."""
    from vhwalkgen.io.mcap_export import export_mcap

    counts = export_mcap(run_dir, mcap_file)
    total = sum(counts.values())
    click.echo(f"wrote {mcap_file}: {total} messages ({counts['/metrics']} ticks) on {len(counts)} topics")
