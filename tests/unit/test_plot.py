"""Plots say what the data say: one colour per root label (the same in every panel), legends
outside the data, and no panel autoscaled onto numerical noise.  Checked on the figure objects
(colours, limits, bounding boxes), not only that a file was written."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from matplotlib.colors import to_rgba  # noqa: E402

from flexbeam import load_aircraft, stability, trim  # noqa: E402
from flexbeam.io.plot import (_pyplot, label_colours, noise_floor, plot_poles, plot_stability,  # noqa: E402
                              set_noise_floor)

EX = Path(__file__).resolve().parents[2] / "examples"


@pytest.fixture(scope="module")
def roots():
    ac = load_aircraft(EX / "flying_wing.toml")
    tr = trim(ac)
    return ac, tr, stability(ac, tr)


def _labelled_lines(ax):
    return {ln.get_label(): to_rgba(ln.get_color()) for ln in ax.get_lines() if not ln.get_label().startswith("_")}


@pytest.mark.parametrize("n", [3, 10, 11, 20, 27])
def test_label_colours_are_distinct(n):
    cols = label_colours([f"label {i}" for i in range(n)] + ["label 0"])  # a repeat keeps its colour
    assert len(cols) == n
    rgba = np.array([to_rgba(c) for c in cols.values()])
    gaps = np.linalg.norm(rgba[:, None, :3] - rgba[None, :, :3], axis=-1) + 10 * np.eye(n)
    assert gaps.min() > 0.05  # no two labels share (nearly) a colour


def test_root_plot_one_colour_per_label_same_in_both_panels_legend_outside(roots):
    _, _, st = roots
    # the flying wing has Dutch roll and lateral real roots: the pair that shared a colour
    assert st.find("Dutch roll") and st.find("roll")
    fig = plot_stability(st)
    left, right = fig.axes[:2]
    a, b = _labelled_lines(left), _labelled_lines(right)
    assert a == b  # same label, same colour, in both panels
    assert len(set(a.values())) == len(a)  # distinct per label
    assert {"Dutch roll", "roll", "spiral"} <= set(a)
    fig.canvas.draw()
    legend = right.get_legend()
    assert legend is not None and left.get_legend() is None
    r = fig.canvas.get_renderer()
    lb, ab = legend.get_window_extent(r), right.get_window_extent(r)
    assert lb.x0 >= ab.x1 - 1  # to the right of the axes: it covers no data
    _pyplot().close(fig)


def test_pole_plot_colours_consistent_across_panels(roots):
    ac, tr, _ = roots
    from flexbeam.linear.linearize import linearize

    lm = linearize(ac, tr)
    fig = plot_poles(lm)
    left, right = fig.axes[:2]
    a, b = _labelled_lines(left), _labelled_lines(right)
    assert set(b) <= set(a) and all(a[k] == b[k] for k in b)  # the zoom shows a subset, same colours
    assert len(set(a.values())) == len(a)
    legend = right.get_legend()
    shown = {t.get_text() for t in legend.get_texts()}
    assert set(a) <= shown  # one legend lists every label of both panels
    _pyplot().close(fig)


def test_noise_floor_keeps_a_noisy_constant_flat():
    plt = _pyplot()
    t = np.linspace(0.0, 10.0, 501)
    roll = 1e-14 * np.sin(37 * t)  # a trimmed, symmetric aircraft: roll is noise
    fig, ax = plt.subplots()
    ax.plot(t, roll)
    autoscaled = np.ptp(ax.get_ylim())
    assert autoscaled < 1e-12  # matplotlib alone would blow the noise up to full height
    lim = set_noise_floor(ax, roll, name="roll_deg")
    assert lim is not None and np.ptp(ax.get_ylim()) == pytest.approx(noise_floor("roll_deg"))
    assert ax.get_ylim()[0] < roll.min() and roll.max() < ax.get_ylim()[1]  # centred on the data
    assert np.mean(ax.get_ylim()) == pytest.approx(0.0, abs=1e-13)
    # a constant far from zero (airspeed 12 m/s +- 1e-13): a 1e-3 m/s band about it
    ax2 = fig.add_subplot(2, 1, 2)
    v = 12.0 + 1e-13 * np.cos(t)
    ax2.plot(t, v)
    set_noise_floor(ax2, v, name="airspeed_m_s")
    assert ax2.get_ylim() == pytest.approx((12.0 - 5e-4, 12.0 + 5e-4), abs=1e-9)
    plt.close(fig)


def test_noise_floor_leaves_real_motion_alone():
    plt = _pyplot()
    t = np.linspace(0.0, 10.0, 501)
    pitch = 0.3 * np.sin(t)  # deg: well above the 1e-3 deg floor
    fig, ax = plt.subplots()
    ax.plot(t, pitch)
    before = ax.get_ylim()
    assert set_noise_floor(ax, pitch, name="pitch_deg") is None
    assert ax.get_ylim() == before
    assert set_noise_floor(ax, [np.nan, np.inf], 1.0) is None  # nothing finite: nothing to do
    plt.close(fig)


@pytest.mark.parametrize("name, floor", [("roll_deg", 1e-3), ("p_rad_s", 1e-5), ("airspeed_m_s", 1e-3),
                                         ("tip_dz_wing_m", 1e-4), ("load_factor", 1e-4), ("alpha_rad", 1e-5)])
def test_noise_floor_by_unit(name, floor):
    assert noise_floor(name) == floor
