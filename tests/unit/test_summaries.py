"""Result objects print a short summary of their key numbers (the full data stay in the
attributes): a few lines, with the numbers a user looks for, and never the arrays.  Before
this, ``print(trim_result)`` wrote 35,100 characters and ``print(modal_result)`` 91,686."""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import flexbeam as fb
from flexbeam.analysis.stability import listing

EX = Path(__file__).resolve().parents[2] / "examples"
MAX_CHARS = 2500  # a screenful
MAX_LINES = 25


def _short(text: str) -> str:
    assert len(text) <= MAX_CHARS and len(text.splitlines()) <= MAX_LINES, (len(text), text[:300])
    assert "array(" not in text and "[[" not in text  # no arrays dumped
    return text


@pytest.fixture(scope="module")
def wing():
    ac = fb.load_aircraft(EX / "flying_wing.toml")
    tr = fb.trim(ac)
    return ac, tr, fb.stability(ac, tr)


def test_trim_result(wing):
    _, tr, _ = wing
    text = _short(repr(tr))
    assert str(tr) == text and text.startswith("TrimResult (Seed flying wing")
    assert f"angle of attack {tr.angle_of_attack_rad:.6g} rad ({tr.angle_of_attack_deg:.4f} deg)" in text
    assert f"thrust {tr.thrust_N:.4g} N" in text
    flap = tr.controls_rad['flap']
    assert f"flap {flap:.6g} rad ({np.degrees(flap):.4f} deg)" in text  # radians, as the data; degrees for the reader
    assert "converged in" in text


def test_static_result():
    ac = fb.load_aircraft(EX / "verification" / "tip_moment.toml")
    res = fb.solve_static(ac)
    text = _short(repr(res))
    assert text.startswith("StaticResult") and "converged" in text
    m = re.search(r"beam: largest displacement ([0-9.e+-]+) m at node (\d+) of 33", text)
    assert m, text
    d = np.linalg.norm(res.members["beam"].positions - res.system.mesh.node_pos, axis=1)
    assert float(m.group(1)) == pytest.approx(d.max(), rel=1e-3) and int(m.group(2)) == np.argmax(d) + 1
    assert repr(res.members["beam"]).startswith("MemberState(33 nodes")


def test_modal_result():
    res = fb.modes(fb.load_aircraft(EX / "hale_wing.toml"), n=20)
    text = _short(repr(res))
    assert text.startswith("ModalResult") and "20 modes" in text
    assert "1st flatwise bending" in text and f"{res.modes[0].frequency_rad_s:.5g}" in text
    assert "... and 8 more in .modes" in text  # 12 rows shown
    assert len(repr(res.modes)) < 120 * len(res.modes)  # a list of modes prints one short item each


def test_stability_result_groups_repeated_real_roots(wing):
    _, _, st = wing
    text = _short(repr(st))
    assert text.startswith("StabilityResult") and "Dutch roll" in text and "phugoid" in text
    same = [m for m in st.modes if m.label == "rigid-body longitudinal real root"]
    assert len(same) > 1  # the flying wing has several: they take one line
    lines = [ln for ln in text.splitlines() if "rigid-body longitudinal real root" in ln]
    assert len(lines) == 1 and f"x{len(same)}" in lines[0]
    n_in = sum(m.label == "inflow" for m in st.modes)
    assert f"+{n_in} inflow roots" in text
    assert len(repr(st.modes[0])) < 120


def test_real_roots_carry_no_ordinal(wing):
    """An overdamped elastic root is not "1st flatwise bending": ordinals count the oscillatory
    roots only, so the 1st flatwise bending is the lowest lightly damped flatwise pair."""
    _, _, st = wing
    for m in st.modes:
        real = abs(m.eigenvalue.imag) <= 1e-6 * abs(m.eigenvalue)
        if m.label.startswith("elastic"):
            assert (re.search(r"\d+(st|nd|rd|th) ", m.label) is None) == real, m
    flat = [m for m in st.modes if re.match(r"elastic: \d+(st|nd|rd|th) flatwise", m.label)]
    assert flat and flat[0].label.startswith("elastic: 1st flatwise bending")
    assert all(abs(m.eigenvalue.imag) > 0 for m in flat)
    assert [int(re.search(r"(\d+)", m.label).group(1)) for m in flat] == list(range(1, len(flat) + 1))


def test_listing_of_pairs_and_zero_roots():
    rows = listing([(0.0, "zero root"), (-1.0 + 2.0j, "short period"), (-3.0, "rigid-body lateral real root"),
                    (-4.0, "rigid-body lateral real root"), (-2.0, "elastic real root: flatwise bending (wing)"),
                    (-7.0 + 1.0j, "elastic: 1st torsion (wing)"), (-12.0, "elastic real root: flatwise bending (wing)"),
                    (-50.0, "inflow")])
    assert rows[1].split()[-2:] == ["zero", "root"] and " - " in rows[1]  # no damping ratio of 0
    assert "short period" in rows[2] and f"{1 / np.sqrt(5):.4f}" in rows[2]
    assert "x2 (real parts -4 .. -3 1/s)" in rows[3] and float(rows[3].split()[0]) == -3.0  # least stable shown
    assert "elastic real root: flatwise bending (wing) x2 (real parts -12 .. -2 1/s)" in rows[4]
    assert "1st torsion" in rows[5] and len(rows) == 7  # grouped rows keep the first's place
    assert rows[-1].startswith("(+1 inflow roots, all stable")


