"""Validity monitoring in the native FMUs (FMI 2.0 and 3.0): the ``max_alpha_<surface>_rad``
outputs are declared from flexbeam.system.signals and equal flexbeam.simulate's (the Python
AlphaMonitor over the native engine's saved states), and the FMU logs one warning (category
logStatusWarning) the first time a strip leaves its range.

Case: the flying wing (no airfoil table: the attached range |alpha| <= alpha_stall_rad = 15 deg)
hit by a 1 s updraft of 8 m/s from 0.2 s (wind_down_m_s = -8) in communication steps of 0.05 s
(five internal steps of 0.01 s): its strips pass 15 deg.  Tolerance 1e-9 rad, as the FMU's
other outputs against simulate (tests/fmu/test_fmu.py).
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")

from fmpy import read_model_description  # noqa: E402

import flexbeam  # noqa: E402
from flexbeam.timedomain.validity import ValidityWarning  # noqa: E402
from flexbeam.fmu.fmu_slave import FMUSlave  # noqa: E402
from flexbeam.engine.system import System  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from fmi3_slave import FMU3Instance  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
FLYING_WING = ROOT / "examples" / "flying_wing.toml"
H, T_END = 0.05, 1.5


def updraft(t):
    return -8.0 if 0.2 + 1e-9 < t <= 1.2 + 1e-9 else 0.0


@pytest.fixture(scope="module")
def reference():
    system = System(flexbeam.load_aircraft(FLYING_WING), inertial_axes=True)
    tr = flexbeam.trim(system)
    with pytest.warns(ValidityWarning, match="surface 'wing'"):  # simulate warns too, once
        return flexbeam.simulate(system, tr, t_end=T_END, dt=0.01, inputs={"wind_down_m_s": updraft},
                                 engine="native")


@pytest.mark.parametrize("version", [2, 3])
def test_max_alpha_outputs_and_one_warning(built, version, reference):
    d = built.unzipped("flying_wing", version)
    md = read_model_description(str(d))
    var = {v.name: v for v in md.modelVariables}
    assert var["max_alpha_wing_rad"].causality == "output" and var["max_alpha_wing_rad"].unit == "rad"
    s = FMUSlave(d, "v") if version == 2 else FMU3Instance(d, "v")
    got = []
    try:
        s.initialize({})
        got.append(s.get(["max_alpha_wing_rad"])[0])
        n_warn_start = len(s.log)
        for i in range(int(round(T_END / H))):
            s.set(wind_down_m_s=updraft((i + 0.5) * H))  # held over the step, as simulate's inputs at its internal steps
            s.step(H)
            got.append(s.get(["max_alpha_wing_rad"])[0])
        log = list(zip(s.log, s.log_categories))[n_warn_start:]
    finally:
        s.close()
    ref = np.asarray(reference.outputs["max_alpha_wing_rad"])[::int(round(H / 0.01))]
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9)
    v = reference.validity.surfaces["wing"]
    assert v.first_outside_s is not None  # the case leaves the attached range
    warnings = [(m, c) for (st, m), c in log if "angle of attack outside" in m]
    assert len(warnings) == 1, log
    msg, cat = warnings[0]
    assert cat == "logStatusWarning"
    assert "surface 'wing'" in msg and "alpha_stall_rad" in msg
    # first seen at the first communication point at or after the run's first saved time outside
    t_first = float(msg.split("from t = ")[1].split(" s")[0])
    assert v.first_outside_s <= t_first + 1e-9 < v.first_outside_s + H + 1e-9
