"""The one vocabulary of signals (flexbeam.system.signals, flexbeam.timedomain.outputs): names, units and the NED
conventions checked against what they mean, since simulate, the FMU, the linear models and the
co-simulation all share one evaluator (no test compares two translations any more).

References
----------
- Aerospace conventions (NED axes, body x forward, y right, z down; z-y-x Euler angles; alpha =
  atan(w / u), sideslip beta = asin(v / V) positive with the wind from the right), e.g.
  B. L. Stevens, F. L. Lewis, Aircraft Control and Simulation, 2nd ed., Wiley, 2003, sec. 1.3-2.3.
- Steady climb at flight-path angle gamma: pitch = alpha + gamma, climb rate V sin(gamma).
"""
from __future__ import annotations

import io
import math
from pathlib import Path

import numpy as np
import pytest

import flexbeam as fb
from flexbeam.io.csvio import read_columns, write_columns
from flexbeam.io.progress import Progress
from flexbeam.timedomain.outputs import OutputEvaluator
from flexbeam.system.signals import output_signals
from flexbeam.timedomain.validity import AlphaMonitor

EX = Path(__file__).resolve().parents[2] / "examples"


@pytest.fixture(scope="module")
def climb():
    """The flying wing (with the inertial axes) trimmed in a 3 deg climb at 20 m/s."""
    s = fb.System(fb.load_aircraft(EX / "flying_wing.toml"), inertial_axes=True)
    return fb.trim(s, airspeed=20.0, flight_path_angle=math.radians(3.0))


def test_evaluator_gives_exactly_the_signal_table(climb):
    names = OutputEvaluator(climb.system).names()
    table = [d["name"] for d in output_signals(climb.system)]
    assert names[:len(table)] == table
    assert names[len(table):] == ["node_quat_w", "node_quat_x", "node_quat_y", "node_quat_z"]
    h = fb.simulate(climb.system, climb, t_end=0.02, dt=0.01)
    # then the validity monitoring's max_alpha_<surface>_rad (flexbeam.timedomain.validity)
    assert list(h.outputs) == names + AlphaMonitor(climb.system).output_names()


def test_climb_in_ned_axes(climb):
    """The trimmed climb: at the start pitch = alpha + gamma, w / u = tan(alpha) (body z down,
    alpha > 0), wings level, no sideslip, load factor 1 (to rounding); after 1 s north
    and altitude have grown by V (cos gamma, sin gamma) t and down is minus the altitude (to 1e-6
    relative: the trim's own tolerance), the attitude held (1e-6 rad)."""
    tr = climb
    V, g, a = tr.airspeed_m_s, tr.flight_path_angle_rad, tr.angle_of_attack_rad
    h = fb.simulate(tr.system, tr, t_end=1.0, dt=0.01, save_every=100)
    o = {k: v[0] for k, v in h.outputs.items()}
    assert a > 0 and o["pitch_rad"] == pytest.approx(a + g, abs=1e-12)
    assert o["alpha_rad"] == pytest.approx(a, abs=1e-12)
    assert o["w_m_s"] / o["u_m_s"] == pytest.approx(math.tan(a), rel=1e-9)
    assert o["airspeed_m_s"] == pytest.approx(V, rel=1e-9)
    assert abs(o["roll_rad"]) < 1e-12 and abs(o["yaw_rad"]) < 1e-12 and abs(o["beta_rad"]) < 1e-12
    assert o["load_factor"] == pytest.approx(1.0, rel=1e-6)  # |specific force| / g, unaccelerated
    o = {k: v[-1] for k, v in h.outputs.items()}
    assert h.time_s[-1] == pytest.approx(1.0)
    assert o["north_m"] == pytest.approx(V * math.cos(g), rel=1e-6)
    assert o["altitude_m"] == pytest.approx(V * math.sin(g), rel=1e-6)
    assert o["down_m"] == -o["altitude_m"] and abs(o["east_m"]) < 1e-9
    assert o["pitch_rad"] == pytest.approx(a + g, abs=1e-6)


def test_pitch_rate_is_the_rate_of_pitch(climb):
    """Wings level (a symmetric aircraft, a symmetric flap step), q = d(pitch)/dt: pitch_rad is
    the integral of q_rad_s, nose up positive.  Against the trapezoidal integral of the saved q
    within 1e-3 of the pitch excursion (measured 5.4e-4: the stepper weights the rates as its
    scheme does and projects the attitude on the carried directions each step); a unit or sign
    slip would be off by 57x or 2x."""
    from scipy.integrate import cumulative_trapezoid

    tr = climb
    d0 = tr.controls_rad["flap"]
    h = fb.simulate(tr.system, tr, t_end=2.0, dt=0.01, inputs={"flap_rad": lambda t: d0 - 0.01 * (t > 0.1)})
    t, pitch, q = h.time_s, h.outputs["pitch_rad"], h.outputs["q_rad_s"]
    assert np.ptp(pitch) > 1e-2 and np.max(np.abs(h.outputs["roll_rad"])) < 1e-12
    integral = pitch[0] + cumulative_trapezoid(q, t, initial=0.0)
    assert np.max(np.abs(integral - pitch)) < 1e-3 * np.ptp(pitch)


