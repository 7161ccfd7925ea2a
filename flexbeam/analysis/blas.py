"""How many BLAS threads the analyses' dense linear algebra runs on.

The analyses decompose matrices of a few hundred rows (linearize's split, flutter's spectra,
stability's Arnoldi basis) between calls of the compiled engine and of Python.  At that size a
second BLAS thread does not pay: on the project's 2-core machine OpenBLAS's default (a thread per
core) made ``linearize`` 2.2 x, ``flutter`` 1.8 x and ``stability`` up to 1.7 x slower than one
thread, because its idle threads keep spinning on the cores that the work between the BLAS calls
needs (docs/performance.md).  The public analyses therefore run with one BLAS thread and put the
process's setting back when they return; one thread also makes their results the same bits
whatever the machine's core count.

``FLEXBEAM_BLAS_THREADS`` changes that: a positive integer is the number of threads the analyses
use, ``0`` leaves BLAS as the process has it (``OPENBLAS_NUM_THREADS``, threadpoolctl, or the
library's own default).  The limit is process-wide while an analysis runs: analyses run at the
same time in several threads of one process share it.
"""
from __future__ import annotations

import functools
import os

from ..errors import ConfigError

ENV = "FLEXBEAM_BLAS_THREADS"
_CONTROLLER = None


def blas_threads() -> int | None:
    """The BLAS thread count the analyses run with, from ``FLEXBEAM_BLAS_THREADS``.

    Returns
    -------
    int or None
        1 when the variable is unset or empty, its value when a positive integer, None for
        ``0`` (leave BLAS alone).

    Raises
    ------
    ConfigError
        The variable is set to something other than a non-negative integer.
    """
    text = os.environ.get(ENV, "").strip()
    if not text:
        return 1
    try:
        n = int(text)
    except ValueError:
        n = -1
    if n < 0:
        raise ConfigError(f"environment variable {ENV}={text!r} is not a thread count: set it to a "
                          "positive integer (the BLAS threads of the analyses) or to 0 (leave BLAS "
                          "as the process has it), or unset it for one thread")
    return n or None


def _controller():
    """threadpoolctl's view of the BLAS libraries loaded now (numpy's and scipy's, imported with
    flexbeam), made once: making it reads every loaded library (about a millisecond)."""
    global _CONTROLLER
    if _CONTROLLER is None:
        from threadpoolctl import ThreadpoolController

        _CONTROLLER = ThreadpoolController()
    return _CONTROLLER


def limited_blas(func):
    """Decorator: ``func`` runs with :func:`blas_threads` BLAS threads, the process's own setting
    put back when it returns or raises.

    Parameters
    ----------
    func : callable
        A public analysis.

    Returns
    -------
    callable
        ``func`` wrapped (its name, docstring and signature kept).
    """
    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        n = blas_threads()
        if n is None:
            return func(*args, **kwargs)
        with _controller().limit(limits=n, user_api="blas"):
            return func(*args, **kwargs)

    return wrapper


def one_blas_thread_for_process() -> None:
    """One BLAS thread for the rest of this process: the initializer of sweep and campaign worker
    processes, so that workers on every core do not oversubscribe them (and compute the same
    bits)."""
    _controller().limit(limits=1, user_api="blas")
