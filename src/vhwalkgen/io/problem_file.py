"""The single-horizon file interface: problem JSON in, solution JSON out.

A problem file describes one horizon completely (generator parameters and the tick's data); the
format is specified in ``docs/problem-format.md`` and is a contract for users calling the
generator from other languages and for regression cases.

>>> from vhwalkgen.io import read_problem                      # doctest: +SKIP
>>> config, horizon = read_problem("examples/problem.json")    # doctest: +SKIP
>>> plan = WalkingGenerator(config).solve(horizon)             # doctest: +SKIP

Reading validates everything and never changes a value the user gave: each problem is reported
as one :class:`~vhwalkgen.errors.ConfigError` whose ``field`` is the dotted path of the
offending entry (``"phases[2].support"``, ``"horizon.dt"``, ``"com_initial.z[1]"``; bracket
indices are 0-based positions in the JSON arrays).
"""

from __future__ import annotations

import dataclasses
import json
import os
import sys
from collections.abc import Mapping
from dataclasses import make_dataclass
from importlib import resources
from pathlib import Path
from types import SimpleNamespace
from typing import Any, NamedTuple

import numpy as np

import vhwalkgen.terrain.factory  # noqa: F401  (registers the terrain table)
from vhwalkgen.errors import ConfigError
from vhwalkgen.footsteps.support import Support
from vhwalkgen.generator import GeneratorConfig, Plan
from vhwalkgen.io.json_text import dumps, finite_or_none, write_json_atomic
from vhwalkgen.mapping import Key, Numbers, Table, codec_for, join, register
from vhwalkgen.mpc.horizon import HorizonInput
from vhwalkgen.sqp.settings import SQPSettings

__all__ = [
    "Problem",
    "PROBLEM_FILE",
    "REQUIRED_KEYS",
    "OPTIONAL_KEYS",
    "DEFAULT_SQP",
    "problem_from_dict",
    "problem_to_dict",
    "read_problem",
    "write_problem",
    "solution_to_dict",
    "write_solution",
    "write_json_atomic",
    "parse_json",
    "dumps",
    "example_problem_path",
    "example_problem_dict",
    "load_example_problem",
]

#: SQP settings of a problem without an ``"sqp"`` key: iterate to convergence.
DEFAULT_SQP = SQPSettings.converged()


class Problem(NamedTuple):
    """A problem file's content: unpacks as ``config, horizon = problem``."""

    config: GeneratorConfig
    horizon: HorizonInput


# --------------------------------------------------------------------------------------------
# the file's own records: objects of the file that no dataclass of the library is shaped like


def _record(name: str, **fields: Any) -> Any:
    """A frozen dataclass; a field given as ``(type, default)`` has a default."""
    return make_dataclass(
        name, [(k, *t) if isinstance(t, list) else (k, t) for k, t in fields.items()], frozen=True
    )


_XY, _XYZ = tuple[float, float], tuple[float, float, float]
_Axes = _record("com_initial", x=_XYZ, y=_XYZ, z=_XYZ)  # [position, velocity, acceleration]
_Feet2 = _record("feet", left=_XY, right=_XY)
_Feet3 = _record("feet", left=_XYZ, right=_XYZ)
_Yaw = _record("foot_yaw", left=float, right=float)
_Pins = _record("pinned", left=[_XY | None, None], right=[_XY | None, None])
_Phase = _record(
    "phase", support=Support, foot_reference=_Feet3, foot_yaw=[_Yaw | None, None], pinned=[_Pins | None, None]
)
register(_Phase, Table(_Phase, {name: Key(name, write="set") for name in ("foot_yaw", "pinned")}))


def _indices(field: str, values: Any, phases: int, *, monotone: bool) -> None:
    lowest = 0
    for j, number in enumerate(values.tolist()):
        if not 0 <= number < phases:
            raise ConfigError(f"{field}[{j}]", number, f"a whole number in 0..{phases - 1}")
        if number < lowest:
            raise ConfigError(
                f"{field}[{j}]", number, f"a phase index >= {lowest} (the previous step's; non-decreasing)"
            )
        lowest = number if monotone else 0