def test_sideslip_from_a_wind_from_the_right(climb):
    """A 1 m/s wind blowing toward the west (wind_east_m_s = -1) meets the aircraft heading
    north from its right: at the start beta = asin(1 / |V - w|) > 0, the airspeed grows to
    |V - w| (the state has not moved yet)."""
    tr = climb
    h = fb.simulate(tr.system, tr, t_end=0.01, dt=0.01, inputs={"wind_east_m_s": -1.0})
    V = tr.airspeed_m_s
    rel = math.hypot(V, 1.0)
    assert h.outputs["airspeed_m_s"][0] == pytest.approx(rel, rel=1e-9)
    assert h.outputs["beta_rad"][0] == pytest.approx(math.asin(1.0 / rel), rel=1e-9)


def test_csv_round_trip_and_missing_values(tmp_path):
    """csvio writes floats that read back exactly; a NaN or None is an empty cell."""
    cols = {"time_s": np.array([0.0, 0.1, 0.2]), "pitch_rad": np.array([1 / 3, -2e-17, math.pi]),
            "throttle": np.array([np.nan, 0.5, np.nan])}
    path = write_columns(tmp_path / "sub" / "t.csv", cols)
    assert path.read_text().splitlines()[1] == "0.0,0.3333333333333333,"
    back = read_columns(path)
    assert list(back) == list(cols)
    for k in cols:
        np.testing.assert_array_equal(back[k], cols[k])
    with pytest.raises(ValueError, match="rows"):
        write_columns(tmp_path / "bad.csv", {"a": [1.0], "b": [1.0, 2.0]})


def test_progress_is_a_bar_on_a_terminal_and_lines_in_a_log(monkeypatch):
    """A terminal gets the tqdm bar; a redirected stream (a log, CI) one line when the run
    starts, one per tenth of the work (at most one a second) and one when it ends, with no
    carriage return; a run in stages says each stage; nothing at all when not enabled."""
    import flexbeam.io.progress as progress

    class Tty(io.StringIO):
        def isatty(self):
            return True

    clock = iter(np.arange(0.0, 1000.0, 0.6))  # every call to the clock: 0.6 s later
    monkeypatch.setattr(progress.time, "perf_counter", lambda: float(next(clock)))
    log, tty = io.StringIO(), Tty()
    for stream in (log, tty):
        with Progress(10, "run", unit="step", stream=stream) as bar:
            for _ in range(10):
                bar.advance(1)
    lines = log.getvalue().splitlines()
    assert "\r" not in log.getvalue()
    assert lines[0] == "run: started, 10 steps" and lines[-1].startswith("run: done in ")
    middle = lines[1:-1]
    assert 3 <= len(middle) <= 9 and all(ln.startswith("run: ") and " % (" in ln for ln in middle)  # <= 1 a second
    assert "run" in tty.getvalue() and "10/10" in tty.getvalue()
    off, off_log = Tty(), io.StringIO()
    for stream in (off, off_log):
        with Progress(10, "run", enabled=False, stream=stream) as bar:
            bar.advance(10)
    assert off.getvalue() == "" and off_log.getvalue() == ""
    staged = io.StringIO()
    with Progress(2, "flexbeam fmu build", unit="stage", stream=staged) as bar:
        bar.stage("trimming")
        bar.stage("compiling")
    lines = staged.getvalue().splitlines()
    assert [ln.split(" (")[0] for ln in lines[:2]] == ["flexbeam fmu build: trimming", "flexbeam fmu build: compiling"]
    assert lines[2].startswith("flexbeam fmu build: done in ") and len(lines) == 3
    failed = io.StringIO()
    with pytest.raises(RuntimeError):
        with Progress(2, "x", unit="stage", stream=failed) as bar:
            bar.stage("one")
            raise RuntimeError("the error says what happened")
    assert len(failed.getvalue().splitlines()) == 1  # no "done"/"stopped" line after an error

def test_grid_times_are_exact_decimals():
    """k dt rounded to the decimals of dt: the double nearest the decimal time, written as that
    decimal (accumulating t += dt gives 9.999999999999831 after 1000 steps of 0.01 s, and even
    3 * 0.1 is 0.30000000000000004)."""
    from decimal import Decimal

    from flexbeam.io import grid_times

    acc = 0.0
    for _ in range(1000):
        acc += 0.01
    assert acc != 10.0 and 3 * 0.1 != 0.3  # what is avoided
    for dt, n in ((0.01, 1001), (0.02, 400), (0.1, 100), (0.005, 300), (1e-5, 50), (0.25, 9)):
        t = grid_times(np.arange(n), dt)
        assert all(Decimal(repr(float(v))) == k * Decimal(repr(dt)) for k, v in enumerate(t)), dt
    assert repr(float(grid_times([1000], 0.01)[0])) == "10.0" and repr(float(grid_times([26], 0.02)[0])) == "0.52"
    third = grid_times(np.arange(4), 1 / 3)  # no decimal to round to: k dt as it is
    np.testing.assert_array_equal(third, np.arange(4) * (1 / 3))
