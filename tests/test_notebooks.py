"""Every notebook in notebooks/ runs from top to bottom and shows at least one plot.

Each notebook is copied alone into a temporary directory and executed there with nbclient
(kernel "python3", 600 s per cell), so a notebook cannot lean on files next to it: it finds
the repository through the environment variable ``FLEXBEAM_REPO``, which this runner sets to
the repository root (notebooks/README.md).  A failing cell fails the test with that cell's
source and error.
"""
from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((REPO / "notebooks").glob("*.ipynb"))
CELL_TIMEOUT_S = 600
# notebooks that take over 10 s are long studies, run by the second CI command (-m slow):
# measured on 2 busy cores, hale_nonlinear_flutter 98 s, flying_wing_closed_loop 45 s; on an idle
# machine flying_wing_control_design 11 s
SLOW = {"hale_nonlinear_flutter.ipynb", "flying_wing_closed_loop.ipynb", "flying_wing_control_design.ipynb"}


def _has_png(nb) -> bool:
    return any("image/png" in out.get("data", {})
               for cell in nb.cells if cell.cell_type == "code"
               for out in cell.get("outputs", []))


@pytest.mark.parametrize("path", [pytest.param(p, marks=pytest.mark.slow) if p.name in SLOW else p
                                  for p in NOTEBOOKS], ids=[p.name for p in NOTEBOOKS])
def test_notebook_runs(path: Path, tmp_path: Path, monkeypatch):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    pytest.importorskip("ipykernel")
    from nbclient.exceptions import CellExecutionError

    copy = tmp_path / path.name
    shutil.copy(path, copy)
    # the kernel inherits this process's environment: the repository location, and a
    # non-interactive matplotlib backend (inline still captures the figures as PNG)
    monkeypatch.setenv("FLEXBEAM_REPO", str(REPO))
    monkeypatch.setenv("MPLBACKEND", "module://matplotlib_inline.backend_inline")
    nb = nbformat.read(copy, as_version=4)
    client = nbclient.NotebookClient(nb, kernel_name="python3", timeout=CELL_TIMEOUT_S,
                                     resources={"metadata": {"path": str(tmp_path)}})
    try:
        client.execute()  # cwd: resources' metadata path, the tmp dir
    except CellExecutionError as exc:
        pytest.fail(f"{path.name}: a cell failed:\n{exc}", pytrace=False)
    assert _has_png(nb), f"{path.name}: no cell shows a plot (no image/png output)"


def test_notebooks_exist():
    """The glob found the notebooks (an empty parametrisation would pass silently)."""
    assert NOTEBOOKS, f"no notebooks found in {REPO / 'notebooks'}"
