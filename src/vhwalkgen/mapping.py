"""One loader for the file formats: plain data (parsed TOML or JSON) to the dataclasses and back.

A :class:`Table` puts each parameter of a constructor (a dataclass, or a function) under its own
name or at a dotted target (``"horizon": {"steps": "generator.steps"}``); what a key may hold
comes from the type hints, defaults and hard checks from the dataclasses themselves. Every error is
one :class:`ConfigError` naming the file's dotted path (``bounds.zmp_x[1]``, ``footsteps[2].side``).
"""

from __future__ import annotations

import dataclasses
import enum
import functools
import inspect
import types
import typing
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from vhwalkgen import _validate as v
from vhwalkgen.errors import ConfigError

__all__ = ["Codec", "Key", "Numbers", "Table", "Tagged", "Forms", "Choice", "codec_for", "register", "join"]


def join(path: str, key: str) -> str:
    """``path.key`` (``key`` at the top level)."""
    return f"{path}.{key}" if path else key


def _is_list(value: Any) -> bool:
    return isinstance(value, (list, tuple)) or (isinstance(value, np.ndarray) and value.ndim >= 1)


class Codec:
    """How one value is read from plain data (``decode``, raising a ConfigError) and written back."""

    what = "a value"

    def decode(self, value: Any, path: str) -> Any:
        """The value read from ``value``, the file's entry at ``path``."""
        raise NotImplementedError

    def encode(self, value: Any) -> Any:
        """``value`` as plain data in the file's layout."""
        return value


class _Scalar(Codec):
    WHAT = {float: "a finite number", int: "a whole number", bool: "true or false", str: "text"}

    def __init__(self, kind: type) -> None:
        self.kind, self.what = kind, self.WHAT[kind]

    def decode(self, value: Any, path: str) -> Any:  # noqa: D102
        if self.kind is float:
            return v.real(path, value)
        if self.kind is int:
            return v.whole(path, value)
        if not isinstance(value, self.kind):
            raise ConfigError(path, value, self.what)
        return value


class Choice(Codec):
    """One of an :class:`enum.Enum`'s values."""

    def __init__(self, build: type[enum.Enum]) -> None:
        self.names, self.build = tuple(m.value for m in build), build
        quoted = [f'"{n}"' for n in self.names]
        self.what = "one of " + ", ".join(quoted[:-1]) + " or " + quoted[-1]

    def decode(self, value: Any, path: str) -> Any:  # noqa: D102
        if not isinstance(value, str) or value not in self.names:
            raise ConfigError(path, value, self.what)
        return self.build(value)

    def encode(self, value: Any) -> Any:  # noqa: D102
        return value.value if isinstance(value, enum.Enum) else value


class _Sequence(Codec):
    """``tuple[T, ...]`` (any length) or ``tuple[A, B, C]`` (exactly these)."""

    def __init__(self, items: list[Codec], repeat: bool) -> None:
        self.items, self.repeat = items, repeat
        plural = {"a finite number": "numbers", "a whole number": "whole numbers"}
        if repeat:
            self.what = f"a list of {plural.get(items[0].what, items[0].what)}"
        else:
            self.what = f"a list of {len(items)} " + (
                "numbers" if all(c.what == "a finite number" for c in items) else "values"
            )

    def _codecs(self, value: Any) -> list[Codec]:
        return self.items * len(value) if self.repeat else self.items

    def decode(self, value: Any, path: str) -> Any:  # noqa: D102
        if not _is_list(value):
            raise ConfigError(path, value, self.what)
        if not self.repeat and len(value) != len(self.items):
            raise ConfigError(path, value, f"{self.what}, not {len(value)}")
        return tuple(
            c.decode(x, f"{path}[{i}]")
            for i, (c, x) in enumerate(zip(self._codecs(value), value, strict=True))
        )

    def encode(self, value: Any) -> Any:  # noqa: D102
        return [c.encode(x) for c, x in zip(self._codecs(value), value, strict=True)]


