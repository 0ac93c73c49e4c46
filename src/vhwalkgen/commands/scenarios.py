"""``vhwalkgen scenarios [show NAME]``: the shipped scenarios, listed or printed to copy and edit."""

from __future__ import annotations

import click

from vhwalkgen._extras import tomllib


@click.group(invoke_without_command=True)
@click.pass_context
def scenarios(ctx: click.Context) -> None:
    """List the shipped scenarios, one per line: name, then description.

    ``vhwalkgen scenarios show NAME > mine.toml`` writes one's file to edit and run with
    ``vhwalkgen simulate mine.toml --out DIR``.
    """
    if ctx.invoked_subcommand is not None:
        return
    from vhwalkgen.scenario import shipped_scenarios, shipped_text

    names = shipped_scenarios()
    width = max(len(name) for name in names)
    for name in names:
        description = tomllib.loads(shipped_text(name)).get("description", "")
        click.echo(f"{name:<{width}}  {description}")


@scenarios.command()
@click.argument("name")
def show(name: str) -> None:
    """Write the shipped scenario NAME's file, exactly, to standard output."""
    from importlib import resources

    from vhwalkgen.scenario import shipped_text

    text = shipped_text(name)
    click.echo(text, nl=False)
    terrain = tomllib.loads(text).get("terrain", {})
    data = terrain.get("file") if isinstance(terrain, dict) else None
    if isinstance(data, str):
        shipped = resources.files("vhwalkgen.scenarios").joinpath(data)
        click.echo(
            f"note: {name} reads terrain.file = {data!r} next to the scenario file; copy it from {shipped}",
            err=True,
        )
