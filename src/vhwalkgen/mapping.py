"""One loader for the file formats: plain data (parsed TOML or JSON) to the library's dataclasses and back.

A :class:`Table` says where each field of a constructor (a dataclass, or a function such as
:meth:`Impulse.from_impulse`) stands in a file: by default under its own name, or at another key
(``"horizon": {"steps": "generator.steps"}``: a dotted target into the constructor's nested
dataclasses). What a key may hold comes from the type hints, defaults come from the dataclasses
themselves (a key left out is not passed), and the hard checks are the dataclasses'
``__post_init__``. Every error is one :class:`ConfigError` whose ``field`` is the dotted path in
the file (``bounds.zmp_x[1]``, ``footsteps[2].side``); a check that a dataclass raises under its
own field name is renamed to that field's path. :func:`encode` writes the same layout back.

Numbers: a real number is an int or a float, never ``true``/``false``; a whole number (``int``) is
an int or a float with no fractional part (``3.0`` reads as ``3``), the one meaning everywhere.
"""

from __future__ import annotations

import dataclasses
import enum
import inspect
import types
import typing
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from vhwalkgen import _validate as v
from vhwalkgen.errors import ConfigError

__all__ = ["Key", "Numbers", "Table", "Tagged", "Forms", "Choice", "codec_for", "register", "join"]

_EMPTY = inspect.Parameter.empty


def join(path: str, key: str) -> str:
    """``path.key`` (``key`` at the top level)."""
    return f"{path}.{key}" if path else key


# --------------------------------------------------------------------------------------------
# codecs of single values, chosen by type hint


class Codec:
    """How one value is read from and written to plain data."""

    what = "a value"

    def decode(self, value: Any, path: str) -> Any:
        """The value read from ``value``, the file's entry at ``path``."""
        raise NotImplementedError

    def encode(self, value: Any) -> Any:
        """``value`` as plain data in the file's layout."""
        return value


def _real(value: Any, path: str) -> float:
    return v.real(path, value)


class _Scalar(Codec):
    def __init__(self, kind: type) -> None:
        self.kind = kind
        self.what = {float: "a finite number", int: "a whole number", bool: "true or false", str: "text"}[
            kind
        ]

    def decode(self, value: Any, path: str) -> Any:
        """The value read from ``value``, the file's entry at ``path``."""
        if self.kind is float:
            return _real(value, path)
        if self.kind is int:
            return v.whole(path, value)
        if not isinstance(value, self.kind):
            raise ConfigError(path, value, self.what)
        return value


class Choice(Codec):
    """One of a few names (an :class:`enum.Enum`'s values, or given)."""

    def __init__(self, names: typing.Sequence[str], build: Callable[[str], Any] = str) -> None:
        self.names, self.build = tuple(names), build
        quoted = [f'"{n}"' for n in self.names]
        self.what = "one of " + (
            ", ".join(quoted[:-1]) + " or " + quoted[-1] if len(quoted) > 1 else quoted[0]
        )

    def decode(self, value: Any, path: str) -> Any:
        """The value read from ``value``, the file's entry at ``path``."""
        if not isinstance(value, str) or value not in self.names:
            raise ConfigError(path, value, self.what)
        return self.build(value)

    def encode(self, value: Any) -> Any:
        """``value`` as plain data in the file's layout."""
        return value.value if isinstance(value, enum.Enum) else value


def _is_list(value: Any) -> bool:
    return isinstance(value, (list, tuple)) or (isinstance(value, np.ndarray) and value.ndim >= 1)


class _Sequence(Codec):
    """``tuple[T, ...]`` (any length) or ``tuple[A, B, C]`` (exactly these)."""

    def __init__(self, items: list[Codec], repeat: bool) -> None:
        self.items, self.repeat = items, repeat
        if repeat:
            self.what = f"a list of {_plural(items[0].what)}"
        elif all(isinstance(c, _Scalar) and c.kind is float for c in items):
            self.what = f"a list of {len(items)} numbers"
        else:
            self.what = f"a list of {len(items)}: " + ", ".join(c.what for c in items)

    def decode(self, value: Any, path: str) -> tuple[Any, ...]:
        """The value read from ``value``, the file's entry at ``path``."""
        if not _is_list(value):
            raise ConfigError(path, value, self.what)
        if not self.repeat and len(value) != len(self.items):
            raise ConfigError(path, value, f"{self.what}, not {len(value)}")
        codecs = self.items * len(value) if self.repeat else self.items
        return tuple(c.decode(x, f"{path}[{i}]") for i, (c, x) in enumerate(zip(codecs, value, strict=True)))

    def encode(self, value: Any) -> Any:
        """``value`` as plain data in the file's layout."""
        codecs = self.items * len(value) if self.repeat else self.items
        return [c.encode(x) for c, x in zip(codecs, value, strict=True)]