def _problem(
    config: GeneratorConfig,
    com_initial: Any,
    com_reference: Any,
    phases: Any,
    preview_phase: Any,
    feet_committed: Any,
    sample_phase: Any = None,
    zmp_yaw: Any = None,
    centre_weights: Any = None,
    capture_point: Any = None,
) -> Problem:
    """The generator's inputs from the file's parts (the checks across keys are here)."""
    steps = config.steps
    for key, items, unit in (
        ("com_reference", com_reference, "rows"),
        ("preview_phase", preview_phase, "entries"),
    ):
        if len(items) != steps:
            raise ConfigError(
                key, f"{len(items)} {unit}", f"{steps} {unit}, one per preview step (horizon.steps = {steps})"
            )
    if not phases:
        raise ConfigError("phases", [], "a non-empty list of phases (phases[0] is the current one)")
    _indices("preview_phase", preview_phase, len(phases), monotone=True)
    samples = len(config.zmp_sample_times)
    if samples or sample_phase is not None:
        what = f"{samples} phase indices, one per zmp_sample_times entry"
        if sample_phase is None or len(sample_phase) != samples:
            raise ConfigError("sample_phase", None if sample_phase is None else sample_phase.tolist(), what)
        _indices("sample_phase", sample_phase, len(phases), monotone=False)
    feet = [(p.pinned.left, p.pinned.right) if p.pinned else (None, None) for p in phases]
    pins = np.array([[(np.nan, np.nan) if pin is None else pin for pin in pair] for pair in feet])
    yaws = [(0.0, 0.0) if p.foot_yaw is None else (p.foot_yaw.left, p.foot_yaw.right) for p in phases]
    horizon = HorizonInput(
        com_state=np.array([com_initial.x, com_initial.y, com_initial.z]),
        com_reference=com_reference,
        support=tuple(p.support for p in phases),
        preview_phase=preview_phase,
        foot_reference=np.array([[p.foot_reference.left, p.foot_reference.right] for p in phases]),
        feet_committed=np.array([feet_committed.left, feet_committed.right]),
        sample_phase=np.zeros(0, dtype=np.int64) if sample_phase is None else sample_phase,
        centre_weights=centre_weights,
        capture_point=capture_point,
        feet_pinned=pins if np.isfinite(pins).any() else None,
        zmp_yaw=zmp_yaw,
        foot_yaw=None if all(p.foot_yaw is None for p in phases) else np.array(yaws),
    )
    return Problem(dataclasses.replace(config, phases=len(phases)), horizon)


def _parts(config: GeneratorConfig, horizon: HorizonInput) -> SimpleNamespace:
    """The inverse of :func:`_problem`: the file's parts of ``config`` and ``horizon``."""

    def pins(k: int) -> Any:
        if horizon.feet_pinned is None or not np.isfinite(horizon.feet_pinned[k]).any():
            return None
        left, right = (tuple(p.tolist()) if np.isfinite(p).all() else None for p in horizon.feet_pinned[k])
        return _Pins(left, right)

    reference, yaw = horizon.foot_reference.tolist(), horizon.foot_yaw
    phases = tuple(
        _Phase(
            support,
            _Feet3(*map(tuple, reference[k])),
            None if yaw is None else _Yaw(*yaw[k].tolist()),
            pins(k),
        )
        for k, support in enumerate(horizon.support)
    )
    return SimpleNamespace(
        config=config,
        com_initial=_Axes(*map(tuple, horizon.com_state.tolist())),
        com_reference=horizon.com_reference,
        phases=phases,
        preview_phase=horizon.preview_phase,
        feet_committed=_Feet2(*map(tuple, horizon.feet_committed.tolist())),
        sample_phase=horizon.sample_phase if len(horizon.sample_phase) else None,
        zmp_yaw=horizon.zmp_yaw,
        centre_weights=horizon.centre_weights,
        capture_point=horizon.capture_point,
    )


#: SQP settings written even when they are the default (the others only when changed).
_SQP_ALWAYS = ("max_iterations", "step_tolerance", "violation_tolerance", "hot_start")
_TOLERANCES = ("step_tolerance", "violation_tolerance")
#: The ``sqp`` object: every SQPSettings field, over SQPSettings.converged(); ``tolerance`` sets both.
SQP_TABLE = Table(
    SQPSettings,
    {
        **{
            f.name: Key(f.name, write="changed")
            for f in dataclasses.fields(SQPSettings)
            if f.name not in _SQP_ALWAYS
        },
        "tolerance": Key(_TOLERANCES, excludes=_TOLERANCES),
    },
    base=SQPSettings.converged,
)
_INDICES = Numbers(None, dtype=int)

