"""``vhwalkgen bench [--quick] --out DIR``: the benchmark suite (see :mod:`vhwalkgen.benchmark`)."""

from __future__ import annotations

import sys
from pathlib import Path

import click

from vhwalkgen.commands import options


@click.command()
@click.option(
    "--out", type=options.NEW_FOLDER, required=True, help="Folder for report.md, results.csv and ticks.csv."
)
@click.option("--quick", is_flag=True, help="Shorter walks and fewer horizons: well under a minute.")
def bench(out: Path, quick: bool) -> None:
    """Time the generator: per-tick cost, QP backends, gradients, IPOPT and SLSQP, convergence, scaling.

    From a checkout, ``python benchmarks/bench.py`` runs the same suite and adds the developers'
    sections: instructions per tick under valgrind and a before/after against a git revision.
    """
    import time

    from vhwalkgen.benchmark.report import targets, write_report
    from vhwalkgen.benchmark.suite import BenchSettings, run_benchmarks

    settings = BenchSettings.quick() if quick else BenchSettings()
    start = time.perf_counter()

    def progress(line: str) -> None:
        click.echo(f"[{time.perf_counter() - start:6.1f} s] {line}", err=True)

    result = run_benchmarks(settings, progress)
    command = (
        "vhwalkgen " + " ".join(sys.argv[1:])
        if sys.argv and sys.argv[0].endswith("vhwalkgen")
        else (f"vhwalkgen bench{' --quick' if quick else ''} --out {out}")
    )
    paths = write_report(result, out, command)
    for target, measured, _how, met in targets(result):
        click.echo(f"{'met ' if met else 'open'}  {target}: {measured}")
    click.echo(f"wrote {', '.join(str(p) for p in paths)} in {result.wall_s:.0f} s")
