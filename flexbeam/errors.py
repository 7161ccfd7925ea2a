"""Typed exceptions raised by flexbeam.

Every error carries enough context for a user to act on it: which file, which key,
what value, and what to do.
"""
from __future__ import annotations

from dataclasses import dataclass, field


class FlexbeamError(Exception):
    """Base class of all flexbeam errors."""


class ConfigError(FlexbeamError, ValueError):
    """An aircraft description (file or Python-built model) is invalid.

    Parameters
    ----------
    message : str
        What is wrong, including the offending value.
    source : str, optional
        The file the description came from ("<python>" for a model built in code).
    key : str, optional
        Dotted path of the offending key, e.g. ``members[2].section``.
    hint : str, optional
        What the user should do about it.
    """

    def __init__(self, message: str, *, source: str | None = None, key: str | None = None,
                 hint: str | None = None):
        self.message = message
        self.source = source
        self.key = key
        self.hint = hint
        super().__init__(self._text())

    def _text(self) -> str:
        where = self.source or "<python>"
        if self.key:
            where += f": key '{self.key}'{_index_note(self.key)}"
        text = f"{where}: {self.message}"
        if self.hint:
            text += f" ({self.hint})"
        return text

    def with_source(self, source: str) -> "ConfigError":
        """Return a copy of this error attributed to ``source``."""
        return ConfigError(self.message, source=source, key=self.key, hint=self.hint)


def _ordinal(n: int) -> str:
    return f"{n}{'th' if 10 <= n % 100 <= 20 else {1: 'st', 2: 'nd', 3: 'rd'}.get(n % 10, 'th')}"


def _index_note(key: str) -> str:
    """Say how the array entries of a key are numbered (from 0, unlike nodes, from 1)."""
    import re

    m = re.search(r"([A-Za-z0-9_]+)\[(\d+)\]", key)
    if not m:
        return ""
    return f" (array entries count from 0: {m.group(0)} is the {_ordinal(int(m.group(2)) + 1)} {m.group(1)} entry)"


@dataclass
class ConvergenceError(FlexbeamError, RuntimeError):
    """A nonlinear solve did not converge.

    Attributes
    ----------
    message : str
        What failed and what was tried.
    residual_history : list of float
        Infinity norm of the scaled residual at every Newton iteration, over all attempts.
    load_factor : float
        The fraction of the full load reached when the solver gave up (1.0 = full load).
    """

    message: str
    residual_history: list[float] = field(default_factory=list)
    load_factor: float = 0.0

    def __post_init__(self):
        super().__init__(self.message)

    def __str__(self) -> str:
        return self.message


class FlutterWindowError(ConvergenceError):
    """A flutter sweep could not widen its followed set to every unstable root (exit code 3
    of ``flexbeam flutter``); the message says which ``max_frequency`` to give."""


#: Exit codes of the ``flexbeam`` and ``cosim`` commands (documented in their ``--help``).
EXIT_OK = 0
EXIT_FAILED = 1  #: a run that stopped early (cosim) or a sweep case that failed
EXIT_BAD_INPUT = 2  #: ConfigError and other input errors; also argparse's usage errors
EXIT_NOT_CONVERGED = 3  #: ConvergenceError, a failed time march
EXIT_MISSING_DEPENDENCY = 4  #: an optional package (or the C compiler) is not installed
EXIT_UNSTABLE_AT_START = 5  #: flutter: the wing is already unstable at the lowest speed of the sweep

#: Optional packages -> the extra of flexbeam that installs them.
EXTRAS = {"matplotlib": "plot", "control": "control", "slycot": "control", "fmpy": "fmu",
          "jsbsim": "cosim", "distributed": "distributed", "dask": "distributed"}


class MissingDependency(FlexbeamError, ImportError):
    """An optional dependency that a feature needs is not installed.

    Also an :class:`ImportError`, so code that already catches that keeps working.  The
    commands exit with :data:`EXIT_MISSING_DEPENDENCY` on it.

    Parameters
    ----------
    package : str
        The missing importable package, e.g. ``"control"``.
    purpose : str
        What needed it, e.g. ``"model reduction"``.
    extra : str, optional
        The flexbeam extra that installs it (default: looked up in :data:`EXTRAS`).
    """

    def __init__(self, package: str, purpose: str, extra: str | None = None):
        self.package = package
        self.purpose = purpose
        self.extra = extra or EXTRAS.get(package.split(".")[0], "all")
        self.install = f"pip install 'flexbeam[{self.extra}]'"
        super().__init__(f"{purpose} needs the optional package {package!r}, which is not installed; "
                         f"install it with: {self.install}", name=package)


def require(package: str, purpose: str, extra: str | None = None):
    """Import an optional package or raise :class:`MissingDependency`.

    Parameters
    ----------
    package : str
        Module to import, e.g. ``"control"`` or ``"matplotlib.pyplot"``.
    purpose : str
        What needs it, for the message.
    extra : str, optional
        The extra that installs it (default: from :data:`EXTRAS`).

    Returns
    -------
    module

    Raises
    ------
    MissingDependency
    """
    import importlib

    try:
        return importlib.import_module(package)
    except ImportError as exc:
        missing = (getattr(exc, "name", None) or package).split(".")[0]
        raise MissingDependency(missing if missing in EXTRAS else package, purpose, extra) from exc
