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
from flexbeam.engine.system import System  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
AIRCRAFT = ROOT / "examples" / "flying_wing_dynamic_stall.toml"
H, T_END = 0.05, 1.5
OUTPUTS = ("alpha_rad", "pitch_rad", "altitude_m", "tip_dz_wing_m", "root_M1_wing_Nm", "max_alpha_wing_rad")


def updraft(t):
    return -8.0 if 0.2 + 1e-9 < t <= 1.2 + 1e-9 else 0.0


def fmu_march_equals(fmu, name: str, ref, wind_down, outputs, h: float = H, t_end: float = T_END):
    """March the FMU ``fmu`` in macro steps of ``h`` through ``wind_down_m_s = wind_down(t)``
    (held over each step, as simulate's inputs) and check the ``outputs`` equal those of the
    history ``ref`` (simulate at dt = 0.01 s) to 1e-9 of each peak; returns them (steps, outputs)."""
    s = FMUSlave(fmu, name)
    got = []
    try:
        s.initialize({})
        got.append(s.get(list(outputs)))
        for i in range(int(round(t_end / h))):
            s.set(wind_down_m_s=wind_down((i + 0.5) * h))
            s.step(h)
            got.append(s.get(list(outputs)))
    finally:
        s.close()
    got = np.array(got)
    every = int(round(h / 0.01))
    for j, out in enumerate(outputs):
        r = np.asarray(ref.outputs[out])[::every]
        peak = np.max(np.abs(r))
        np.testing.assert_allclose(got[:, j], r, rtol=0, atol=1e-9 * peak, err_msg=out)
    return got


@pytest.mark.slow
def test_dynamic_stall_fmu_equals_simulate_through_stall(tmp_path):
    system = System(flexbeam.load_aircraft(AIRCRAFT), inertial_axes=True)
    assert system.layout.n_stall_strips > 0
    tr = flexbeam.trim(system)
    ref = flexbeam.simulate(system, tr, t_end=T_END, dt=0.01, inputs={"wind_down_m_s": updraft}, engine="native")
    assert ref.validity.ok  # a table over the whole circle: its range is never left, no sideslip
    f = np.array([system.layout.stall(x)[:, 1] for x in ref.states])
    assert f.min() < 0.5  # the model is active: the flow separates on some strips
    got = fmu_march_equals(build_fmu(AIRCRAFT, tmp_path / "fw_ds.fmu"), "ds", ref, updraft, OUTPUTS)
    # the case does stall: the strips pass the table's static stall angle (12 deg)
    assert np.max(np.abs(got[:, OUTPUTS.index("max_alpha_wing_rad")])) > np.radians(13.0)