def _plural(what: str) -> str:
    return {"a finite number": "numbers", "a whole number": "whole numbers"}.get(what, what)


class Numbers(Codec):
    """Nested lists of finite numbers of a shape (``None``: any length), as a float array."""

    def __init__(self, *shape: int | None, names: str = "", dtype: type = float) -> None:
        self.shape, self.names, self.dtype = shape, names, dtype
        inner = f"{shape[-1]} numbers" + (f" [{names}]" if names else "") if shape[-1] else "numbers"
        self.what = f"a list of {inner}"
        for size in reversed(shape[:-1]):
            self.what = f"a list of {size or 'any number of'} rows ({self.what})"

    def decode(self, value: Any, path: str) -> Any:
        """The value read from ``value``, the file's entry at ``path``."""
        return np.array(self._rows(value, path, 0), dtype=self.dtype)

    def _rows(self, value: Any, path: str, depth: int) -> Any:
        if depth == len(self.shape):
            if self.dtype is float:
                return _real(value, path)
            number = v.whole(path, value)
            if abs(number) >= 2**62:  # beyond an int64 index
                raise ConfigError(path, value, "a whole number of magnitude < 2**62")
            return number
        size = self.shape[depth]
        what = Numbers(*self.shape[depth:], names=self.names).what
        if not _is_list(value):
            raise ConfigError(path, value, what)
        if size is not None and len(value) != size:
            raise ConfigError(path, value, f"{what}, not {len(value)}")
        return [self._rows(x, f"{path}[{i}]", depth + 1) for i, x in enumerate(value)]

    def encode(self, value: Any) -> Any:
        """``value`` as plain data in the file's layout."""
        return np.asarray(value).tolist()


class _Optional(Codec):
    """``T | None``: ``null`` (JSON) or the key left out reads as ``None``."""

    def __init__(self, inner: Codec) -> None:
        self.inner, self.what = inner, inner.what

    def decode(self, value: Any, path: str) -> Any:
        """The value read from ``value``, the file's entry at ``path``."""
        return None if value is None else self.inner.decode(value, path)

    def encode(self, value: Any) -> Any:
        """``value`` as plain data in the file's layout."""
        return None if value is None else self.inner.encode(value)


class _Either(Codec):
    """A number or a list (``Axes | float``): chosen by the value's shape; three equal axes write as one."""

    def __init__(self, scalar: Codec, sequence: Codec) -> None:
        self.scalar, self.sequence = scalar, sequence
        self.what = f"{scalar.what}, or {sequence.what}"

    def decode(self, value: Any, path: str) -> Any:
        """The value read from ``value``, the file's entry at ``path``."""
        if _is_list(value):
            return self.sequence.decode(value, path)
        try:
            return self.scalar.decode(value, path)
        except ConfigError:
            raise ConfigError(path, value, self.what) from None

    def encode(self, value: Any) -> Any:
        """``value`` as plain data in the file's layout."""
        if _is_list(value) and len(set(value)) == 1:
            return self.scalar.encode(value[0])
        return self.sequence.encode(value) if _is_list(value) else self.scalar.encode(value)


# --------------------------------------------------------------------------------------------
# tables: the keys of a constructor


