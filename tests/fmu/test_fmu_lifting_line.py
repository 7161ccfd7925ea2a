"""The native FMU carries the lifting line (issue item 3): an FMU built from
``examples/flying_wing_lifting_line.toml`` (the key ``induced_flow = "lifting-line"``, no other
switch) flying through a 2 m/s downdraft equals ``flexbeam.simulate`` on the native engine.

The engine's equality with the Python model is tests/engine/test_engine_lifting_line.py; this checks that
the FMU's model data carry the lifting line (its unknowns join the FMU state) and that its
outputs follow it: tolerance 1e-9 of each output's peak, as the FMU's other outputs against
simulate (tests/fmu/test_fmu.py).  Slow: it builds its own FMU.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("fmpy")

import flexbeam  # noqa: E402
from flexbeam.fmu import build_fmu  # noqa: E402
from flexbeam.engine.system import System  # noqa: E402
from test_fmu_dynamic_stall import fmu_march_equals  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
AIRCRAFT = ROOT / "examples" / "flying_wing_lifting_line.toml"
H, T_END = 0.05, 1.5
OUTPUTS = ("alpha_rad", "pitch_rad", "altitude_m", "tip_dz_wing_m", "root_M1_wing_Nm")


def downdraft(t):
    return 2.0 if 0.2 + 1e-9 < t <= 0.7 + 1e-9 else 0.0


@pytest.mark.slow
def test_lifting_line_fmu_equals_simulate(tmp_path):
    system = System(flexbeam.load_aircraft(AIRCRAFT), inertial_axes=True)
    assert system.layout.n_ll == 22
    tr = flexbeam.trim(system)
    ref = flexbeam.simulate(system, tr, t_end=T_END, dt=0.01, inputs={"wind_down_m_s": downdraft}, engine="native")
    gam = np.array([system.layout.lifting_line(x)[0] for x in ref.states])
    assert np.ptp(gam[:, 11]) > 0.05 * np.abs(gam[0, 11])  # the circulations move with the gust
    fmu_march_equals(build_fmu(AIRCRAFT, tmp_path / "fw_ll.fmu"), "ll", ref, downdraft, OUTPUTS, H, T_END)