#: Where each part of a problem stands in the file (docs/problem-format.md).
PROBLEM_FILE = Table(
    _problem,
    {
        "horizon": {name: Key(f"config.{name}", required=True) for name in ("steps", "dt")},
        "gravity": "config.gravity",
        "weights": "config.weights",
        "com_initial": Key("com_initial", codec_for(_Axes)),
        "com_reference": Key("com_reference", Numbers(None, 3, names="x, y, z")),
        "phases": Key("phases", codec_for(tuple[_Phase, ...])),  # type: ignore[valid-type]
        "preview_phase": Key("preview_phase", _INDICES),
        "feet_committed": Key("feet_committed", codec_for(_Feet2)),
        "zmp_bounds": {axis: Key(f"config.bounds.zmp_{axis}", required=True) for axis in "xy"},
        "foot_distance": {axis: Key(f"config.bounds.foot_distance_{axis}", required=True) for axis in "xy"},
        "min_zdd_plus_g": Key(
            "config.bounds.min_zdd_plus_g",
            default=lambda given: 0.1 * given.get("config.gravity", GeneratorConfig.gravity),
        ),
        "max_zdd_plus_g": Key("config.bounds.max_zdd_plus_g", write="set"),
        "com_height_bounds": Key("config.bounds.com_height", write="set"),
        "double_support": Key("config.bounds.double_support", write="set"),
        "leg_reach": Key("config.reach", write="set"),
        "zmp_yaw": Key("zmp_yaw", Numbers(None), write="set"),
        "zmp_sample_times": Key("config.zmp_sample_times", write="set"),
        "sample_phase": Key("sample_phase", _INDICES, write="set"),
        "centre_weights": Key("centre_weights", Numbers(None, 2, names="left, right"), write="set"),
        "capture_height": Key("config.capture_height", write="set"),
        "capture_point": Key("capture_point", Numbers(2, names="x, y"), write="set"),
        "terrain": Key("config.terrain", required=True),
        "sqp": Key("config.sqp", SQP_TABLE, default=lambda given: SQPSettings.converged()),
        "backend": "config.backend",
        "constant_height": "config.constant_height",
    },
    skip=("config",),
)


#: Top-level keys a problem must have.
REQUIRED_KEYS = tuple(name for name in PROBLEM_FILE.layout if PROBLEM_FILE.required(name))
#: Top-level keys a problem may have (defaults in ``docs/problem-format.md``).
OPTIONAL_KEYS = tuple(name for name in PROBLEM_FILE.layout if not PROBLEM_FILE.required(name))


def problem_from_dict(data: Any, *, source: str = "problem") -> Problem:
    """Validate a problem (the parsed JSON object) and build the generator's inputs.

    Args:
        data: The problem as a mapping (see ``docs/problem-format.md``). It is not modified.
        source: How to name the whole problem in an error (e.g. the file name).

    Returns:
        ``(config, horizon)``; ``config.steps``, ``config.phases`` match ``horizon``.

    Raises:
        ConfigError: The first problem found, naming its field.
    """
    if not isinstance(data, Mapping):
        raise ConfigError(source, data, "a JSON object with keys " + ", ".join(PROBLEM_FILE.layout))
    problem: Problem = PROBLEM_FILE.decode(data, "")
    return problem


# --------------------------------------------------------------------------------------------
# (GeneratorConfig, HorizonInput) -> dict


def problem_to_dict(config: GeneratorConfig, horizon: HorizonInput) -> dict[str, Any]:
    """The problem-file form of ``config`` and ``horizon``; :func:`problem_from_dict` inverts it.

    Every optional key is written explicitly, so the file does not depend on defaults.

    Raises:
        ConfigError: ``horizon`` does not fit ``config`` (N or M differ), or either uses a
            feature the file format has no key for (e.g. a generator option added after the
            format); the file would silently describe a different problem.
    """
    if horizon.steps != config.steps:
        raise ConfigError("com_reference", f"{horizon.steps} rows", f"{config.steps} rows (horizon.steps)")
    if horizon.phases != config.phases:
        raise ConfigError("phases", f"{horizon.phases} phases", f"{config.phases} phases (config.phases)")
    data = _to_dict(config, horizon)
    _check_expressible(config, horizon, problem_from_dict(data))
    return data


def _to_dict(config: GeneratorConfig, horizon: HorizonInput) -> dict[str, Any]:
    data: dict[str, Any] = PROBLEM_FILE.encode(_parts(config, horizon))
    return data


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        if a is None or b is None or np.shape(a) != np.shape(b):
            return False
        floats = np.asarray(a).dtype.kind == "f" and np.asarray(b).dtype.kind == "f"
        return bool(np.array_equal(a, b, equal_nan=floats))
    return bool(a == b)