@dataclasses.dataclass(frozen=True)
class Key:
    """Where a value of the constructor stands: ``target`` is a dotted path through its parameters.

    Attributes:
        target: ``"generator.sqp.max_iterations"``; a tuple sets every target to the one value.
        codec: How the value is read (default: from the target's type hint).
        required: The key must be given even though the target has a default.
        default: ``f(decoded)`` -> the value when the key is left out (``decoded``: target -> value
            of the keys given), instead of the dataclass default.
        excludes: Keys of the same table that must not be given with this one.
        write: When :func:`encode` writes the key: ``"always"``, ``"set"`` (not ``None``, not empty)
            or ``"changed"`` (not the default).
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


Layout = Mapping[str, "str | Key | Layout"]


class _Form:
    """A constructor's parameters: names, type hints, whether each has a default."""

    def __init__(self, build: Callable[..., Any]) -> None:
        self.build = build
        hints: dict[str, Any] = {}
        if dataclasses.is_dataclass(build):
            hints.update(typing.get_type_hints(build))
        try:
            hints.update(
                typing.get_type_hints(
                    vars(build).get("__init__", build) if isinstance(build, type) else build
                )
            )
        except (NameError, TypeError):  # a generated __init__ whose names do not resolve
            pass
        self.params = {
            p.name: (hints.get(p.name, Any), p.default is not _EMPTY)
            for p in inspect.signature(build).parameters.values()
            if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)
        }


_FORMS: dict[Any, _Form] = {}


def form_of(build: Callable[..., Any]) -> _Form:
    if build not in _FORMS:
        _FORMS[build] = _Form(build)
    return _FORMS[build]


