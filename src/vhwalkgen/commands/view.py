"""``vhwalkgen view RUN_DIR [--port P] [--host H]``: the run in an interactive 3D viewer."""

from __future__ import annotations

import signal
import sys
import threading
from pathlib import Path
from types import FrameType

import click

from vhwalkgen.commands import options


@click.command()
@options.run_dir
@click.option(
    "--port", type=click.IntRange(0, 65535), default=8080, show_default=True, help="Port (0: any free one)."
)
@click.option(
    "--host", default="127.0.0.1", show_default=True, help="Address to listen on (0.0.0.0: every interface)."
)
def view(run_dir: Path, port: int, host: str) -> None:
    """Serve RUN_DIR (written by `vhwalkgen simulate`) as a 3D scene in the browser, until stopped.

    Prints the URL on its first line; Ctrl-C or SIGTERM stops it. Needs the view extra (viser).
    """
    from vhwalkgen.run_folder import load_run_data
    from vhwalkgen.viz.viewer import RunViewer, open_server, stop_server, url_of

    data = load_run_data(run_dir)
    server = open_server(host, port)
    stop = threading.Event()

    def on_signal(number: int, frame: FrameType | None) -> None:
        stop.set()

    # Ctrl-C and SIGTERM alike only set the event: the loop below ends, and the viewer and the
    # server stop in order (a KeyboardInterrupt could land anywhere in the serving code).
    previous = {number: signal.signal(number, on_signal) for number in (signal.SIGINT, signal.SIGTERM)}
    viewer = None
    try:
        viewer = RunViewer(data, server)
        click.echo(f"listening on {url_of(server)} (viewing {run_dir}; Ctrl-C or SIGTERM stops)")
        sys.stdout.flush()
        note = "" if data.plans is not None else " (no plans.npz: the horizon's plan is not shown)"
        click.echo(f"{data.name}: {data.log.size} ticks{note}")
        sys.stdout.flush()
        while not stop.wait(0.5):
            pass
    except KeyboardInterrupt:
        pass
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)
        if viewer is not None:
            viewer.close()
        stop_server(server)
    click.echo("viewer stopped")