def _check_expressible(config: GeneratorConfig, horizon: HorizonInput, back: Problem) -> None:
    """Raise when writing and reading back would not give ``config`` and ``horizon`` again."""
    for prefix, given, read in (("config", config, back.config), ("horizon", horizon, back.horizon)):
        for item in dataclasses.fields(given):
            mine, theirs = getattr(given, item.name), getattr(read, item.name)
            if not _same(mine, theirs):
                raise ConfigError(
                    f"{prefix}.{item.name}",
                    mine,
                    f"{theirs!r} (the problem file format has no key for this setting)",
                )


# --------------------------------------------------------------------------------------------
# files


class _Pairs(dict[str, Any]):
    """A JSON object that remembers keys it saw twice (json keeps the last silently)."""

    duplicates: list[str]


def _object_pairs(pairs: list[tuple[str, Any]]) -> _Pairs:
    out = _Pairs()
    out.duplicates = []
    for key, value in pairs:
        if key in out:
            out.duplicates.append(key)
        out[key] = value
    return out


def _reject_duplicates(value: Any, field: str) -> None:
    if isinstance(value, _Pairs):
        if value.duplicates:
            key = value.duplicates[0]
            raise ConfigError(
                join(field, key), value[key], "each key at most once per object (it appears twice)"
            )
        for key, item in value.items():
            _reject_duplicates(item, join(field, key))
    elif isinstance(value, list):
        for i, item in enumerate(value):
            _reject_duplicates(item, f"{field}[{i}]")


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _plain(x) for k, x in value.items()}
    if isinstance(value, list):
        return [_plain(x) for x in value]
    return value


def parse_json(text: str, source: str) -> Any:
    """Parse JSON text; an error is one :class:`ConfigError` naming ``source`` and the line.

    ``NaN`` and ``Infinity`` literals (which Python's json accepts) parse here and are then
    rejected by the field checks, which name the field. Duplicate keys are rejected.
    """
    try:
        data = json.loads(text, object_pairs_hook=_object_pairs)
    except json.JSONDecodeError as error:
        lines = error.doc.splitlines() or [""]
        line = lines[min(error.lineno, len(lines)) - 1].strip()
        raise ConfigError(
            f"{source} line {error.lineno}", line, f"valid JSON ({error.msg} at column {error.colno})"
        ) from None
    except (ValueError, RecursionError) as error:  # a number of > 4300 digits, absurd nesting
        raise ConfigError(
            source, f"{type(error).__name__}: {error}", "JSON a problem file can hold"
        ) from None
    try:
        _reject_duplicates(data, "")
        return _plain(data)
    except RecursionError:
        raise ConfigError(source, "nesting too deep", "JSON a problem file can hold") from None


def read_problem(path: str | os.PathLike[str]) -> Problem:
    """Read and validate a problem file; ``"-"`` reads standard input.

    Raises:
        ConfigError: Unreadable file, invalid JSON (names the file and line) or a bad field.
    """
    source = "<stdin>" if str(path) == "-" else str(path)
    try:
        if str(path) == "-":
            text = sys.stdin.read()
        else:
            text = Path(path).read_text(encoding="utf-8")
    except OSError as error:
        raise ConfigError(
            "problem file", source, f"an existing, readable file ({error.strerror or error})"
        ) from None
    except UnicodeDecodeError as error:
        raise ConfigError(source, f"byte {error.start}", "UTF-8 text (a JSON problem file)") from None
    return problem_from_dict(parse_json(text, source), source=source)


def write_problem(path: str | os.PathLike[str], config: GeneratorConfig, horizon: HorizonInput) -> Path:
    """Write :func:`problem_to_dict` of ``config`` and ``horizon`` to ``path`` (atomically)."""
    return write_json_atomic(path, problem_to_dict(config, horizon))


def solution_to_dict(plan: Plan) -> dict[str, Any]:
    """The solution-file form of ``plan``: :meth:`Plan.to_dict`, with non-finite numbers as ``null``."""
    solution: dict[str, Any] = finite_or_none(plan.to_dict())
    return solution


def write_solution(path: str | os.PathLike[str], plan: Plan) -> Path:
    """Write ``plan``'s solution JSON to ``path`` atomically."""
    return write_json_atomic(path, solution_to_dict(plan))


# --------------------------------------------------------------------------------------------
# the shipped example


def example_problem_path() -> Path:
    """Path of the packaged example problem (the paper's setting, N = 16, sine terrain)."""
    return Path(str(resources.files("vhwalkgen").joinpath("data", "example_problem.json")))


def load_example_problem() -> Problem:
    """The packaged example problem, read and validated."""
    return read_problem(example_problem_path())


def example_problem_dict() -> dict[str, Any]:
    """The packaged example problem as a fresh dict (safe to modify)."""
    data: dict[str, Any] = json.loads(example_problem_path().read_text(encoding="utf-8"))
    return data
