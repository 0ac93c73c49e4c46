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
import math
import os
import sys
from collections.abc import Mapping, Sequence
from importlib import resources
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from vhwalkgen import _validate as v
from vhwalkgen.errors import ConfigError
from vhwalkgen.footsteps.support import FOOT_NAMES, Support
from vhwalkgen.generator import GeneratorConfig, Plan
from vhwalkgen.io.atomic import write_atomic
from vhwalkgen.mpc.bounds import Bounds
from vhwalkgen.mpc.horizon import HorizonInput
from vhwalkgen.mpc.weights import Weights
from vhwalkgen.qp import BACKENDS, DEFAULT_BACKEND
from vhwalkgen.sqp.settings import SQPSettings
from vhwalkgen.terrain.factory import terrain_from_dict

__all__ = [
    "Problem",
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

#: Top-level keys a problem must have.
REQUIRED_KEYS = (
    "horizon",
    "com_initial",
    "com_reference",
    "phases",
    "preview_phase",
    "feet_committed",
    "zmp_bounds",
    "foot_distance",
    "terrain",
)
#: Top-level keys a problem may have (defaults in ``docs/problem-format.md``).
OPTIONAL_KEYS = (
    "gravity",
    "weights",
    "min_zdd_plus_g",
    "max_zdd_plus_g",
    "com_height_bounds",
    "zmp_yaw",
    "zmp_sample_times",
    "sample_phase",
    "centre_weights",
    "capture_height",
    "capture_point",
    "sqp",
    "backend",
    "constant_height",
)
_KNOWN = REQUIRED_KEYS + OPTIONAL_KEYS

#: SQP settings of a problem without an ``"sqp"`` key: iterate to convergence.
DEFAULT_SQP = SQPSettings.converged()

_AXES = ("x", "y", "z")
_SUPPORTS = '"left", "right" or "double"'


class Problem(NamedTuple):
    """A problem file's content: unpacks as ``config, horizon = problem``."""

    config: GeneratorConfig
    horizon: HorizonInput


# --------------------------------------------------------------------------------------------
# structural checks, each raising one ConfigError with the field's path


def _join(parent: str, key: str) -> str:
    return f"{parent}.{key}" if parent else key


def _table(
    field: str, value: Any, required: Sequence[str], optional: Sequence[str] = (), *, what: str = ""
) -> Mapping[str, Any]:
    """``value`` is an object with all of ``required``, maybe some of ``optional``, nothing else."""
    known = list(required) + list(optional)
    if not isinstance(value, Mapping):
        described = what or "an object with keys " + ", ".join(known)
        raise ConfigError(field or "problem", value, described)
    for key in value:
        if key not in known:
            allowed = "one of the known keys: " + ", ".join(known)
            raise ConfigError(_join(field, str(key)), value[key], allowed)
    for key in required:
        if key not in value:
            raise ConfigError(_join(field, key), None, "a value (the key is missing and it is required)")
    return value


def _is_list(value: Any) -> bool:
    return isinstance(value, (list, tuple)) or (isinstance(value, np.ndarray) and value.ndim >= 1)


def _list(field: str, value: Any, what: str, length: int | None = None) -> Sequence[Any]:
    """A JSON array, of exactly ``length`` entries when given."""
    if not _is_list(value):
        raise ConfigError(field, value, what)
    if length is not None and len(value) != length:
        raise ConfigError(field, value, f"{what}, not {len(value)}")
    return value


def _number(field: str, value: Any, *, minimum: float | None = None, exclusive: bool = False) -> float:
    return v.real(field, value, minimum=minimum, exclusive=exclusive)


def _vector(field: str, value: Any, names: str) -> list[float]:
    """``len(names.split(", "))`` finite numbers, e.g. ``names = "x, y, z"``."""
    count = len(names.split(", "))
    items = _list(field, value, f"a list of {count} numbers [{names}]", count)
    return [_number(f"{field}[{i}]", item) for i, item in enumerate(items)]


def _interval(field: str, value: Any) -> tuple[float, float]:
    low, high = _vector(field, value, "min, max")
    if low > high:
        raise ConfigError(field, value, "[min, max] with min <= max")
    return low, high


def _whole(field: str, value: Any, *, minimum: int, maximum: int | None = None) -> int:
    """A whole number; ``3.0`` is accepted as ``3`` (same value), ``3.5`` and ``true`` are not."""
    allowed = f"a whole number >= {minimum}" if maximum is None else f"a whole number in {minimum}..{maximum}"
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ConfigError(field, value, allowed)
    if isinstance(value, (float, np.floating)) and not (math.isfinite(value) and float(value).is_integer()):
        raise ConfigError(field, value, allowed)
    number = int(value)
    if number < minimum or (maximum is not None and number > maximum):
        raise ConfigError(field, value, allowed)
    return number


def _flag(field: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise ConfigError(field, value, "true or false")
    return value


# --------------------------------------------------------------------------------------------
# dict -> (GeneratorConfig, HorizonInput)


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
        raise ConfigError(source, data, "a JSON object with keys " + ", ".join(_KNOWN))
    top = _table("", data, REQUIRED_KEYS, OPTIONAL_KEYS)

    horizon = _table("horizon", top["horizon"], ("steps", "dt"))
    steps = _whole("horizon.steps", horizon["steps"], minimum=1)
    dt = _number("horizon.dt", horizon["dt"], minimum=0.0, exclusive=True)
    gravity = _number("gravity", top.get("gravity", 9.81), minimum=0.0, exclusive=True)

    weights_spec = _table("weights", top.get("weights", {}), (), ("jerk", "velocity", "com", "foot"))
    for name, value in weights_spec.items():
        if _is_list(value):
            _vector(f"weights.{name}", value, "x, y, z")
        elif isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise ConfigError(f"weights.{name}", value, "a number, or three [x, y, z]")
        else:
            _number(f"weights.{name}", value)
    weights = Weights.from_dict(dict(weights_spec))

    initial = _table("com_initial", top["com_initial"], _AXES)
    com_state = [
        _vector(f"com_initial.{axis}", initial[axis], "position, velocity, acceleration") for axis in _AXES
    ]

    rows = _list("com_reference", top["com_reference"], "a list of [x, y, z] rows, one per preview step")
    if len(rows) != steps:
        raise ConfigError(
            "com_reference",
            f"{len(rows)} rows",
            f"{steps} rows, one per preview step (horizon.steps = {steps})",
        )
    com_reference = [_vector(f"com_reference[{j}]", row, "x, y, z") for j, row in enumerate(rows)]

    phase_list = _list("phases", top["phases"], "a non-empty list of phases")
    if len(phase_list) == 0:
        raise ConfigError("phases", phase_list, "a non-empty list of phases (phases[0] is the current one)")
    supports: list[Support] = []
    foot_reference: list[list[list[float]]] = []
    foot_yaw = np.zeros((len(phase_list), 2))
    pins = np.full((len(phase_list), 2, 2), np.nan)
    for k, phase in enumerate(phase_list):
        name = f"phases[{k}]"
        _table(
            name,
            phase,
            ("support", "foot_reference"),
            ("foot_yaw", "pinned"),
            what='an object {"support": ..., "foot_reference": ...} (optional: "foot_yaw", "pinned")',
        )
        if "foot_yaw" in phase:
            yaws = _table(f"{name}.foot_yaw", phase["foot_yaw"], FOOT_NAMES)
            foot_yaw[k] = [_number(f"{name}.foot_yaw.{foot}", yaws[foot]) for foot in FOOT_NAMES]
        if "pinned" in phase:
            pinned = _table(f"{name}.pinned", phase["pinned"], (), FOOT_NAMES)
            for f, foot in enumerate(FOOT_NAMES):
                if pinned.get(foot) is not None:
                    pins[k, f] = _vector(f"{name}.pinned.{foot}", pinned[foot], "x, y")
        support = phase["support"]
        if not isinstance(support, str) or support not in {s.value for s in Support}:
            raise ConfigError(f"{name}.support", support, f"one of {_SUPPORTS}")
        supports.append(Support(support))
        feet = _table(f"{name}.foot_reference", phase["foot_reference"], FOOT_NAMES)
        foot_reference.append(
            [_vector(f"{name}.foot_reference.{foot}", feet[foot], "x, y, z") for foot in FOOT_NAMES]
        )
    phases = len(supports)

    indices = _list("preview_phase", top["preview_phase"], "a list of phase indices, one per preview step")
    if len(indices) != steps:
        raise ConfigError(
            "preview_phase",
            f"{len(indices)} entries",
            f"{steps} entries, one per preview step (horizon.steps = {steps})",
        )
    preview_phase: list[int] = []
    for j, index in enumerate(indices):
        lowest = preview_phase[-1] if preview_phase else 0
        number = _whole(f"preview_phase[{j}]", index, minimum=0, maximum=phases - 1)
        if number < lowest:
            raise ConfigError(
                f"preview_phase[{j}]",
                index,
                f"a phase index >= {lowest} (the previous step's; non-decreasing)",
            )
        preview_phase.append(number)

    committed = _table("feet_committed", top["feet_committed"], FOOT_NAMES)
    feet_committed = [_vector(f"feet_committed.{foot}", committed[foot], "x, y") for foot in FOOT_NAMES]

    zmp = _table("zmp_bounds", top["zmp_bounds"], ("x", "y"))
    zmp_x, zmp_y = (_interval(f"zmp_bounds.{axis}", zmp[axis]) for axis in ("x", "y"))
    for axis, (low, high) in (("x", zmp_x), ("y", zmp_y)):
        if not low <= 0.0 <= high:
            raise ConfigError(
                f"zmp_bounds.{axis}", [low, high], "[min, max] with min <= 0 <= max (a box around the centre)"
            )
    distance = _table("foot_distance", top["foot_distance"], ("x", "y"))
    distance_x, distance_y = (_interval(f"foot_distance.{axis}", distance[axis]) for axis in ("x", "y"))
    margin = _number("min_zdd_plus_g", top.get("min_zdd_plus_g", 0.1 * gravity), minimum=0.0, exclusive=True)
    top_push = top.get("max_zdd_plus_g")
    if top_push is not None:
        top_push = _number("max_zdd_plus_g", top_push, minimum=margin)
    height_band = top.get("com_height_bounds")
    if height_band is not None:
        height_band = _interval("com_height_bounds", height_band)
    sample_times = _list("zmp_sample_times", top.get("zmp_sample_times", []), "a list of times [s]")
    samples = len(sample_times)
    sample_phase: list[int] = []
    if samples or "sample_phase" in top:
        what = f"{samples} phase indices, one per zmp_sample_times entry"
        indices = _list("sample_phase", top.get("sample_phase"), what)
        if len(indices) != samples:
            raise ConfigError("sample_phase", f"{len(indices)} entries", what)
        sample_phase = [
            _whole(f"sample_phase[{k}]", i, minimum=0, maximum=phases - 1) for k, i in enumerate(indices)
        ]
    zmp_yaw = None
    if "zmp_yaw" in top:
        count = steps + samples
        what = f"a list of {count} angles, one per preview step then one per extra sample"
        angles = _list("zmp_yaw", top["zmp_yaw"], what, count)
        zmp_yaw = np.array([_number(f"zmp_yaw[{j}]", a) for j, a in enumerate(angles)])
    centre_weights = None
    if "centre_weights" in top:
        count = steps + samples
        rows_w = _list("centre_weights", top["centre_weights"], f"{count} rows [left, right]", count)
        centre_weights = np.array(
            [_vector(f"centre_weights[{j}]", row, "left, right") for j, row in enumerate(rows_w)]
        )
    capture_height = top.get("capture_height")
    if capture_height is not None:
        capture_height = _number("capture_height", capture_height, minimum=0.0, exclusive=True)
    capture_point = None
    if "capture_point" in top:
        capture_point = np.array(_vector("capture_point", top["capture_point"], "x, y"))

    terrain_spec = top["terrain"]
    if (
        isinstance(terrain_spec, Mapping)
        and "kind" in terrain_spec
        and not isinstance(terrain_spec["kind"], str)
    ):
        raise ConfigError("terrain.kind", terrain_spec["kind"], 'a terrain name such as "flat" or "sine"')
    terrain = terrain_from_dict(
        dict(terrain_spec) if isinstance(terrain_spec, Mapping) else terrain_spec, "terrain"
    )
    sqp = _sqp_settings(top["sqp"]) if "sqp" in top else DEFAULT_SQP
    backend = top.get("backend", DEFAULT_BACKEND)
    if not isinstance(backend, str) or backend not in BACKENDS:
        raise ConfigError("backend", backend, "one of " + ", ".join(sorted(BACKENDS)))
    constant_height = _flag("constant_height", top.get("constant_height", False))

    bounds = Bounds(
        zmp_x=zmp_x,
        zmp_y=zmp_y,
        foot_distance_x=distance_x,
        foot_distance_y=distance_y,
        min_zdd_plus_g=margin,
        max_zdd_plus_g=top_push,
        com_height=height_band,
    )
    config = GeneratorConfig(
        steps=steps,
        dt=dt,
        phases=phases,
        gravity=gravity,
        weights=weights,
        bounds=bounds,
        terrain=terrain,
        constant_height=constant_height,
        zmp_sample_times=tuple(_number(f"zmp_sample_times[{k}]", t) for k, t in enumerate(sample_times)),
        capture_height=capture_height,
        sqp=sqp,
        backend=backend,
    )
    horizon_input = HorizonInput(
        com_state=np.array(com_state),
        com_reference=np.array(com_reference),
        support=tuple(supports),
        preview_phase=np.array(preview_phase, dtype=np.int64),
        foot_reference=np.array(foot_reference),
        feet_committed=np.array(feet_committed),
        sample_phase=np.array(sample_phase, dtype=np.int64),
        centre_weights=centre_weights,
        capture_point=capture_point,
        feet_pinned=pins if np.isfinite(pins).any() else None,
        zmp_yaw=zmp_yaw,
        foot_yaw=foot_yaw if any("foot_yaw" in phase for phase in phase_list) else None,
    )
    return Problem(config, horizon_input)


_SQP_FLAGS = ("hot_start", "line_search", "diagnose_infeasibility", "soft_constraints")
_SQP_WHOLE = ("max_iterations", "max_backtracks", "extra_iterations")
_SQP_NUMBERS = ("step_tolerance", "violation_tolerance", "sample_tolerance", "deadline_ms", "soft_penalty")


def _sqp_settings(spec: Any) -> SQPSettings:
    keys = ("tolerance", *_SQP_WHOLE, *_SQP_NUMBERS, *_SQP_FLAGS)
    _table("sqp", spec, (), keys)
    if "tolerance" in spec:
        for key in ("step_tolerance", "violation_tolerance"):
            if key in spec:
                raise ConfigError(f"sqp.{key}", spec[key], "to be left out when sqp.tolerance sets both")
    values: dict[str, Any] = {}
    for key in _SQP_FLAGS:
        values[key] = _flag(f"sqp.{key}", spec.get(key, getattr(DEFAULT_SQP, key)))
    for key in _SQP_WHOLE:
        values[key] = _whole(f"sqp.{key}", spec.get(key, getattr(DEFAULT_SQP, key)), minimum=0)
    tolerance = spec.get("tolerance")
    for key in _SQP_NUMBERS:
        shared = tolerance is not None and key in ("step_tolerance", "violation_tolerance")
        field = "sqp.tolerance" if shared else f"sqp.{key}"
        given = tolerance if shared else spec.get(key, getattr(DEFAULT_SQP, key))
        if given is None and key == "deadline_ms":
            values[key] = None
            continue
        values[key] = _number(field, given, minimum=0.0, exclusive=key != "sample_tolerance")
    return SQPSettings(**values)


# --------------------------------------------------------------------------------------------
# (GeneratorConfig, HorizonInput) -> dict


def _per_axis(values: Sequence[float]) -> float | list[float]:
    """One number when the three axes agree (the form a user would write), else ``[x, y, z]``."""
    first = float(values[0])
    return first if all(float(x) == first for x in values) else [float(x) for x in values]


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


def _phase_dict(horizon: HorizonInput, k: int) -> dict[str, Any]:
    out: dict[str, Any] = {
        "support": horizon.support[k].value,
        "foot_reference": {foot: horizon.foot_reference[k, f].tolist() for f, foot in enumerate(FOOT_NAMES)},
    }
    if horizon.foot_yaw is not None:
        out["foot_yaw"] = {foot: float(horizon.foot_yaw[k, f]) for f, foot in enumerate(FOOT_NAMES)}
    if horizon.feet_pinned is not None and np.isfinite(horizon.feet_pinned[k]).any():
        pins = horizon.feet_pinned[k]
        out["pinned"] = {
            foot: pins[f].tolist() if np.isfinite(pins[f]).all() else None
            for f, foot in enumerate(FOOT_NAMES)
        }
    return out


def _to_dict(config: GeneratorConfig, horizon: HorizonInput) -> dict[str, Any]:
    w, b, s = config.weights, config.bounds, config.sqp
    optional: dict[str, Any] = {}
    if b.max_zdd_plus_g is not None:
        optional["max_zdd_plus_g"] = b.max_zdd_plus_g
    if b.com_height is not None:
        optional["com_height_bounds"] = list(b.com_height)
    if horizon.zmp_yaw is not None:
        optional["zmp_yaw"] = horizon.zmp_yaw.tolist()
    if config.zmp_sample_times:
        optional["zmp_sample_times"] = list(config.zmp_sample_times)
        optional["sample_phase"] = [int(k) for k in horizon.sample_phase]
    if horizon.centre_weights is not None:
        optional["centre_weights"] = horizon.centre_weights.tolist()
    if config.capture_height is not None:
        optional["capture_height"] = config.capture_height
    if horizon.capture_point is not None:
        optional["capture_point"] = horizon.capture_point.tolist()
    return {
        "horizon": {"steps": config.steps, "dt": config.dt},
        "gravity": config.gravity,
        "weights": {name: _per_axis(getattr(w, name)) for name in ("jerk", "velocity", "com", "foot")},
        "com_initial": {axis: [float(x) for x in horizon.com_state[i]] for i, axis in enumerate(_AXES)},
        "com_reference": horizon.com_reference.tolist(),
        "phases": [_phase_dict(horizon, k) for k in range(horizon.phases)],
        "preview_phase": [int(k) for k in horizon.preview_phase],
        "feet_committed": {foot: horizon.feet_committed[f].tolist() for f, foot in enumerate(FOOT_NAMES)},
        "zmp_bounds": {"x": list(b.zmp_x), "y": list(b.zmp_y)},
        "foot_distance": {"x": list(b.foot_distance_x), "y": list(b.foot_distance_y)},
        "min_zdd_plus_g": b.min_zdd_plus_g,
        **optional,
        "terrain": config.terrain.to_dict(),
        "sqp": {
            "max_iterations": s.max_iterations,
            "step_tolerance": s.step_tolerance,
            "violation_tolerance": s.violation_tolerance,
            "hot_start": s.hot_start,
            **{
                key: getattr(s, key)
                for key in (*_SQP_FLAGS, *_SQP_WHOLE, *_SQP_NUMBERS)
                if key not in ("max_iterations", "step_tolerance", "violation_tolerance", "hot_start")
                and getattr(s, key) != getattr(DEFAULT_SQP, key)
            },
        },
        "backend": config.backend,
        "constant_height": config.constant_height,
    }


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
                _join(field, key), value[key], "each key at most once per object (it appears twice)"
            )
        for key, item in value.items():
            _reject_duplicates(item, _join(field, key))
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


def _finite_or_none(value: Any) -> Any:
    """Non-finite floats become ``null`` (strict JSON has no NaN); everything else is unchanged."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _finite_or_none(x) for k, x in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite_or_none(x) for x in value]
    if isinstance(value, np.generic):
        return _finite_or_none(value.item())
    return value


def _format(value: Any, depth: int) -> str:
    pad, inner = "  " * depth, "  " * (depth + 1)
    if isinstance(value, dict) and value:
        items = (f"{inner}{json.dumps(str(k))}: {_format(x, depth + 1)}" for k, x in value.items())
        return "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if isinstance(value, list) and any(isinstance(x, (dict, list)) for x in value):
        return "[\n" + ",\n".join(inner + _format(x, depth + 1) for x in value) + "\n" + pad + "]"
    return json.dumps(value, allow_nan=False)


def dumps(data: Any) -> str:
    """Strict JSON text ending in a newline: indented, each list of numbers on one line.

    Non-finite numbers are written as ``null`` (strict JSON has no NaN); floats are written
    with all their digits, so reading the text back gives the same numbers.
    """
    return _format(_finite_or_none(data), 0) + "\n"


def write_json_atomic(path: str | os.PathLike[str], data: Any) -> Path:
    """Write ``data`` as JSON to ``path`` atomically (see :func:`vhwalkgen.io.atomic.write_atomic`).

    Raises:
        ConfigError: The folder is not writable.
    """
    return write_atomic(path, dumps(data))


def write_problem(path: str | os.PathLike[str], config: GeneratorConfig, horizon: HorizonInput) -> Path:
    """Write :func:`problem_to_dict` of ``config`` and ``horizon`` to ``path`` (atomically)."""
    return write_json_atomic(path, problem_to_dict(config, horizon))


def solution_to_dict(plan: Plan) -> dict[str, Any]:
    """The solution-file form of ``plan``: :meth:`Plan.to_dict`, with non-finite numbers as ``null``."""
    solution: dict[str, Any] = _finite_or_none(plan.to_dict())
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
