"""The one CSV format of the project's tables: time histories, co-simulation recordings, sweeps.

A header row of column names (units in the names, :mod:`flexbeam.system.signals`), then one row per
record.  Numbers are written with ``repr`` (the shortest text that reads back to the same
float), a missing value (None, NaN) as an empty cell, integers and text as they are.
"""
from __future__ import annotations

import csv
import math
import os
from decimal import Decimal
from pathlib import Path
from typing import Iterable

import numpy as np


def cell(value) -> str:
    """The CSV text of one value.

    Parameters
    ----------
    value : float, int, bool, str or None

    Returns
    -------
    str
        ``repr`` of a float (round-trips), ``""`` for None and NaN, ``"1"``/``"0"`` for a bool,
        ``str`` otherwise.
    """
    if value is None:
        return ""
    if isinstance(value, (bool, np.bool_)):
        return "1" if value else "0"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return "" if math.isnan(v) else repr(v)
    return str(value)


def grid_times(steps, dt: float) -> np.ndarray:
    """The times ``k dt`` of step counts ``k``, as exact decimals: rounded to the decimals of ``dt``.

    A time accumulated step by step (``t += dt``) drifts by round-off (``9.999999999999831`` after
    1000 steps of 0.01 s) and even ``k * dt`` is not the decimal number (``3 * 0.1`` is
    ``0.30000000000000004``); rounding ``k * dt`` to the decimal places of ``dt`` gives the double
    nearest the decimal time, which :func:`cell` writes as that decimal (``0.3``, ``10.0``).

    Parameters
    ----------
    steps : array_like of int
        Step counts k.
    dt : float
        Step, s.  With more than 12 decimal places (e.g. 1/3) the times are ``k * dt`` unrounded.

    Returns
    -------
    ndarray
        s.
    """
    k = np.asarray(steps, dtype=float)
    places = -Decimal(repr(float(dt))).normalize().as_tuple().exponent
    t = k * float(dt)
    if not 0 <= places <= 12:  # (a whole dt: k dt is exact; a dt of many places: no decimal to round to)
        return t
    return np.array([round(float(v), places) for v in t.ravel()]).reshape(t.shape)


def write_rows(path: str | os.PathLike, header: list[str], rows: Iterable[Iterable]) -> Path:
    """Write a table row by row (the parent directory is created).

    Parameters
    ----------
    path : path-like
    header : list of str
        Column names.
    rows : iterable of iterables
        One record per row, as many cells as ``header``.

    Returns
    -------
    Path
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        for row in rows:
            w.writerow([cell(v) for v in row])
    return path


def write_columns(path: str | os.PathLike, columns: dict) -> Path:
    """Write named columns of equal length, one row per index.

    Parameters
    ----------
    path : path-like
    columns : dict of str -> array_like
        In column order (e.g. ``time_s`` first).

    Returns
    -------
    Path
    """
    cols = [np.asarray(v) for v in columns.values()]
    n = len(cols[0]) if cols else 0
    bad = [k for k, c in zip(columns, cols) if len(c) != n]
    if bad:
        raise ValueError(f"columns {bad} do not have the {n} rows of the first column {next(iter(columns))!r}")
    return write_rows(path, list(columns), (tuple(c[i] for c in cols) for i in range(n)))


def read_columns(path: str | os.PathLike) -> dict:
    """Read a numeric table written by :func:`write_columns` (or any CSV with a header row).

    Parameters
    ----------
    path : path-like

    Returns
    -------
    dict of str -> ndarray
        Each column as floats (an empty cell as NaN).

    Raises
    ------
    ValueError
        If the file has no header row, or a cell is not a number (the message names the row
        and column).
    """
    with open(path, newline="", encoding="utf-8") as fh:
        reader = csv.reader(fh)
        header = next(reader, None)
        if not header:
            raise ValueError(f"{path}: empty file; expected a header row of column names")
        header = [h.strip() for h in header]
        data: list[list[float]] = [[] for _ in header]
        for r, row in enumerate(reader, start=2):
            if not row:
                continue
            if len(row) != len(header):
                raise ValueError(f"{path}, row {r}: {len(row)} cells for {len(header)} columns")
            for j, v in enumerate(row):
                try:
                    data[j].append(float(v) if v.strip() else math.nan)
                except ValueError:
                    raise ValueError(f"{path}, row {r}, column {header[j]!r}: {v!r} is not a number") from None
    return {h: np.array(c) for h, c in zip(header, data)}
