"""Input and output: strict TOML reading (:mod:`~flexbeam.io.tomlcheck`), CSV columns
(:mod:`~flexbeam.io.csvio`), progress bars (:mod:`~flexbeam.io.progress`) and plots
(:mod:`~flexbeam.io.plot`, needs matplotlib, so not imported here).

The names below are the public surface of these modules for tools built on flexbeam (the
``cosim`` master reads its scenario files, records and reports progress through them).
"""
from .csvio import grid_times, read_columns, write_columns, write_rows
from .progress import Progress
from .tomlcheck import REQUIRED, Table, read_toml, show, suggest

__all__ = ["Progress", "REQUIRED", "Table", "grid_times", "read_columns", "read_toml", "show", "suggest",
           "write_columns", "write_rows"]
