"""Typed access to the options of a parameter kind, and the checks of swept values.

Errors name the sweep-file key at fault: ``sweep.options.KEY`` for an option,
``sweep.values`` for a value.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import ConfigError
from ..model.aircraft import Aircraft, Member

OPTIONS_KEY = "sweep.options"
VALUES_KEY = "sweep.values"


# --------------------------------------------------------------------------- option helpers

class _Options:
    """Typed access to a parameter kind's options; errors name ``sweep.options.KEY``."""

    def __init__(self, options: dict | None, source: str | None):
        self.data = dict(options or {})
        self.source = source

    def error(self, name: str, message: str, hint: str | None = None) -> ConfigError:
        return ConfigError(message, source=self.source, key=f"{OPTIONS_KEY}.{name}", hint=hint)

    def get(self, name: str, default: Any = None) -> Any:
        return self.data.get(name, default)

    def string(self, name: str, default: str) -> str:
        v = self.data.get(name, default)
        if not isinstance(v, str):
            raise self.error(name, f"expected a string, got {v!r}", 'write the name in quotes, e.g. "wing"')
        return v

    def strings(self, name: str, default: list[str] | None) -> list[str] | None:
        v = self.data.get(name, default)
        if v is None:
            return None
        if not (isinstance(v, list) and v and all(isinstance(x, str) for x in v)):
            raise self.error(name, f"expected a non-empty array of strings, got {v!r}",
                             'write e.g. ["wing", "fuselage"]')
        return list(v)

    def integer(self, name: str, default: int | None) -> int | None:
        v = self.data.get(name, default)
        if v is None:
            return None
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.error(name, f"expected an integer, got {v!r}", "write a whole number, e.g. 12")
        return v

    def integers(self, name: str, default: list[int], length: int) -> list[int]:
        v = self.data.get(name, default)
        if not (isinstance(v, list) and len(v) == length
                and all(isinstance(x, int) and not isinstance(x, bool) for x in v)):
            raise self.error(name, f"expected an array of {length} integers, got {v!r}")
        return list(v)

    def vector(self, name: str, default: list[float]) -> np.ndarray:
        v = self.data.get(name, default)
        try:
            arr = np.array(v, dtype=float)
        except (TypeError, ValueError):
            arr = np.zeros(0)
        if arr.shape != (3,) or not np.all(np.isfinite(arr)) or np.linalg.norm(arr) == 0.0:
            raise self.error(name, f"expected a non-zero vector of 3 numbers, got {v!r}",
                             "write e.g. [1.0, 0.0, 0.0]")
        return arr


def _member_or_error(ac: Aircraft, name: str, opts: _Options, key: str = "member") -> Member:
    for m in ac.members:
        if m.name == name:
            return m
    raise opts.error(key, f"unknown member {name!r}; members are {[m.name for m in ac.members]}")


def _positive(value: float, what: str, source: str | None) -> float:
    value = float(value)
    if not (np.isfinite(value) and value > 0.0):
        raise ConfigError(f"{what} must be a positive number, got {value!r}", source=source, key=VALUES_KEY)
    return value
