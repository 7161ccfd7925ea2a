"""Strict reading of TOML files: one set of checks for every file flexbeam reads.

Aircraft files (:mod:`flexbeam.model.config`, :mod:`flexbeam.aero.reader`), sweeps
(:mod:`flexbeam.sweep.spec`), co-simulation scenarios (:mod:`cosim.scenario`) and campaigns
all read their files with this module, so that every file gets the same errors:
:class:`~flexbeam.errors.ConfigError` naming the file (``source``), the dotted key at fault
(``key``, e.g. ``members[1].points_m``; array entries count from 0, nodes from 1) and what to
do (``hint``); an unknown key names the allowed ones and suggests the closest.

Usage::

    from flexbeam.io.tomlcheck import Table, read_toml, suggest

    data = read_toml(path)                      # ConfigError if unreadable or not TOML
    top = Table(data, "", str(path), ("run",))  # only these top-level keys are allowed
    run = top.table("run", ("name", "cases", "speed_m_s"))
    name = run.string("name")                   # required
    speed = run.number("speed_m_s", 20.0)       # optional, with a default
    cases = run.tables("cases", ("value",))     # [[run.cases]], keys run.cases[0] ...
    if speed <= 0:
        raise run.error(f"speed_m_s must be positive, got {speed}", "speed_m_s")

:class:`Table` reads ``string``, ``boolean``, ``integer``, ``number`` (finite float),
``array`` (nested lists of a given shape, as a read-only float array), ``table`` (a
sub-table with its allowed keys), ``tables`` (an array of tables) and ``raw`` values;
``allowed=None`` accepts any key (tables of user-chosen names, e.g. ``[sections.NAME]``).
"""
from __future__ import annotations

import datetime
import difflib
import os
import re
import reprlib
import tomllib
from typing import Any, Callable

import numpy as np

from ..errors import ConfigError

__all__ = ["Table", "read_toml", "suggest", "closest", "show", "is_number", "frozen", "REQUIRED",
           "to_str", "to_bool", "to_int", "to_float", "to_array"]

_REQUIRED = object()  # marks a key without a default
_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")

_repr = reprlib.Repr()
_repr.maxlist = _repr.maxdict = 8
_repr.maxstring = _repr.maxother = 60


# --------------------------------------------------------------------------- helpers

def _toml_type(value: Any) -> str:
    """The TOML name of a parsed value's type."""
    if isinstance(value, bool):
        return "boolean"
    if isinstance(value, (datetime.date, datetime.time)):
        return "date/time"
    return {int: "integer", float: "float", str: "string", list: "array",
            dict: "table"}.get(type(value), type(value).__name__)


def _show(value: Any) -> str:
    """A short description of a value for error messages: its repr and TOML type."""
    return f"{_repr.repr(value)} ({_toml_type(value)})"


def _join(prefix: str, name: str) -> str:
    """Dotted key ``prefix.name``, quoting ``name`` when it is not a bare TOML key."""
    if not _BARE_KEY.fullmatch(name):
        name = '"' + name.replace("\\", "\\\\").replace('"', '\\"') + '"'
    return f"{prefix}.{name}" if prefix else name


def _closest(name: str, choices) -> str | None:
    """The entry of ``choices`` closest to ``name`` (difflib), or None when none is close."""
    match = difflib.get_close_matches(name, list(choices), n=1)
    return match[0] if match else None


def _suggest(name: str, choices, otherwise: str) -> str:
    """A hint: "did you mean 'X'?" for the closest of ``choices``, else ``otherwise``."""
    close = _closest(name, choices)
    return f"did you mean {close!r}?" if close else otherwise


