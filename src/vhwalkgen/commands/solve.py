"""``vhwalkgen solve``: one horizon from a problem file to a solution file.

Exit status: 0 when the SQP ended ``converged`` or ``iteration_limit``; 1 when it ended
``infeasible`` or ``qp_failure`` (the solution, with that status, is still written); 2 for a bad
problem file or command line (one line on stderr naming the field, nothing written).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import click

from vhwalkgen.qp import BACKENDS

__all__ = ["solve"]


class StatusExit(click.ClickException):
    """The solve ran but did not produce a usable plan: one line on stderr, exit status 1."""

    exit_code = 1

    def show(self, file: object = None) -> None:
        """One line, ``error: ...``, like every other error of the command line."""
        click.echo(f"error: {self.format_message()}", err=True)


@click.command("solve")
@click.argument("problem", metavar="PROBLEM.json", type=click.Path(allow_dash=True, path_type=Path))
@click.option(
    "-o",
    "--output",
    metavar="SOLUTION.json",
    type=click.Path(allow_dash=True, path_type=Path),
    default=None,
    help="Write the solution here (atomically) instead of to standard output; '-' is standard output.",
)
@click.option(
    "--iterations",
    metavar="K",
    type=click.IntRange(min=1),
    default=None,
    help="Stop after at most K SQP iterations (the paper runs 2 per tick). Default: to convergence.",
)
@click.option(
    "--backend",
    type=click.Choice(sorted(BACKENDS)),
    default=None,
    help='QP backend, overriding the problem\'s "backend" key.',
)
def solve(problem: Path, output: Path | None, iterations: int | None, backend: str | None) -> None:
    """Solve the single horizon in PROBLEM.json ('-' reads standard input).

    The format of both files is in docs/problem-format.md. Exit status: 0 converged or iteration
    limit, 1 infeasible or QP failure (solution still written), 2 bad input.
    """
    from vhwalkgen.generator import WalkingGenerator
    from vhwalkgen.io.problem_file import dumps, read_problem, solution_to_dict, write_json_atomic

    config, horizon = read_problem(problem)
    if iterations is not None:
        config = dataclasses.replace(config, sqp=dataclasses.replace(config.sqp, max_iterations=iterations))
    if backend is not None:
        config = dataclasses.replace(config, backend=backend)
    plan = WalkingGenerator(config).solve(horizon)
    solution = solution_to_dict(plan)
    to_stdout = output is None or str(output) == "-"
    if to_stdout:
        click.echo(dumps(solution), nl=False)
    else:
        assert output is not None
        write_json_atomic(output, solution)
        click.echo(
            f"{problem}: {plan.status.value} after {plan.iterations} SQP iterations, objective "
            f"{plan.objective:.10g}, max violation {plan.max_violation:.3g}; solution written to {output}",
            err=True,
        )
    if not plan.status.ok:
        where = "standard output" if to_stdout else str(output)
        raise StatusExit(
            f"{problem}: the solve ended {plan.status.value} after {plan.iterations} SQP iterations "
            f"(max violation {plan.max_violation:.3g}); the solution with this status is in {where}"
        )