class Table(Codec):
    """A file table (an object) that builds ``build(**fields)``.

    Args:
        build: A dataclass or another constructor.
        layout: Keys that are not a parameter under its own name: ``{"horizon": {"steps":
            "generator.steps"}, "disturbance": "disturbances"}``; a ``Key`` for more.
        skip: Parameters that are not in the file, or only at the targets of ``layout``.
        base: ``base()`` gives the values of the parameters left out (instead of the defaults).
        what: The table in words, for the message when the value is not a table.
        strict: Unknown keys are refused (always, but a :class:`Tagged` table adds its tag).
    """

    def __init__(
        self,
        build: Callable[..., Any],
        layout: Layout | None = None,
        *,
        skip: typing.Iterable[str] = (),
        base: Callable[[], Any] | None = None,
        what: str = "",
        codecs: Mapping[Any, Codec] | None = None,
    ) -> None:
        self.build, self.form, self.base, self.codecs = build, form_of(build), base, codecs or {}
        named = {_root(k.target) for k in _keys(layout or {}) if isinstance(k.target, str)}
        own = {n: n for n in self.form.params if n not in named and n not in set(skip)}
        self.layout: dict[str, Any] = {**own, **(layout or {})}
        self.what = what or "a table with keys " + ", ".join(self.layout)
        self._paths: dict[str, str] = {}
        for path, key in _walk(self.layout, ""):
            for t in key.targets:
                self._paths.setdefault(t, path)

    def keys(self) -> dict[str, set[str]]:
        """Every key by table: ``{"": top level, "horizon": ...}`` (the tables this layout writes)."""
        out: dict[str, set[str]] = {}

        def visit(layout: Mapping[str, Any], at: str) -> None:
            out.setdefault(at, set())
            for name, entry in layout.items():
                out[at].add(name)
                if isinstance(entry, Mapping):
                    visit(entry, join(at, name))

        visit(self.layout, "")
        return out

    def required(self, name: str) -> bool:
        """Whether the key ``name`` (or a key of the table ``name``) must be given."""
        entry = self.layout[name]
        keys = _keys(entry) if isinstance(entry, Mapping) else [self._key(entry)]
        return any(k.required or not all(self._has_default(t) for t in k.targets) for k in keys)

    def codec(self, target: str) -> Codec:
        """The codec of a dotted target, from the type hints along the way."""
        form, hint = self.form, Any
        for part in target.split("."):
            hint = form.params[part][0]
            if dataclasses.is_dataclass(hint):
                form = form_of(hint)  # type: ignore[arg-type]
        return codec_for(hint, self.codecs)

    def _key(self, entry: Any) -> Key:
        return entry if isinstance(entry, Key) else Key(entry)

    def decode(self, value: Any, path: str) -> Any:
        """The value read from ``value``, the file's entry at ``path``."""
        given: dict[str, tuple[Any, str]] = {}
        self._collect(self.layout, value, path, given, self.what)
        self._defaults(self.layout, given)
        return self._make(self.build, "", given, path)

    def _collect(
        self, layout: Mapping[str, Any], value: Any, path: str, given: dict[str, tuple[Any, str]], what: str
    ) -> None:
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
                elif any(k.required for k in _keys(entry)):
                    raise ConfigError(where, None, "a table (the key is missing and it is required)")
                continue
            key = self._key(entry)
            if name not in value:
                if key.required or not all(self._has_default(t) for t in key.targets):
                    raise ConfigError(where, None, "a value (the key is missing and it is required)")
                continue
            for other in key.excludes:
                if other in value:
                    raise ConfigError(
                        join(path, other), value[other], f"to be left out when {where} is given"
                    )
            for t in key.targets:
                codec = key.codec or self.codec(t)
                given[t] = (codec.decode(value[name], where), where)

    def _defaults(self, layout: Mapping[str, Any], given: dict[str, tuple[Any, str]]) -> None:
        for key in _keys(layout):
            if key.default is not None and not any(t in given for t in key.targets):
                decoded = {t: v for t, (v, _) in given.items()}
                for t in key.targets:
                    given[t] = (key.default(decoded), self._paths[t])

    def _has_default(self, target: str) -> bool:
        """Whether a left-out ``target`` has a value: its own default (a dataclass on the way is built)."""
        form, has = self.form, False
        for part in target.split("."):
            hint, has = form.params[part]
            if dataclasses.is_dataclass(hint):
                form = form_of(hint)  # type: ignore[arg-type]
        return has

    def _make(
        self, build: Callable[..., Any], prefix: str, given: dict[str, tuple[Any, str]], path: str
    ) -> Any:
        form = form_of(build)
        kwargs: dict[str, Any] = {}
        for name, (hint, _has) in form.params.items():
            target = prefix + name
            if target in given:
                kwargs[name] = given[target][0]
            elif any(t.startswith(target + ".") for t in given) or (
                not _has and any(t.startswith(target + ".") for t in self._paths)
            ):
                kwargs[name] = self._make(hint, target + ".", given, path)
        if self.base is not None and not prefix:
            start = self.base()
            kwargs = {**{n: getattr(start, n) for n in form.params}, **kwargs}
        try:
            return build(**kwargs)
        except ConfigError as error:
            raise self._renamed(error, prefix, given, path) from None

    def _renamed(
        self, error: ConfigError, prefix: str, given: dict[str, tuple[Any, str]], path: str
    ) -> ConfigError:
        """``error``, raised by a constructor under its own name for a field, named by the file's path."""
        head = error.field.split("[", 1)
        leaf, rest = head[0].rsplit(".", 1)[-1], ("[" + head[1] if len(head) > 1 else "")
        target = prefix + leaf
        where = given[target][1] if target in given else self._paths.get(target)
        if where is None:
            return (
                error
                if error.field.startswith(path)
                else ConfigError(path or error.field, error.value, error.allowed)
            )
        return ConfigError(where + rest, error.value, error.allowed)

    def encode(self, value: Any) -> dict[str, Any]:
        """``value`` as plain data in the file's layout."""
        defaults = self.base() if self.base is not None else None
        return self._encode(self.layout, value, defaults)

    def _encode(self, layout: Mapping[str, Any], value: Any, defaults: Any) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for name, entry in layout.items():
            if isinstance(entry, Mapping):
                out[name] = self._encode(entry, value, defaults)
                continue
            key = self._key(entry)
            if len(key.targets) > 1:
                continue  # a shorthand: its targets are written under their own keys
            target = key.targets[0]
            item = _get(value, target)
            if key.write == "set" and (item is None or (_is_list(item) and len(item) == 0)):
                continue
            if key.write == "changed" and defaults is not None and _same(item, _get(defaults, target)):
                continue
            out[name] = (key.codec or self.codec(target)).encode(item)
        return out


def _same(a: Any, b: Any) -> bool:
    return bool(np.array_equal(a, b)) if _is_list(a) or _is_list(b) else bool(a == b)


def _get(value: Any, target: str) -> Any:
    for part in target.split("."):
        value = getattr(value, part)
    return value


def _root(target: str) -> str:
    return target.split(".", 1)[0]