def _is_number(value: Any) -> bool:
    """True for a TOML integer or float (not a boolean)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _has_shape(value: Any, shape: tuple) -> bool:
    """True if ``value`` is nested lists of numbers of ``shape`` (None: any length)."""
    if not shape:
        return _is_number(value)
    return (isinstance(value, list) and (shape[0] is None or len(value) == shape[0])
            and all(_has_shape(v, shape[1:]) for v in value))


def _describe_shape(shape: tuple) -> str:
    """'a number', 'an array of 3 numbers', 'an array of 6 arrays of 6 numbers', ..."""
    if not shape:
        return "a number"
    inner = "numbers" if len(shape) == 1 else _describe_shape(shape[1:]).replace("an array", "arrays", 1)
    count = "" if shape[0] is None else f"{shape[0]} "
    return f"an array of {count}{inner}"


def _frozen(arr: np.ndarray) -> np.ndarray:
    """A read-only float copy of ``arr``."""
    arr = np.array(arr, dtype=float)
    arr.setflags(write=False)
    return arr


# Converters of raw TOML values: (value, key, source, ...) -> checked Python value.

def _to_str(value: Any, key: str, source: str) -> str:
    """``value`` if it is a string, else a ConfigError about ``key`` of ``source``."""
    if not isinstance(value, str):
        raise ConfigError(f"expected a string, got {_show(value)}", source=source, key=key,
                          hint='write the text in quotes, e.g. "wing"')
    return value


def _to_bool(value: Any, key: str, source: str) -> bool:
    """``value`` if it is a boolean, else a ConfigError about ``key`` of ``source``."""
    if not isinstance(value, bool):
        raise ConfigError(f"expected a boolean, got {_show(value)}", source=source, key=key,
                          hint="write true or false (no quotes)")
    return value


def _to_int(value: Any, key: str, source: str) -> int:
    """``value`` if it is an integer (not a boolean), else a ConfigError about ``key``."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise ConfigError(f"expected an integer, got {_show(value)}", source=source, key=key,
                          hint="write a whole number without a decimal point, e.g. 12")
    return value


def _to_float(value: Any, key: str, source: str) -> float:
    """``value`` as a float if it is a finite number, else a ConfigError about ``key``."""
    if not _is_number(value):
        raise ConfigError(f"expected a number, got {_show(value)}", source=source, key=key,
                          hint="write a number without quotes, e.g. 1.5e4")
    if not np.isfinite(value):
        raise ConfigError(f"expected a finite number, got {value!r}", source=source, key=key,
                          hint="inf and nan are not allowed")
    return float(value)


def _to_array(value: Any, key: str, source: str, shape: tuple, what: str | None = None) -> np.ndarray:
    """Nested lists of finite numbers of ``shape`` (None: any length) as a read-only array,
    else a ConfigError about ``key`` saying what was expected (``what``)."""
    what = what or _describe_shape(shape)
    if not _has_shape(value, shape):
        raise ConfigError(f"expected {what}, got {_show(value)}", source=source, key=key,
                          hint=f"give {what}")
    arr = _frozen(np.array(value, dtype=float))
    if not np.all(np.isfinite(arr)):
        raise ConfigError(f"values must be finite, got {_show(value)}", source=source, key=key,
                          hint="inf and nan are not allowed")
    return arr