class Numbers(Codec):
    """Nested lists of numbers of a ``shape`` (``None``: any length), read as an array of ``dtype``."""

    def __init__(self, *shape: int | None, names: str = "", dtype: type = float) -> None:
        self.shape, self.names, self.dtype = shape, names, dtype
        self.what = f"a list of {shape[-1] or 'any number of'} numbers" + (f" [{names}]" if names else "")
        for size in reversed(shape[:-1]):
            self.what = f"a list of {size or 'any number of'} rows ({self.what})"

    def decode(self, value: Any, path: str) -> Any:  # noqa: D102
        return np.array(self._rows(value, path, 0), dtype=self.dtype)

    def _rows(self, value: Any, path: str, depth: int) -> Any:
        if depth == len(self.shape):
            if self.dtype is float:
                return v.real(path, value)
            number = v.whole(path, value)
            if abs(number) >= 2**62:  # beyond an int64 index
                raise ConfigError(path, value, "a whole number of magnitude < 2**62")
            return number
        what, size = Numbers(*self.shape[depth:], names=self.names).what, self.shape[depth]
        if not _is_list(value) or (size is not None and len(value) != size):
            raise ConfigError(path, value, what)
        return [self._rows(x, f"{path}[{i}]", depth + 1) for i, x in enumerate(value)]

    def encode(self, value: Any) -> Any:  # noqa: D102
        return np.asarray(value).tolist()


class _Optional(Codec):
    """``T | None``: ``null`` reads as ``None``."""

    def __init__(self, inner: Codec) -> None:
        self.inner, self.what = inner, inner.what

    def decode(self, value: Any, path: str) -> Any:  # noqa: D102
        return None if value is None else self.inner.decode(value, path)

    def encode(self, value: Any) -> Any:  # noqa: D102
        return None if value is None else self.inner.encode(value)


class _Either(Codec):
    """A scalar or a list (``Axes | float``), by the value's shape; equal entries are written as one."""

    def __init__(self, scalar: Codec, sequence: Codec) -> None:
        self.scalar, self.sequence = scalar, sequence
        self.what = f"{scalar.what}, or {sequence.what}"

    def decode(self, value: Any, path: str) -> Any:  # noqa: D102
        if _is_list(value):
            return self.sequence.decode(value, path)
        try:
            return self.scalar.decode(value, path)
        except ConfigError:
            raise ConfigError(path, value, self.what) from None

    def encode(self, value: Any) -> Any:  # noqa: D102
        if not _is_list(value):
            return self.scalar.encode(value)
        return self.scalar.encode(value[0]) if len(set(value)) == 1 else self.sequence.encode(value)


@dataclasses.dataclass(frozen=True)
class Key:
    """Where a value stands: ``target``, a dotted path through the constructor's parameters.

    A tuple of targets is a shorthand setting each, never written. ``codec`` defaults to the
    target's type hint's; ``required`` even with a default; ``default(decoded)`` for a left-out
    key; ``excludes``: keys not to give with it; ``write``: ``"always"``, ``"set"`` (not None or
    empty), ``"changed"``.
    """

    target: str | tuple[str, ...]
    codec: Codec | None = None
    required: bool = False
    default: Callable[[dict[str, Any]], Any] | None = None
    excludes: tuple[str, ...] = ()
    write: str = "always"

    @property
    def targets(self) -> tuple[str, ...]:
        """The dotted targets, as a tuple."""
        return (self.target,) if isinstance(self.target, str) else self.target


@functools.cache
def params(build: Callable[..., Any]) -> dict[str, tuple[Any, bool]]:
    """A constructor's parameters: ``name -> (type hint, has a default)``."""
    hints = typing.get_type_hints(build) if dataclasses.is_dataclass(build) else {}
    init = vars(build).get("__init__") if isinstance(build, type) else build
    if init is not None and not dataclasses.is_dataclass(build):
        hints.update(typing.get_type_hints(init))
    elif isinstance(build, type) and not hints.keys() >= set(inspect.signature(build).parameters):
        hints.update(typing.get_type_hints(init))  # a dataclass with its own __init__
    return {
        p.name: (hints.get(p.name, Any), p.default is not inspect.Parameter.empty)
        for p in inspect.signature(build).parameters.values()
    }


def _walk(layout: Mapping[str, Any], at: str = "") -> list[tuple[str, Key]]:
    """``(file path, Key)`` of every key of ``layout``, its tables' too."""
    out: list[tuple[str, Key]] = []
    for name, entry in layout.items():
        if isinstance(entry, Mapping):
            out += _walk(entry, join(at, name))
        else:
            out.append((join(at, name), entry if isinstance(entry, Key) else Key(entry)))
    return out


