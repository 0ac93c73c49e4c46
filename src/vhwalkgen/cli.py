"""The ``vhwalkgen`` command line: one click group, one module per command under ``commands/``."""

from __future__ import annotations

import importlib
import importlib.util
import logging
import sys

import click

from vhwalkgen import __version__
from vhwalkgen.errors import WalkingError

#: command name -> (module under vhwalkgen.commands defining a click command of that name, the
#: one-line help ``vhwalkgen --help`` lists without importing the module).
COMMANDS = {
    "solve": ("vhwalkgen.commands.solve", "Solve one horizon from a JSON problem file."),
    "simulate": ("vhwalkgen.commands.simulate", "Walk a scenario in closed loop and write its run folder."),
    "scenarios": ("vhwalkgen.commands.scenarios", "List the shipped scenarios, or print one to edit."),
    "plot": ("vhwalkgen.commands.plot", "Redraw the figures of a run folder."),
    "demo": ("vhwalkgen.commands.demo", "Run the paper's two simulations: figures and Table II."),
    "push-map": ("vhwalkgen.commands.push_map", "Map the largest push a scenario recovers from."),
    "sweep": ("vhwalkgen.commands.sweep", "Walk a grid or random samples of scenario keys (Ray or serial)."),
    "bench": ("vhwalkgen.commands.bench", "Time the generator and write a benchmark report."),
    "view": ("vhwalkgen.commands.view", "Serve a run folder as an interactive 3D scene in the browser."),
    "report": ("vhwalkgen.commands.report", "Write a run folder's self-contained HTML report."),
    "export": ("vhwalkgen.commands.export", "Write a run folder as an MCAP file for Foxglove."),
}


class _LazyGroup(click.Group):
    """Imports a command's module only when that command runs (keeps ``--help`` fast)."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return [
            name for name, (module, _) in COMMANDS.items() if importlib.util.find_spec(module) is not None
        ]

    def get_command(self, ctx: click.Context, name: str) -> click.Command | None:
        if name not in COMMANDS or importlib.util.find_spec(COMMANDS[name][0]) is None:
            return None
        module, short = COMMANDS[name]
        command: click.Command = getattr(importlib.import_module(module), name.replace("-", "_"))
        command.short_help = short
        return command

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        """The command list from :data:`COMMANDS`, each with its whole one-line help."""
        rows = [(name, COMMANDS[name][1]) for name in self.list_commands(ctx)]
        if rows:
            with formatter.section("Commands"):
                formatter.write_dl(rows)


@click.group(cls=_LazyGroup)
@click.version_option(__version__, prog_name="vhwalkgen")
def cli() -> None:
    """Variable-height walking pattern generation: COM and footsteps by real-time SQP."""


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``vhwalkgen`` script; returns the exit status.

    Errors of ours (bad files, bad parameters, missing extras) print one line and exit 2.
    """
    _say_library_notes()
    try:
        cli.main(args=argv, prog_name="vhwalkgen", standalone_mode=False)
    except click.exceptions.Abort:
        click.echo("aborted", err=True)
        return 130
    except click.ClickException as error:
        error.show()
        return error.exit_code
    except WalkingError as error:
        click.echo(f"error: {error}", err=True)
        return 2
    return 0


def _say_library_notes() -> None:
    """Print the library's INFO lines (such as "compiling kernels, once per machine") on stderr."""
    logger = logging.getLogger("vhwalkgen")
    if not logger.handlers:
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(logging.Formatter("%(message)s"))
        logger.addHandler(handler)
        logger.setLevel(logging.INFO)


if __name__ == "__main__":
    sys.exit(main())
