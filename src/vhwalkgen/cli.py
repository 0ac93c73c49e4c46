"""The ``vhwalkgen`` command line: one click group, one module per command under ``commands/``."""

from __future__ import annotations

import importlib
import importlib.util
import logging
import sys

import click

from vhwalkgen import __version__
from vhwalkgen.errors import WalkingError

#: command name -> module under vhwalkgen.commands defining a click command of that name.
COMMANDS = {
    "solve": "vhwalkgen.commands.solve",
    "simulate": "vhwalkgen.commands.simulate",
    "plot": "vhwalkgen.commands.plot",
    "demo": "vhwalkgen.commands.demo",
    "push-map": "vhwalkgen.commands.push_map",
    "bench": "vhwalkgen.commands.bench",
    "view": "vhwalkgen.commands.view",
    "report": "vhwalkgen.commands.report",
    "export": "vhwalkgen.commands.export",
}


class _LazyGroup(click.Group):
    """Imports a command's module only when that command runs (keeps ``--help`` fast)."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return [name for name in COMMANDS if importlib.util.find_spec(COMMANDS[name]) is not None]

    def get_command(self, ctx: click.Context, name: str) -> click.Command | None:
        if name not in COMMANDS or importlib.util.find_spec(COMMANDS[name]) is None:
            return None
        command: click.Command = getattr(importlib.import_module(COMMANDS[name]), name.replace("-", "_"))
        return command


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
