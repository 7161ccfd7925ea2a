"""Newton factors across input jumps (issue 12 item 8: the FMU in closed loop).

A zero-order-hold input (a co-simulation master's, held over each macro step) jumps at every
macro step, and each jump restarts the BDF2 history with an implicit Euler step
(flexbeam.simulate's rule, also the FMU's).  The Euler step's Newton matrix (a = 1 / dt) and
that of the BDF2 steps after it (a = 3 / (2 dt)) differ, so with one factor kept every restart
refactorised twice.  The march keeps two factors (flexbeam.timedomain.integrate.N_FACTORS, march.c
N_FACTORS); the restart rule and the scheme are unchanged, so the solution is too, to the
Newton tolerance.  Oracles: full Newton (a fresh factor at every iteration: the solution that
does not depend on which factor is reused), to the Newton tolerance (1e-6 of each unknown's
typical magnitude, System.scales; bound 1e-5); and a march 20 times finer, to which the error
of the flight path and the deflection falls at least 3 times when dt halves (second order with
a restart at every stair; first order would give 2).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import flexbeam as fb
from flexbeam.engine import build
from flexbeam.timedomain.integrate import Stepper
from flexbeam.system.signals import identifier

EX = Path(__file__).resolve().parents[2] / "examples"
H, T_END = 0.1, 0.6  # the hold (macro step) and the run, s


@pytest.fixture(scope="module")
def case():
    try:
        build.library()
    except build.CompilerNotFound as exc:
        pytest.skip(str(exc))
    ac = fb.load_aircraft(EX / "flying_wing.toml")
    tr = fb.trim(ac)
    name = identifier(ac.flight.trim_controls[0]) + "_rad"
    d0 = tr.controls_rad[ac.flight.trim_controls[0]]

    def flap(t):  # held over (k H, (k + 1) H]: a stair at every macro step from t = 0.1 s
        k = max(int(np.ceil(t / H - 1e-9)) - 1, 0)
        return d0 + 0.02 * np.sin(2 * np.pi * k * H)

    return ac, tr, {name: flap}


def _march(case, dt, **kw):
    ac, tr, inputs = case
    return fb.simulate(ac, initial=tr, t_end=T_END, dt=dt, inputs=inputs, save_every=int(round(H / dt)), **kw)


def test_restarts_at_held_input_steps_keep_the_solution_and_skip_refactorisations(case):
    ac, tr, _ = case
    hn = _march(case, 0.01, engine="native")
    hp = _march(case, 0.01, engine="python")
    full = _march(case, 0.01, stepper=Stepper(tr.system, reuse=False, engine="python"))
    stairs = int(round(T_END / H)) - 1
    assert full.stats["factorizations"] == full.stats["iterations"]
    # the restart at each stair finds its factor again: at most one factorisation per
    # coefficient and one refresh, where one factor kept took two per stair
    assert hn.stats["factorizations"] <= 3 < 2 * stairs, hn.stats
    assert hp.stats == {k: v for k, v in hn.stats.items() if k != "engine"}
    x_scale = Stepper(tr.system, engine="python").x_scale
    moved = max(float(np.max(np.abs(x - tr.x) / x_scale)) for x in full.states)
    assert moved > 1e-3  # the stairs moved the aircraft
    for xn, xf in zip(hn.states, full.states):
        assert float(np.max(np.abs(xn - xf) / x_scale)) < 1e-5


def test_restarts_at_held_input_steps_converge_at_second_order(case):
    """The flight path and the deflection (pitch, altitude, wing-tip deflection at the stair
    times) converge at second order with a restart at every stair.  (Algebraic unknowns and
    rate-like outputs such as the angle of attack converge at first order after restarts: the
    implicit Euler step's rates; the restart rule's property, not the factors'.)"""
    ref = _march(case, 0.0005, engine="native")
    runs = {dt: _march(case, dt, engine="native") for dt in (0.01, 0.005)}
    for key in ("pitch_rad", "altitude_m", "tip_dz_wing_m"):
        e1, e2 = (float(np.max(np.abs(runs[dt].outputs[key] - ref.outputs[key]))) for dt in (0.01, 0.005))
        print(f"{key}: largest error at the stairs dt = 0.01 s {e1:.3g}, 0.005 s {e2:.3g} (ratio {e1 / e2:.2f})")
        assert np.allclose(runs[0.01].time_s, ref.time_s)
        assert e1 < 0.05 * np.ptp(ref.outputs[key])
        assert e2 < e1 / 3, key
