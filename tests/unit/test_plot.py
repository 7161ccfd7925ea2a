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


# --------------------------------------------------------------------------- time histories and mode shapes

def _offsets(fig):
    """The offset text of every axis (e.g. '+2e4'), after drawing."""
    fig.canvas.draw()
    return [a.get_offset() for ax in fig.axes for a in (ax.xaxis.get_major_formatter(),
                                                        ax.yaxis.get_major_formatter())
            if hasattr(a, "get_offset")]


def test_time_history_plot_reads_without_a_legend(roots):
    """`simulate --plot`: the title names the aircraft and the case, the first panel is the gust
    the aircraft flew through (up positive, in red), angles are drawn in degrees from the radians
    of the data, a root bending moment has a panel, flat signals (roll at round-off, the constant
    thrust and flap) get none but are listed under the plot, and no axis has an offset."""
    from flexbeam.timedomain.simulate import DiscreteGust, simulate

    ac, tr, _ = roots
    h = simulate(ac, tr, t_end=2.0, dt=0.01, inputs={"gust": DiscreteGust(1.0, 20.0, front=10.0)})
    fig = h.plot(title=f"{ac.name}: a 1-cos gust")
    try:
        assert fig._suptitle.get_text() == f"{ac.name}: a 1-cos gust"
        axes = fig.axes
        labels = [ax.get_ylabel() for ax in axes]
        assert labels[0].startswith("gust at the reference node, up") and "[m/s]" in labels[0]
        gust = axes[0].get_lines()[0]
        np.testing.assert_allclose(gust.get_ydata(), -h.inputs["gust_down_m_s"])
        assert gust.get_ydata().max() == pytest.approx(1.0, abs=1e-3) and gust.get_color() == "tab:red"
        alpha = axes[labels.index("angle of attack\n[deg]")].get_lines()[0]
        np.testing.assert_allclose(alpha.get_ydata(), np.degrees(h.outputs["alpha_rad"]))
        assert "pitch\n[deg]" in labels and "root bending M2, wing\n[N m]" in labels
        assert not any(lab.startswith("roll") or lab.startswith("thrust") for lab in labels)
        note = fig.texts[-1].get_text()
        assert note.startswith("constant over the run:") and "roll 0 deg" in note and "thrust, motor" in note
        assert set(_offsets(fig)) == {""}
    finally:
        _pyplot().close(fig)


def _rigid_mode_vector(system, tr, v0, omega, centre):
    """An eigenvector of pure rigid-body motion: every node moves with v0 + omega x (r - centre)
    and turns with omega (body axes), in the nodes' own frames."""
    x = np.zeros(system.layout.n_x, complex)
    *_, V, W, _D = system.layout.split(x)
    C = tr.shape.node_frame
    r = tr.shape.node_pos - centre
    V[:] = np.einsum("nji,nj->ni", C, v0[None, :] + np.cross(omega[None, :], r))
    W[:] = np.einsum("nji,nj->ni", C, np.broadcast_to(omega, r.shape))
    return x


def test_mode_motion_recovers_a_rigid_body_motion(roots):
    """mode_motion's rigid-body fit on a synthetic eigenvector of pure rigid-body motion (a
    translation and a rotation about the centre of mass, pitch included, which moves no node of
    the flying wing's span): translation and rotation come back in the ratio they were built
    with, the elastic share is zero, and a mode that is not rigid has an elastic share."""
    from types import SimpleNamespace

    from flexbeam.io.plot import mode_motion

    ac, tr, st = roots
    s = tr.system
    m = s.mesh
    w = np.array(m.node_mass[:, 0, 0], float)
    np.add.at(w, m.elem_nodes[:, 0], 0.5 * m.mass[:, 0, 0] * m.dl)
    np.add.at(w, m.elem_nodes[:, 1], 0.5 * m.mass[:, 0, 0] * m.dl)
    centre = (w / w.sum()) @ tr.shape.node_pos
    v0, omega, lam = np.array([0.3, 0.0, -0.1]), np.array([0.0, 0.02, 0.0]), -0.01 + 0.6j
    mode = SimpleNamespace(vector=_rigid_mode_vector(s, tr, v0, omega, centre) * (0.3 - 0.7j), eigenvalue=lam)
    disp, d, th, c, elastic = mode_motion(st, mode)
    np.testing.assert_allclose(c, centre, atol=1e-12)
    assert elastic < 1e-10
    scale = d[0] / v0[0]
    np.testing.assert_allclose(d, scale * v0, atol=1e-10 * abs(scale))
    np.testing.assert_allclose(th, scale * omega, atol=1e-10 * abs(scale))
    np.testing.assert_allclose(disp, d + np.cross(th, tr.shape.node_pos - centre), atol=1e-9)
    bending = [md for md in st.modes if md.label.startswith("elastic: 1st flatwise")][0]
    assert mode_motion(st, bending)[4] > 0.5


def test_rigid_body_modes_are_drawn_as_the_motion_they_are(roots):
    """`stability --mode-shapes`: the flight-dynamic modes come first; each rigid-body panel has
    the body axes moved by the mode (the phugoid's pitch turns them although no node of the
    wing moves by it) and says its rotation and translation; elastic panels have no body axes."""
    from flexbeam.io.plot import plot_stability_modes

    ac, tr, st = roots
    fig = plot_stability_modes(st, count=6)
    try:
        titles = [ax.get_title() for ax in fig.axes]
        assert titles[0].startswith("phugoid") and any(t.startswith("Dutch roll") for t in titles)
        assert ac.name in fig._suptitle.get_text()
        for ax, title in zip(fig.axes, titles):
            body = [ln for ln in ax.get_lines() if ln.get_label() == "body axes, moved"]
            rigid = not title.startswith("elastic")
            assert bool(body) == rigid and ("rigid body: roll" in title) == rigid, title
        moved = [ln for ln in fig.axes[0].get_lines() if ln.get_label() == "body axes, moved"][0]  # body x
        x_axis = np.array(moved.get_data_3d())[:, 1] - np.array(moved.get_data_3d())[:, 0]
        pitch = np.degrees(np.arctan2(x_axis[2], x_axis[0]))
        assert abs(pitch) > 1.0  # the phugoid's pitch, drawn (its nodes alone would not show it)
    finally:
        _pyplot().close(fig)