def _keys(layout: Mapping[str, Any]) -> list[Key]:
    return [key for _path, key in _walk(layout, "")]


def _walk(layout: Mapping[str, Any], at: str) -> list[tuple[str, Key]]:
    out: list[tuple[str, Key]] = []
    for name, entry in layout.items():
        if isinstance(entry, Mapping):
            out += _walk(entry, join(at, name))
        else:
            out.append((join(at, name), entry if isinstance(entry, Key) else Key(entry)))
    return out


class Tagged(Codec):
    """A table whose ``tag`` key (``kind``) chooses the constructor: ``{"kind": "sine", ...}``."""

    def __init__(self, tables: Mapping[str, Table], tag: str = "kind", default: str | None = None) -> None:
        self.tables, self.tag, self.default = dict(tables), tag, default
        self.what = f'a table such as {{"{tag}": "{next(iter(tables))}", ...}}'

    def decode(self, value: Any, path: str) -> Any:
        """The value read from ``value``, the file's entry at ``path``."""
        if not isinstance(value, Mapping):
            raise ConfigError(path, value, self.what)
        name = value.get(self.tag, self.default)
        if not isinstance(name, str) or name not in self.tables:
            raise ConfigError(join(path, self.tag), name, f"one of {sorted(self.tables)}")
        table = self.tables[name]
        rest = {k: x for k, x in value.items() if k != self.tag}
        unknown = sorted(set(rest) - set(table.layout))
        if unknown:
            raise ConfigError(
                join(path, unknown[0]), rest[unknown[0]], f"one of the {name} keys {sorted(table.layout)}"
            )
        return table.decode(rest, path)

    def encode(self, value: Any) -> Any:
        """``value`` as plain data in the file's layout."""
        return value.to_dict()


class Forms(Codec):
    """A table read by the first constructor whose keys it has (``{time, velocity_change}`` or ...)."""

    def __init__(self, *tables: Table, what: str) -> None:
        self.tables, self.what = tables, what

    def decode(self, value: Any, path: str) -> Any:
        """The value read from ``value``, the file's entry at ``path``."""
        if not isinstance(value, Mapping):
            raise ConfigError(path, value, "a table: " + self.what)
        for table in self.tables:
            if set(value) == {k for k in table.layout if k in value} and all(
                k in value for k, (_h, has) in table.form.params.items() if not has
            ):
                return table.decode(value, path)
        raise ConfigError(path, dict(value), self.what)

    def encode(self, value: Any) -> Any:
        """``value`` as plain data in the file's layout."""
        return next(t for t in self.tables if t.build is type(value)).encode(value)


# --------------------------------------------------------------------------------------------


_TABLES: dict[Any, Codec] = {}


def codec_for(hint: Any, codecs: Mapping[Any, Codec] | None = None) -> Codec:
    """The codec of a type hint (``float``, ``tuple[float, float] | None``, a dataclass, ...)."""
    if codecs and hint in codecs:
        return codecs[hint]
    if hint in _TABLES:
        return _TABLES[hint]
    if hint in (float, int, bool, str):
        return _Scalar(hint)
    if isinstance(hint, type) and issubclass(hint, enum.Enum):
        return Choice([m.value for m in hint], hint)
    if dataclasses.is_dataclass(hint):
        _TABLES[hint] = Table(hint)  # type: ignore[arg-type]
        return _TABLES[hint]
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            return _Sequence([codec_for(args[0], codecs)], repeat=True)
        return _Sequence([codec_for(a, codecs) for a in args], repeat=False)
    if origin in (typing.Union, types.UnionType):
        members = [a for a in args if a is not type(None)]
        inner = (
            codec_for(members[0], codecs)
            if len(members) == 1
            else _Either(
                *sorted((codec_for(m, codecs) for m in members), key=lambda c: isinstance(c, _Sequence))
            )
        )
        return _Optional(inner) if len(members) < len(args) else inner
    raise TypeError(f"no file codec for {hint!r}")  # pragma: no cover - a programming error


def register(hint: Any, codec: Codec) -> None:
    """Read values of type ``hint`` with ``codec`` everywhere (a polymorphic type such as Terrain)."""
    _TABLES[hint] = codec
