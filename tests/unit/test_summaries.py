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
    assert f"angle of attack {tr.angle_of_attack_deg:.4f} deg" in text
    assert f"thrust {tr.thrust_N:.4g} N" in text
    assert f"flap {np.degrees(tr.controls_rad['flap']):.4f} deg" in text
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
