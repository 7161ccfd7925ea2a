"""The native FMU carries the Beddoes-Leishman dynamic-stall model (issue 16 item 5): an FMU of
``examples/flying_wing_dynamic_stall.toml`` (NACA 0015 tables, dynamic stall on the wing) hit
by an 8 m/s updraft that stalls its strips equals ``flexbeam.simulate`` on the native engine.

The engine's equality with the Python model through stall is tests/engine/test_stall.py; this
checks that the FMU's model data carry the stall arrays and states (the stall states join the
FMU state) and that its outputs follow them.  Tolerance 1e-9 of each output's peak, as the
FMU's other outputs against simulate (tests/fmu/test_fmu.py).  Slow: it builds its own FMU.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("fmpy")

import flexbeam  # noqa: E402
from flexbeam.fmu import build_fmu  # noqa: E402
from flexbeam.fmu.fmu_slave import FMUSlave  # noqa: E402
from flexbeam.system.system import System  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
AIRCRAFT = ROOT / "examples" / "flying_wing_dynamic_stall.toml"
H, T_END = 0.05, 1.5
OUTPUTS = ("alpha_rad", "pitch_rad", "altitude_m", "tip_dz_wing_m", "root_M1_wing_Nm", "max_alpha_wing_rad")


def updraft(t):
    return -8.0 if 0.2 + 1e-9 < t <= 1.2 + 1e-9 else 0.0


@pytest.mark.slow
def test_dynamic_stall_fmu_equals_simulate_through_stall(tmp_path):
    system = System(flexbeam.load_aircraft(AIRCRAFT), inertial_axes=True)
    assert system.layout.n_stall_strips > 0
    tr = flexbeam.trim(system)
    ref = flexbeam.simulate(system, tr, t_end=T_END, dt=0.01, inputs={"wind_down_m_s": updraft}, engine="native")
    assert ref.validity.ok  # a table over the whole circle: its range is never left, no sideslip
    f = np.array([system.layout.stall(x)[:, 1] for x in ref.states])
    assert f.min() < 0.5  # the model is active: the flow separates on some strips
    s = FMUSlave(build_fmu(AIRCRAFT, tmp_path / "fw_ds.fmu"), "ds")
    got = []
    try:
        s.initialize({})
        got.append(s.get(list(OUTPUTS)))
        for i in range(int(round(T_END / H))):
            s.set(wind_down_m_s=updraft((i + 0.5) * H))  # held over the step, as simulate's inputs
            s.step(H)
            got.append(s.get(list(OUTPUTS)))
    finally:
        s.close()
    got = np.array(got)
    every = int(round(H / 0.01))
    for j, name in enumerate(OUTPUTS):
        r = np.asarray(ref.outputs[name])[::every]
        peak = np.max(np.abs(r))
        np.testing.assert_allclose(got[:, j], r, rtol=0, atol=1e-9 * peak, err_msg=name)
    # the case does stall: the strips pass the table's static stall angle (12 deg)
    assert np.max(np.abs(got[:, OUTPUTS.index("max_alpha_wing_rad")])) > np.radians(13.0)