class Table:
    """A TOML table being read.

    Checks on construction that the table has only ``allowed`` keys (``None``: any), knows
    its own dotted ``key`` and reads typed values, raising ConfigError with the full key.

    Parameters
    ----------
    data : dict
        The parsed table (a ConfigError if it is not a table).
    key : str
        Its dotted key in the file ("" for the top level), e.g. ``"sweep"`` or ``"members[2]"``.
    source : str
        The file, for the errors.
    allowed : tuple of str or None
        The keys it may have; an unknown one is an error that lists them and suggests the
        closest.  None: any key (tables of user-chosen names).
    """

    def __init__(self, data: Any, key: str, source: str, allowed: tuple[str, ...] | None):
        self.key = key
        self.source = source
        if not isinstance(data, dict):
            raise ConfigError(f"expected a table, got {_show(data)}", source=source, key=key or None,
                              hint="write it as a [table] or an inline table { ... }")
        self.data = data
        if allowed is not None:
            for name in data:
                if name not in allowed:
                    raise self.error(f"unknown key {name!r}; allowed keys are {', '.join(allowed)}",
                                     name, hint=_suggest(name, allowed,
                                                         "remove it or check its spelling"))

    def __contains__(self, name: str) -> bool:
        return name in self.data

    def sub(self, name: str) -> str:
        """Dotted key of entry ``name`` of this table."""
        return _join(self.key, name)

    def error(self, message: str, name: str | None = None, hint: str | None = None) -> ConfigError:
        """A ConfigError about this table, or about its key ``name``."""
        key = self.sub(name) if name is not None else self.key
        return ConfigError(message, source=self.source, key=key or None, hint=hint)

    def raw(self, name: str, default: Any = _REQUIRED) -> Any:
        """The unconverted value of ``name``; a missing key is an error unless it has a default."""
        if name in self.data:
            return self.data[name]
        if default is _REQUIRED:
            where = f"[{self.key}]" if self.key else "the top level of the file"
            raise self.error(f"missing required key {name!r}", name, hint=f"add {name} to {where}")
        return default

    def _read(self, name: str, convert: Callable, default: Any, *args) -> Any:
        if name not in self.data and default is not _REQUIRED:
            return default
        return convert(self.raw(name), self.sub(name), self.source, *args)

    def string(self, name: str, default: Any = _REQUIRED) -> str:
        """The string ``name``; required unless a ``default`` is given."""
        return self._read(name, _to_str, default)

    def boolean(self, name: str, default: Any = _REQUIRED) -> bool:
        """The boolean ``name``; required unless a ``default`` is given."""
        return self._read(name, _to_bool, default)

    def integer(self, name: str, default: Any = _REQUIRED) -> int:
        """The integer ``name``; required unless a ``default`` is given."""
        return self._read(name, _to_int, default)

    def number(self, name: str, default: Any = _REQUIRED) -> float:
        """The finite number ``name`` as a float; required unless a ``default`` is given."""
        return self._read(name, _to_float, default)

    def array(self, name: str, shape: tuple, default: Any = _REQUIRED,
              what: str | None = None) -> np.ndarray:
        """The array ``name`` of ``shape`` (None: any length) as a read-only float array;
        ``what`` describes it in the error (default: from the shape)."""
        return self._read(name, _to_array, default, shape, what)

    def table(self, name: str, allowed: tuple[str, ...] | None) -> "Table":
        """The required sub-table ``name``."""
        return Table(self.raw(name), self.sub(name), self.source, allowed)

    def tables(self, name: str, allowed: tuple[str, ...], required: bool = False) -> list["Table"]:
        """The array of tables ``[[name]]``: empty if absent, unless ``required`` (then >= 1)."""
        raw = self.raw(name, _REQUIRED if required else [])
        if not isinstance(raw, list) or not all(isinstance(x, dict) for x in raw):
            raise self.error(f"expected an array of tables, got {_show(raw)}", name,
                             hint=f"write each entry as a [[{name}]] table")
        if required and not raw:
            raise self.error(f"at least one entry is required in {name}", name,
                             hint=f"add a [[{name}]] table")
        return [Table(x, f"{self.sub(name)}[{i}]", self.source, allowed) for i, x in enumerate(raw)]


# Public names (the underscored ones are kept for the readers written before this module).
_Table = Table  # the name the readers written before this module use
REQUIRED = _REQUIRED
suggest, closest, show, is_number, frozen = _suggest, _closest, _show, _is_number, _frozen
to_str, to_bool, to_int, to_float, to_array = _to_str, _to_bool, _to_int, _to_float, _to_array


def read_toml(path: str | os.PathLike) -> dict:
    """Read a UTF-8 TOML file.

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    dict
        The parsed document (check it with :class:`Table`).

    Raises
    ------
    ConfigError
        If the file is missing or unreadable, not UTF-8, or not valid TOML (with the line
        and column), with ``source = str(path)``.
    """
    source = str(path)
    try:
        with open(path, "rb") as f:
            raw = f.read()
    except FileNotFoundError:
        raise ConfigError("file not found", source=source,
                          hint="check the path and the working directory") from None
    except OSError as exc:
        raise ConfigError(f"cannot read the file: {exc.strerror or exc}", source=source,
                          hint="check that the path is a readable file") from None
    try:
        return tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise ConfigError(f"the file is not UTF-8 text ({exc})", source=source,
                          hint="save it as UTF-8") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"invalid TOML: {exc}", source=source,
                          hint="fix the TOML syntax at the line and column given") from None