def test_linear_model_and_reduction(wing):
    pytest.importorskip("control")
    ac, tr, _ = wing
    lm = fb.linearize(ac, tr)
    text = _short(repr(lm))
    assert text.startswith("LinearModel") and f"{lm.n_states} states" in text and "phugoid" in text
    assert ", ".join(lm.input_names) in text
    red = lm.reduce(method="balanced", order=30)
    text = _short(repr(red))
    assert text == red.summary() and f"{red.full_order} -> 30 states" in text
    assert f"{red.error_hinf:.3e}" in text and "absolute" in text and "output unit per input unit" in text
    ratio = red.error_hinf / red.hankel_singular_values[0]
    assert f"the error is {ratio:.2%}" in text


@pytest.mark.parametrize("engine", ["native", "python"])
def test_time_history(wing, engine):
    """A TimeHistory prints a few lines (2.3 MB of arrays before): the run, the main ranges and
    the inputs that vary; its times are exact decimals k dt on both engines, and its inputs are
    those it ran with (the gust at the reference node, the trim's flap and thrust held)."""
    from flexbeam.io import grid_times
    from flexbeam.timedomain.simulate import DiscreteGust, simulate

    ac, tr, _ = wing
    h = simulate(ac, tr, t_end=0.5, dt=0.02, save_every=2, inputs={"gust": DiscreteGust(1.0, 10.0, front=2.0)},
                 engine=engine)
    text = _short(repr(h))
    assert len(text) < 1000 and text.startswith(f"TimeHistory ({ac.name}): 14 saved times, 0 .. 0.5 s")
    assert "inputs that vary: gust_down_m_s -0.99" in text and "alpha_rad" in text
    np.testing.assert_array_equal(h.time_s, grid_times([0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 25], 0.02))
    assert h.time_s[-1] == 0.5 and h.time_s[5] == 0.2
    # (the gust needs the inertial axes: simulate trims again on them, to the trim's tolerance)
    flap, thrust = h.inputs["flap_rad"], h.inputs["thrust_motor_N"]
    assert np.ptp(flap) == 0 and flap[0] == pytest.approx(tr.controls_rad["flap"], rel=1e-8)
    assert np.ptp(thrust) == 0 and thrust[0] == pytest.approx(tr.thrust_N, rel=1e-8)
    assert h.inputs["gust_down_m_s"].min() == pytest.approx(-1.0, abs=0.05) and h.inputs["gust_down_m_s"][0] == 0.0


def test_recording_and_reductions_print_short_summaries():
    """cosim's Recording and a model reduction print a few lines, under 1 kB, with their arrays
    behind attributes."""
    from cosim.recording import Recording

    n = 20001
    z = np.linspace(0.0, 1.0, n)
    rec = Recording(time_s=z, altitude_m=z, airspeed_m_s=z, alpha_rad=z, pitch_rad=z, tip_dz_wing_m=z, thrust_N=z,
                    density_kg_m3=z, outputs={f"y{i}": z for i in range(30)}, inputs={"u": z}, title="a run")
    text = repr(rec)
    assert len(text) < 1000 and "array(" not in text and text.startswith("Recording (a run): 20001 samples")


def test_campaign_and_sweep_results_print_short_summaries(tmp_path):
    """A campaign's and a sweep's results print a few lines, not their lists and arrays."""
    from flexbeam.campaign.run import CampaignResult
    from flexbeam.sweep.results import SweepPoint, SweepResult

    ids = [f"payload_17.75kg__V{v}_h20000__gust_H{h}_up" for v in range(18, 30) for h in range(10)]
    res = CampaignResult(tmp_path, ids, completed=ids, computed=ids,
                         warnings=[{"case": i, "warning": "root_M2_wing_Nm: extreme in the last 5 % of the run"}
                                   for i in ids[:7]])
    text = repr(res)
    assert len(text) < 1000 and text.startswith(f"CampaignResult ({tmp_path}): 120 cases, 120 completed")
    assert "7 x in 7 case(s): extreme in the last 5 % of the run" in text
    pts = [SweepPoint(value=float(v), converged=True, angle_of_attack_rad=0.09, thrust_N=11.8, tip_deflection_m=1.3,
                      eigenvalues=np.full(40, -0.01 + 0.6j), labels=("phugoid",) * 40) for v in range(30)]
    sweep = SweepResult(name="airspeed", parameter="airspeed_m_s", values=tuple(range(30)), points=pts, unit="m/s")
    text = repr(sweep)
    assert len(text) < 1000 and "array(" not in text and "... and 22 more cases" in text
