"""Shared builders for the tests: small models built in Python (no files needed), and the native FMUs
the FMU and co-simulation tests share (built once per session)."""
from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest

from flexbeam.model.aircraft import Aircraft, Boundary, Member, NodeRef, Polyline, Section

# Patil-Hodges-Cesnik HALE wing section (J. Aircraft 38(1), 2001; docs/references.md [PHC01])
HALE = dict(GJ=1e4, EI2=2e4, EI3=4e6, mass_per_length=0.75, i22=0.0375, i33=0.0625, i11=0.1)


def hale_section(**over) -> Section:
    """The HALE-wing section, with any property overridden."""
    return Section.from_properties("hale", **{**HALE, **over})


def straight_beam(n: int, length: float = 16.0, *, kind: str = "clamped", node: int = 1,
                  direction=(0.0, -1.0, 0.0), normal=(0.0, 0.0, 1.0), section: Section | None = None,
                  **fields) -> Aircraft:
    """A single straight member from the origin along ``direction``, n elements."""
    d = np.asarray(direction, float)
    d = d / np.linalg.norm(d)
    m = Member("beam", Polyline(np.array([np.zeros(3), length * d]), (n,), np.zeros(2)),
               (section or hale_section(),), normal=np.asarray(normal, float))
    return Aircraft("beam", (m,), Boundary(kind, NodeRef("beam", node)), **fields)


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@pytest.fixture(scope="session")
def session_fmu(tmp_path_factory):
    """One flying-wing FMU per test session (FMPy in one process does not reload a second,
    different FMU file with the same model identifier: "Cannot find shared library")."""
    pytest.importorskip("jsbsim")
    pytest.importorskip("fmpy")
    from pathlib import Path

    from flexbeam.fmu import build_fmu

    flying_wing = Path(__file__).resolve().parent.parent / "examples" / "flying_wing.toml"
    return build_fmu(flying_wing, tmp_path_factory.mktemp("fmu") / "flying_wing.fmu")


# ----------------------------------------------------------------------------- FMUs
# The native FMUs the FMU tests share: the flying wing and the conventional aircraft, FMI 2.0 and
# 3.0, built once per session into a folder whose path has spaces (a resource path with a space
# must work), extracted next to it.  (Here rather than in tests/fmu/conftest.py: a second
# conftest module would shadow this one for the tests that import its builders.)
_EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


class Built:
    """Lazily built FMUs: ``fmu(name, version)`` and ``unzipped(name, version)``."""

    def __init__(self, root: Path):
        self.root = root
        self._fmus, self._dirs = {}, {}

    def fmu(self, name: str, version: int) -> Path:
        key = (name, version)
        if key not in self._fmus:
            from flexbeam.fmu import build_fmu

            src = _EXAMPLES / f"{name}.toml"
            self._fmus[key] = build_fmu(src, self.root / f"{name} v{version}.fmu", fmi_version=version)
        return self._fmus[key]

    def unzipped(self, name: str, version: int) -> Path:
        key = (name, version)
        if key not in self._dirs:
            d = self.root / f"{name} v{version} unzipped"
            with zipfile.ZipFile(self.fmu(name, version)) as z:
                z.extractall(d)
            self._dirs[key] = d
        return self._dirs[key]


@pytest.fixture(scope="session")
def built(tmp_path_factory):
    pytest.importorskip("fmpy")
    root = tmp_path_factory.mktemp("fmus") / "a folder with spaces"
    root.mkdir()
    return Built(root)


# The co-simulation tests' FMU: the flying wing's, as cosim.master.fmu_for builds it (one per
# aircraft, at the file's condition); the master sets the scenarios' condition (20 m/s at 20 km,
# the density of JSBSim's standard atmosphere there) as its trim_* parameters: the FMU trims
# there at initialisation.
@pytest.fixture(scope="session")
def cosim_fmu(tmp_path_factory):
    pytest.importorskip("jsbsim")
    pytest.importorskip("fmpy")
    from cosim.master import fmu_for

    return fmu_for(_EXAMPLES / "flying_wing.toml", cache_dir=tmp_path_factory.mktemp("cosim_fmu"))
