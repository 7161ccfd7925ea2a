"""One progress bar for the long runs (simulation, sweep, co-simulation).

A bar on stderr only when stderr is a terminal: a redirected log gets nothing (no carriage
returns piling up into one long line).  Drawn by tqdm (a core dependency), imported only when a
bar is shown.
"""
from __future__ import annotations

import sys


def _is_terminal(stream) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):  # no isatty, or a closed stream
        return False


class Progress:
    """A progress bar of ``total`` units, shown only when asked for and on a terminal.

    Use as a context manager (the bar is closed on exit) or call :meth:`close`.

    Parameters
    ----------
    total : float
        What a finished run counts (steps, cases, simulated seconds).
    label : str
        Text before the bar.
    unit : str
        Unit of the count (e.g. ``"s"`` of simulated time, ``"case"``).
    enabled : bool
        Whether a bar is wanted at all; even then it is shown only when ``stream`` is a terminal.
    stream : file-like, optional
        Default ``sys.stderr``.
    """

    def __init__(self, total: float, label: str = "", unit: str = "it", enabled: bool = True, stream=None):
        stream = sys.stderr if stream is None else stream
        self.shown = bool(enabled) and _is_terminal(stream)
        self.total = total
        self.done = 0.0
        self._bar = None
        if self.shown:
            from tqdm import tqdm

            self._bar = tqdm(total=total, desc=label or None, unit=unit, file=stream, leave=True,
                             dynamic_ncols=True, mininterval=0.2,
                             bar_format="{desc} {percentage:3.0f}%|{bar}| {n:.4g}/{total:.4g} {unit} "
                                        "[{elapsed}<{remaining}] {postfix}")

    def advance(self, n: float = 1, text: str = "") -> None:
        """Count ``n`` more units done, with an optional status text after the bar.

        Parameters
        ----------
        n : float
        text : str
        """
        self.done += n
        if self._bar is not None:
            if text:
                self._bar.set_postfix_str(text, refresh=False)
            self._bar.update(n)

    def to(self, done: float, text: str = "") -> None:
        """Set the count done to ``done`` (e.g. the simulated time reached).

        Parameters
        ----------
        done : float
        text : str
        """
        self.advance(done - self.done, text)

    def write(self, message: str) -> None:
        """Print a message on the bar's stream without breaking the bar (nothing when hidden).

        Parameters
        ----------
        message : str
        """
        if self._bar is not None:
            self._bar.write(message, file=self._bar.fp)

    def close(self) -> None:
        """Finish the bar (idempotent)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
