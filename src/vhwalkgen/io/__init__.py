"""Files: the single-horizon problem format and its solution (``docs/problem-format.md``)."""

from vhwalkgen.io.problem_file import (
    DEFAULT_SQP,
    OPTIONAL_KEYS,
    REQUIRED_KEYS,
    Problem,
    dumps,
    example_problem_dict,
    example_problem_path,
    load_example_problem,
    parse_json,
    problem_from_dict,
    problem_to_dict,
    read_problem,
    solution_to_dict,
    write_json_atomic,
    write_problem,
    write_solution,
)

__all__ = [
    "DEFAULT_SQP",
    "OPTIONAL_KEYS",
    "REQUIRED_KEYS",
    "Problem",
    "dumps",
    "example_problem_dict",
    "example_problem_path",
    "load_example_problem",
    "parse_json",
    "problem_from_dict",
    "problem_to_dict",
    "read_problem",
    "solution_to_dict",
    "write_json_atomic",
    "write_problem",
    "write_solution",
]