class Table(Codec):
    """A file table (an object) read as ``build(**parameters)`` (a dataclass or another constructor).

    ``layout``: the keys that are not a parameter under its own name (a nested mapping is a table);
    ``skip``: parameters not in the file; ``base()``: the values of the parameters left out,
    instead of their defaults; ``what``: the table in words.
    """

    def __init__(
        self,
        build: Callable[..., Any],
        layout: Mapping[str, Any] | None = None,
        *,
        skip: typing.Iterable[str] = (),
        base: Callable[[], Any] | None = None,
        what: str = "",
    ) -> None:
        self.build, self.base, layout = build, base, dict(layout or {})
        named = {k.target.split(".")[0] for _, k in _walk(layout) if isinstance(k.target, str)}
        self.layout = {**{n: n for n in params(build) if n not in named | set(skip)}, **layout}
        self.what = what or "a table with keys " + ", ".join(self.layout)
        self.paths: dict[str, str] = {}
        for path, key in _walk(self.layout):
            for target in key.targets:
                self.paths.setdefault(target, path)

    def keys(self, at: str = "") -> dict[str, set[str]]:
        """Every key by table, ``at`` a prefix: ``{"": top level, "horizon": ..., "footsteps[]": ...}``."""
        out: dict[str, set[str]] = {at: set(self.layout)}
        for path, key in _walk(self.layout, at):
            out.setdefault(path.rpartition(".")[0], set()).add(path.rpartition(".")[2])
            codec = key.codec or codec_for(self._resolve(key.targets[0])[0])
            codec = codec.inner if isinstance(codec, _Optional) else codec
            if isinstance(codec, _Sequence) and codec.repeat:
                codec, path = codec.items[0], path + "[]"
            if isinstance(codec, Table):
                out.update(codec.keys(path))
            elif isinstance(codec, Forms):
                out[path] = {name for table in codec.tables for name in table.layout}
            elif isinstance(codec, Tagged):
                out.update({f"{path}.{k}": {codec.tag, *t.layout} for k, t in codec.tables.items()})
        return out

    def _resolve(self, target: str) -> tuple[Any, bool]:
        """The type hint of a dotted target, and whether it has a default."""
        hint, has, form = Any, False, params(self.build)
        for part in target.split("."):
            hint, has = form[part]
            form = params(hint) if dataclasses.is_dataclass(hint) else {}  # type: ignore[arg-type]
        return hint, has

    def required(self, name: str) -> bool:
        """Whether the key ``name`` (or a key of the table ``name``) must be given."""
        keys = [k for path, k in _walk(self.layout) if path.split(".")[0] == name]
        return any(k.required or not all(self._resolve(t)[1] for t in k.targets) for k in keys)

    def decode(self, value: Any, path: str) -> Any:  # noqa: D102
        given: dict[str, tuple[Any, str]] = {}
        self._collect(self.layout, value, path, given, self.what)
        for _, key in _walk(self.layout):
            if key.default is not None and not any(t in given for t in key.targets):
                decoded = {t: x for t, (x, _) in given.items()}
                given.update({t: (key.default(decoded), self.paths[t]) for t in key.targets})
        return self._make(self.build, "", given, path)

    def _collect(self, layout: Mapping[str, Any], value: Any, path: str, given: dict, what: str) -> None:
        if not isinstance(value, Mapping):
            raise ConfigError(path or "file", value, what)
        for name in value:
            if name not in layout:
                raise ConfigError(join(path, str(name)), value[name], "one of the keys " + ", ".join(layout))
        for name, entry in layout.items():
            where = join(path, name)
            if isinstance(entry, Mapping):
                if name in value:
                    self._collect(entry, value[name], where, given, "a table with keys " + ", ".join(entry))
                elif any(k.required for _, k in _walk(entry)):
                    raise ConfigError(where, None, "a table (the key is missing and it is required)")
                continue
            key = entry if isinstance(entry, Key) else Key(entry)
            if name not in value:
                if key.required or not all(self._resolve(t)[1] for t in key.targets):
                    raise ConfigError(where, None, "a value (the key is missing and it is required)")
                continue
            for other in key.excludes:
                if other in value:
                    raise ConfigError(
                        join(path, other), value[other], f"to be left out when {where} is given"
                    )
            for target in key.targets:
                codec = key.codec or codec_for(self._resolve(target)[0])
                given[target] = (codec.decode(value[name], where), where)

    def _make(self, build: Callable[..., Any], prefix: str, given: dict, path: str) -> Any:
        kwargs: dict[str, Any] = {}
        for name, (hint, has) in params(build).items():
            target = prefix + name
            inside = [t for t in (given if has else self.paths) if t.startswith(target + ".")]
            if target in given:
                kwargs[name] = given[target][0]
            elif inside:
                kwargs[name] = self._make(hint, target + ".", given, path)
        if self.base is not None and not prefix:
            start = self.base()
            kwargs = {**{n: getattr(start, n) for n in params(build)}, **kwargs}
        try:
            return build(**kwargs)
        except ConfigError as error:  # named by the dataclass: rename it to the file's path
            head, bracket, rest = error.field.partition("[")
            target = prefix + head.rsplit(".", 1)[-1]
            where = given[target][1] if target in given else self.paths.get(target)
            if where is not None:
                raise ConfigError(where + bracket + rest, error.value, error.allowed) from None
            if error.field.startswith(path):
                raise
            raise ConfigError(path, error.value, error.allowed) from None

    def encode(self, value: Any) -> dict[str, Any]:  # noqa: D102
        base = self.base() if self.base is not None else None
        out: dict[str, Any] = {}
        for path, key in _walk(self.layout):
            if len(key.targets) > 1:
                continue  # a shorthand: its targets are written under their own keys
            item = functools.reduce(getattr, key.targets[0].split("."), value)
            if key.write == "set" and (item is None or (_is_list(item) and len(item) == 0)):
                continue
            if key.write == "changed" and base is not None:
                if np.array_equal(item, functools.reduce(getattr, key.targets[0].split("."), base)):
                    continue
            *tables, leaf = path.split(".")
            functools.reduce(lambda node, name: node.setdefault(name, {}), tables, out)[leaf] = (
                key.codec or codec_for(self._resolve(key.targets[0])[0])
            ).encode(item)
        return out


class Tagged(Codec):
    """A table whose ``tag`` key (``kind``) chooses the :class:`Table`: ``{"kind": "sine", ...}``."""

    def __init__(self, tables: Mapping[str, Table], tag: str = "kind") -> None:
        self.tables, self.tag = dict(tables), tag
        self.what = f'a table such as {{"{tag}": "{next(iter(tables))}", ...}}'

    def decode(self, value: Any, path: str) -> Any:  # noqa: D102
        if not isinstance(value, Mapping):
            raise ConfigError(path, value, self.what)
        name = value.get(self.tag)
        if not isinstance(name, str) or name not in self.tables:
            raise ConfigError(join(path, self.tag), name, f"one of {sorted(self.tables)}")
        table, rest = self.tables[name], {k: x for k, x in value.items() if k != self.tag}
        for key in sorted(set(rest) - set(table.layout)):
            raise ConfigError(join(path, key), rest[key], f"one of the {name} keys {sorted(table.layout)}")
        return table.decode(rest, path)

    def encode(self, value: Any) -> Any:  # noqa: D102
        return value.to_dict()


class Forms(Codec):
    """A table read by the first :class:`Table` whose keys it has (``{time, velocity_change}``, ...)."""

    def __init__(self, *tables: Table, what: str) -> None:
        self.tables, self.what = tables, what

    def decode(self, value: Any, path: str) -> Any:  # noqa: D102
        if not isinstance(value, Mapping):
            raise ConfigError(path, value, "a table: " + self.what)
        for table in self.tables:
            needed = {k for k, (_, has) in params(table.build).items() if not has}
            if needed <= set(value) <= set(table.layout):
                return table.decode(value, path)
        raise ConfigError(path, dict(value), self.what)

    def encode(self, value: Any) -> Any:  # noqa: D102
        return next(t for t in self.tables if t.build is type(value)).encode(value)


_REGISTERED: dict[Any, Codec] = {}


def register(hint: Any, codec: Codec) -> None:
    """Read values of type ``hint`` with ``codec`` wherever a type hint names it (e.g. Terrain)."""
    _REGISTERED[hint] = codec


def codec_for(hint: Any) -> Codec:
    """The codec of a type hint (``float``, ``tuple[float, float] | None``, a dataclass, ...)."""
    if hint in _REGISTERED:
        return _REGISTERED[hint]
    if hint in _Scalar.WHAT:
        return _Scalar(hint)
    if isinstance(hint, type) and issubclass(hint, enum.Enum):
        return Choice(hint)
    if dataclasses.is_dataclass(hint):
        register(hint, Table(hint))  # type: ignore[arg-type]
        return _REGISTERED[hint]
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin is tuple:
        repeat = len(args) == 2 and args[1] is Ellipsis
        return _Sequence([codec_for(a) for a in args[: 1 if repeat else None]], repeat)
    if origin in (typing.Union, types.UnionType):
        members = [codec_for(a) for a in args if a is not type(None)]
        members.sort(key=lambda c: isinstance(c, _Sequence))
        inner = members[0] if len(members) == 1 else _Either(*members)
        return _Optional(inner) if type(None) in args else inner
    raise TypeError(f"no file codec for {hint!r}")  # pragma: no cover - a programming error
