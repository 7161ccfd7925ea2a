"""Maneuver trims: coordinated turns, zero-sideslip turns, pull-ups and push-overs, straight
sideslip and engine-out flight (flexbeam.analysis.maneuver, flexbeam.analysis.trim).

References
----------
- Steady coordinated turn: chi_dot = g tan(mu) / U and n = 1 / cos(mu) in level flight with no
  lateral specific force (Etkin & Reid, Dynamics of Flight, 3rd ed., sec. 4.6; Stevens, Lewis &
  Johnson, Aircraft Control and Simulation, 3rd ed., sec. 3.6).
- Pull-up: gamma_dot = g (n - cos gamma) / U at the bottom of the pull-up (Etkin & Reid sec. 4.9).
- The rigid-aircraft equations and the strip theory of :mod:`rigid_aircraft` (the seed's
  Eqs. 24-25 and 28 in steady flow), solved here independently of flexbeam's beam, mesh and trim.
- Cantilever tip deflections under a linearly varying and a partial uniform load (Roark's
  Formulas for Stress and Strain, 7th ed., Table 8.1, cases 2a and 2e).
"""
from __future__ import annotations

import re
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import fsolve

from flexbeam.analysis.trim import trim
from flexbeam.errors import ConfigError
from flexbeam.model.config import load_aircraft, parse_aircraft
from flexbeam.timedomain.simulate import simulate

sys.path.insert(0, str(Path(__file__).resolve().parent))
from rigid_aircraft import RigidAircraft  # noqa: E402

EX = Path(__file__).resolve().parents[2] / "examples"
G, U, RHO = 9.80665, 20.0, 0.0889
SCALE = np.array([100.0, 100.0, 100.0, 1000.0, 1000.0, 1000.0])  # N, N m: the rigid equations' scale


def _stiff(path, factor):
    """The aircraft of ``path`` with every GJ, EI2, EI3 times ``factor`` (a rigid aircraft in the limit)."""
    txt = path.read_text()
    for k in ("GJ_Nm2", "EI2_Nm2", "EI3_Nm2"):
        txt = re.sub(rf"{k} = ([0-9.e+]+)", lambda m: f"{k} = {float(m.group(1)) * factor:.6e}", txt)
    return parse_aircraft(tomllib.loads(txt))


@pytest.fixture(scope="module")
def rigid_conventional():
    ac = _stiff(EX / "conventional.toml", 1e5)
    return ac, RigidAircraft(ac)


@pytest.fixture(scope="module")
def conventional():
    return load_aircraft(EX / "conventional.toml")


def _controls(ra, **deflections):
    out = np.zeros(len(ra.controls))
    for k, v in deflections.items():
        out[ra.controls.index(k)] = v
    return out


def _solve(eqs, x0):
    sol, info, ier, msg = fsolve(eqs, x0, full_output=True, xtol=1e-13)
    assert ier == 1 and np.abs(eqs(sol)).max() < 1e-10, msg
    return sol


# ----------------------------------------------------------------------------- rigid aircraft

def test_coordinated_turn_of_a_rigid_aircraft(rigid_conventional):
    """A coordinated turn (bank mu = 0.1 rad, no lateral specific force) of the conventional
    aircraft with its stiffnesses times 1e5: flexbeam's angle of attack, sideslip, thrust and
    three controls against the rigid aircraft's six equations solved independently, with the
    turn rate g tan(mu) / U.  Tolerances: 2e-3 deg on the angles and controls, 2e-5 relative on
    the thrust (the residual deformation of the stiff beams: they shrink 10 x per decade of
    stiffness, measured 1e-3 deg and 4e-6 at 1e5).  The closed forms of the turn hold too:
    n = 1 / cos mu and chi_dot = g tan mu / U (to 1e-9), and the load factor the independent
    model's aerodynamic and thrust forces give (their component normal to the path over the
    weight) is 1 / cos mu to 1e-6."""
    ac, ra = rigid_conventional
    mu = 0.1
    tr = trim(ac, bank_angle=mu)
    chi = G * np.tan(mu) / U

    def eqs(p):
        a, b, T, de, da, dr = p
        return ra.residual(a, b, 0.0, mu, chi, 0.0, U, RHO, _controls(ra, elevator=de, aileron=da, rudder=dr),
                           [T]) / SCALE

    a, b, T, de, da, dr = _solve(eqs, [0.1, 0.0, 10.0, 0.0, 0.0, 0.0])
    c = tr.controls_rad
    tol = np.radians(2e-3)
    assert tr.angle_of_attack_rad == pytest.approx(a, abs=tol)
    assert tr.sideslip_rad == pytest.approx(b, abs=tol)
    assert tr.thrust_N == pytest.approx(T, rel=2e-5)
    for name, ref in (("elevator", de), ("aileron", da), ("rudder", dr)):
        assert c[name] == pytest.approx(ref, abs=tol), name
    assert tr.load_factor == pytest.approx(1 / np.cos(mu), rel=1e-9)
    assert tr.turn_rate_rad_s == pytest.approx(chi, rel=1e-9)
    # the load factor of the independent model's external forces
    from rigid_aircraft import FLU, attitude, wind_to_body
    R_nb = attitude(a, b, 0.0, mu)
    v = FLU @ (U * wind_to_body(a, b)[:, 0])
    w = FLU @ (R_nb.T @ np.array([0.0, 0.0, chi]))
    F, _ = ra.loads(v, w, RHO, _controls(ra, elevator=de, aileron=da, rudder=dr), [T], np.zeros(3))
    lift_dir = FLU @ (-wind_to_body(a, b)[:, 2])  # -z of the wind axes, file-frame body components
    assert F @ lift_dir / (ra.mass * G) == pytest.approx(1 / np.cos(mu), rel=1e-6)


def test_zero_sideslip_turn_of_a_rigid_aircraft(rigid_conventional):
    """A turn at zero sideslip (bank 0.1 rad): the turn rate is the unknown instead of the
    sideslip; against the independent rigid model (same tolerances).  The rudder's side force
    makes the rate differ from g tan(mu) / U (here by several per cent)."""
    ac, ra = rigid_conventional
    mu = 0.1
    tr = trim(ac, bank_angle=mu, sideslip=0.0)

    def eqs(p):
        a, chi, T, de, da, dr = p
        return ra.residual(a, 0.0, 0.0, mu, chi, 0.0, U, RHO, _controls(ra, elevator=de, aileron=da, rudder=dr),
                           [T]) / SCALE

    a, chi, T, de, da, dr = _solve(eqs, [0.1, 0.05, 10.0, 0.0, 0.0, 0.0])
    assert tr.sideslip_rad == 0.0
    assert tr.turn_rate_rad_s == pytest.approx(chi, rel=1e-4)
    assert tr.angle_of_attack_rad == pytest.approx(a, abs=np.radians(2e-3))
    for name, ref in (("elevator", de), ("aileron", da), ("rudder", dr)):
        assert tr.controls_rad[name] == pytest.approx(ref, abs=np.radians(2e-3)), name
    assert abs(chi / (G * np.tan(mu) / U) - 1) > 0.01  # not the coordinated rate


def test_pull_up_of_a_rigid_aircraft(rigid_conventional):
    """The instant of a 1.5 g pull-up at the bottom: pitch rate gamma_dot = g (n - 1) / U, the
    independent rigid model's angle of attack, thrust and elevator (2e-3 deg, 2e-5)."""
    ac, ra = rigid_conventional
    n = 1.5
    tr = trim(ac, load_factor=n, bank_angle=0.0)
    q = G * (n - 1) / U

    def eqs(p):
        a, T, de = p
        r = ra.residual(a, 0.0, 0.0, 0.0, 0.0, q, U, RHO, _controls(ra, elevator=de), [T]) / SCALE
        return r[[0, 2, 4]]

    a, T, de = _solve(eqs, [0.1, 10.0, 0.0])
    assert tr.path_rate_rad_s == pytest.approx(q, rel=1e-12)
    assert tr.body_rates_rad_s == pytest.approx([0.0, q, 0.0], abs=1e-12)
    assert tr.load_factor == pytest.approx(n, rel=1e-12)
    assert tr.angle_of_attack_rad == pytest.approx(a, abs=np.radians(2e-3))
    assert tr.thrust_N == pytest.approx(T, rel=2e-5)
    assert tr.controls_rad["elevator"] == pytest.approx(de, abs=np.radians(2e-3))


def test_sideslip_of_a_rigid_aircraft(rigid_conventional):
    """Straight flight at 3 deg of sideslip: the bank, aileron and rudder that balance side force,
    roll and yaw, against the independent rigid model (2e-3 deg)."""
    ac, ra = rigid_conventional
    beta = np.radians(3.0)
    tr = trim(ac, sideslip=beta)

    def eqs(p):
        a, mu, T, de, da, dr = p
        return ra.residual(a, beta, 0.0, mu, 0.0, 0.0, U, RHO, _controls(ra, elevator=de, aileron=da, rudder=dr),
                           [T]) / SCALE

    a, mu, T, de, da, dr = _solve(eqs, [0.1, 0.0, 10.0, 0.0, 0.0, 0.0])
    assert tr.sideslip_rad == pytest.approx(beta, abs=1e-15)
    assert tr.bank_angle_rad == pytest.approx(mu, abs=np.radians(2e-3))
    for name, ref in (("elevator", de), ("aileron", da), ("rudder", dr)):
        assert tr.controls_rad[name] == pytest.approx(ref, abs=np.radians(2e-3)), name


def test_pull_up_root_bending_scales_with_n():
    """A stiff flying wing (stiffnesses times 1e3): the root bending moment of a pull-up or
    push-over scales with n.  The lift (normal to the flight path) and the inertia loads of a
    uniform straight wing are both n times the 1 g ones (the pitch rate adds lift uniformly
    along the span), and the flatwise bending carries their component normal to the wing,
    n cos(alpha): M(n) = n cos(alpha_n) / cos(alpha_1) M(1) to 1e-4 (measured 2.4e-5 at n = 2,
    the drag's share D sin(alpha)), for n = 0 (no bending), 0.5, 1.5, 2."""
    ac = _stiff(EX / "flying_wing.toml", 1e3)
    one = trim(ac)
    ref = one.members["wing"].moments[11, 1]  # flatwise, at midspan
    assert abs(ref) > 100.0
    for n in (0.0, 0.5, 1.5, 2.0):
        tr = trim(ac, load_factor=n, bank_angle=0.0)
        expect = n * np.cos(tr.angle_of_attack_rad) / np.cos(one.angle_of_attack_rad) * ref
        assert tr.members["wing"].moments[11, 1] == pytest.approx(expect, abs=1e-4 * abs(ref)), n
    assert abs(n * ref - tr.members["wing"].moments[11, 1]) > 1e-3 * abs(ref)  # the cos(alpha) is seen


# ----------------------------------------------------------------------------- flexible aircraft

def _root_aileron_wing(gj_factor):
    """The flying wing with elevons of examples/flying_wing_elevons.toml, its roll trimmed by
    ailerons on the root elements 9-14 (the pitch flap outboard) so that the roll-balancing
    loads sit inboard, and GJ times ``gj_factor``."""
    d = tomllib.loads((EX / "flying_wing_elevons.toml").read_text())
    base = {k: v for k, v in d["surfaces"][0].items() if k not in ("elements", "control")}
    d["surfaces"] = [dict(base, elements=[1, 8], control="flap"), dict(base, elements=[9, 11], control="aileron"),
                     dict(base, elements=[12, 14], control="aileron", control_gain=-1.0),
                     dict(base, elements=[15, 22], control="flap")]
    d["controls"] = [{"name": "flap", "limits_rad": [-0.5, 0.5]}, {"name": "aileron", "limits_rad": [-0.5, 0.5]}]
    d["flight"]["trim_controls"] = {"pitch": "flap", "roll": "aileron", "yaw": "differential_thrust"}
    d["sections"]["wing"]["GJ_Nm2"] *= gj_factor
    return parse_aircraft(d)


def test_flexible_flying_wing_turn_bends_the_wings_unequally():
    """The flying wing (seed bending stiffness EI2 = 3e5 N m^2, 1.2 m of tip deflection at 1 g,
    torsion stiffened 100 x to isolate the bending) in a zero-sideslip right turn at 1 and 2 deg
    of bank.  Hand check: along the flight path the strips move at U - chi_dot y (y to the
    right), so the lift per length gets the antisymmetric part a y, a = -2 chi_dot L0 / U with L0
    = n W / (2 b); the root ailerons (0 < |y| < d = 9 m) balance its rolling moment with a
    uniform f = -(2/3) a b^3 / d^2.  The antisymmetric bending moment follows by integration and
    the tip deflections by Roark's cantilever cases: w_R - w_L = 2 [11 a b^5 / 120 + f (d^4 / 8 +
    d^3 (b - d) / 6)] / EI2.  Flexbeam's antisymmetric bending moment within 3 % of it at every
    node, the tip difference within 6 % (measured 1.1 % and 3.4 %: the 1.2 m deflection tilts the
    loads); the inner (right) tip is 0.15 m lower than the outer at 1 deg, twice that at 2 deg."""
    ac = _root_aileron_wing(100.0)
    b, EI2, d = 33.0, 3e5, 9.0
    W = G * (0.75 * 66 + 17.75)
    for mu, dz in ((np.radians(1.0), 0.15), (np.radians(2.0), 0.30)):
        tr = trim(ac, bank_angle=mu, sideslip=0.0)
        a = -2 * tr.turn_rate_rad_s * tr.load_factor * W / (2 * b) / U
        f = -(2 / 3) * a * b ** 3 / d ** 2

        def M_hand(s):
            t = np.linspace(s, b, 20001)
            return np.trapezoid((a * t + np.where(t < d, f, 0.0)) * (t - s), t)

        M = tr.members["wing"].moments[:, 1]  # flatwise; node 12 (index 11) is midspan
        k = np.arange(1, 11)
        anti = 0.5 * (M[11 - k] - M[11 + k])  # left minus right, at 3 k m from the root
        hand = np.array([M_hand(3.0 * i) for i in k])
        assert anti == pytest.approx(hand, rel=0.03)
        w_hand = 2 * (11 * a * b ** 5 / 120 + f * (d ** 4 / 8 + d ** 3 * (b - d) / 6)) / EI2
        z = tr.shape.node_pos[:, 2]
        assert z[-1] - z[0] == pytest.approx(w_hand, rel=0.06)
        assert z[-1] - z[0] == pytest.approx(-dz, rel=0.05)


def test_seed_torsion_reverses_the_unequal_bending():
    """With the seed's GJ = 1e4 N m^2 the root ailerons' nose-down moment (Cm_delta = -0.25)
    twists the inner wing: the same 1 deg turn then leaves the inner (right) tip 0.31 m *higher*
    than the outer, the opposite of the torsionally stiff wing's 0.15 m: the roll trim's twist,
    not the airspeed difference, sets the unequal bending of the flexible wing (a value of this
    model, 5 %)."""
    tr = trim(_root_aileron_wing(1.0), bank_angle=np.radians(1.0), sideslip=0.0)
    z = tr.shape.node_pos[:, 2]
    assert z[-1] - z[0] == pytest.approx(0.307, rel=0.05)


def test_sideslip_balances_side_force_roll_and_yaw(conventional):
    """Straight flight at 2 deg of sideslip, flexible aircraft: the residual of the free aircraft
    R(0, x, u) is zero in every equation (side force, rolling and yawing moments included: no
    multiplier is left) to the solver's tolerance, scaled as trim scales it (1e-9)."""
    tr = trim(conventional, sideslip=np.radians(2.0))
    s = tr.system
    r = s.f(tr.x, tr.u)
    _, r_scale = s.scales(tr.u, airspeed=tr.airspeed_m_s)
    assert np.max(np.abs(r) / r_scale) < 1e-9
    assert np.abs(tr.lateral_residual).max() < 1e-9
    assert abs(tr.bank_angle_rad) > np.radians(0.1) and abs(tr.controls_rad["rudder"]) > np.radians(0.5)


def _hold(ac, tr, t_end=10.0):
    """simulate() from the trim: the largest change of any unknown over t_end relative to its
    scale, and the outputs."""
    h = simulate(ac, tr, t_end=t_end, dt=0.02)
    X = np.array(h.states)
    x_scale, _ = tr.system.scales(tr.u, airspeed=tr.airspeed_m_s)
    return float(np.max(np.abs(X - tr.x) / x_scale)), h


@pytest.mark.parametrize("args", [{"bank_angle": 0.1}, {"bank_angle": 0.25, "sideslip": 0.0},
                                  {"load_factor": 1.02}, {"sideslip": np.radians(2.0)}],
                         ids=["coordinated turn", "zero-sideslip turn", "turn by load factor", "sideslip"])
def test_trims_hold_in_simulate(conventional, args):
    """Every steady trim is held by the nonlinear march: over 10 s (dt 0.02 s, BDF2) no unknown
    moves by more than 1e-7 of its scale (measured 1e-11 .. 1e-9); in the turns the heading turns
    at the trim's rate (the slope of the Euler yaw angle, 1e-9 relative) and the load-factor
    output (the magnitude of the specific force) is the trim's normal and lateral load factors'
    (1e-9; the lateral one is zero in a coordinated turn)."""
    tr = trim(conventional, **args)
    drift, h = _hold(conventional, tr)
    assert drift < 1e-7
    o = h.outputs
    if "bank_angle" in args or "load_factor" in args:
        rate = np.polyfit(h.time_s, np.unwrap(o["yaw_rad"]), 1)[0]
        assert rate == pytest.approx(tr.turn_rate_rad_s, rel=1e-9)
        assert o["load_factor"][-1] == pytest.approx(np.hypot(tr.load_factor, tr.lateral_load_factor), rel=1e-9)
        assert (abs(tr.lateral_load_factor) < 1e-12) == ("sideslip" not in args)
        assert o["roll_rad"][-1] == pytest.approx(tr.roll_angle_rad, abs=1e-9)
    assert o["beta_rad"][-1] == pytest.approx(tr.sideslip_rad, abs=1e-9)


def test_flying_wing_turn_of_the_docs_holds_in_simulate():
    """The flexible flying wing with elevons in the 30 deg zero-sideslip turn at 25 m/s of
    docs/maneuvers.md (roll by the elevons, yaw by differential thrust; the tips 1.0 and 1.2 m
    above the root) is held by 10 s of the nonlinear march like the conventional aircraft's trims
    (1e-7 of every unknown's scale, measured 8e-14); the heading turns at the trim's rate (1e-9
    relative)."""
    ac = load_aircraft(EX / "flying_wing_elevons.toml")
    tr = trim(ac, airspeed=25.0, bank_angle=np.radians(30.0), sideslip=0.0)
    assert tr.thrust_per_engine_N[0] > tr.thrust_per_engine_N[1] > 0  # the outer (left) motor pulls harder
    drift, h = _hold(ac, tr)
    assert drift < 1e-7, drift
    rate = np.polyfit(h.time_s, np.unwrap(h.outputs["yaw_rad"]), 1)[0]
    assert rate == pytest.approx(tr.turn_rate_rad_s, rel=1e-9)


def test_turn_by_load_factor_is_the_turn_at_its_bank(conventional):
    """trim(load_factor=n) is trim(bank_angle=arccos(1 / n)) (level flight): same unknowns to 1e-9."""
    n = 1.02
    a = trim(conventional, load_factor=n)
    b = trim(conventional, bank_angle=float(np.arccos(1 / n)))
    assert a.bank_angle_rad == pytest.approx(np.arccos(1 / n), rel=1e-12)
    assert np.max(np.abs(a.x - b.x)) < 1e-9 * np.max(np.abs(b.x))


def test_engine_out_trims_with_rudder_and_aileron():
    """The conventional aircraft with two wing engines (y = +-5 m) and the left one out: the
    right engine's thrust yaws the aircraft left, the rudder and the bank (zero sideslip) or the
    sideslip (wings level) balance it; both hold over 10 s of simulate (1e-7)."""
    txt = (EX / "conventional.toml").read_text()
    old = txt[txt.index("[[engines]]"):txt.index("[aerodynamics]")]
    new = ('[[engines]]\nname = "left"\nmember = "wing"\nposition_m = [0.0, 5.0, 0.0]\ndirection = [1.0, 0.0, 0.0]\n\n'
           '[[engines]]\nname = "right"\nmember = "wing"\nposition_m = [0.0, -5.0, 0.0]\ndirection = [1.0, 0.0, 0.0]\n\n')
    ac = parse_aircraft(tomllib.loads(txt.replace(old, new)))
    level = trim(ac)
    for args in ({"engine_out": "left"}, {"engine_out": "left", "bank_angle": 0.0}):
        tr = trim(ac, **args)
        assert tr.thrust_per_engine_N[0] == 0.0 and tr.thrust_per_engine_N[1] == pytest.approx(tr.thrust_N)
        assert tr.thrust_N == pytest.approx(level.thrust_N, rel=0.1)
        assert tr.controls_rad["rudder"] < -np.radians(0.5)  # trailing edge left: nose left against the engine
        if "bank_angle" in args:
            assert tr.bank_angle_rad == 0.0 and abs(tr.sideslip_rad) > np.radians(0.1)
        else:
            assert tr.sideslip_rad == 0.0 and abs(tr.bank_angle_rad) > np.radians(0.05)
        drift, _ = _hold(ac, tr)
        assert drift < 1e-7


def test_pull_up_is_the_instant_at_the_bottom(conventional):
    """A 1.2 g pull-up cannot be held (the aircraft loops): its trim is the instant at the
    bottom.  Every equation of R(0, x, u) is zero but the carried gravity direction's at the
    reference node, whose rate is d_dot = -Omega x d (the pull-up turns gravity in the body axes
    at the pitch rate): its rows hold Omega x d exactly (the unit-length row 0).  The march from
    it: after 0.2 s the pitch angle has grown by q t (1e-3 relative: q changes at second order) and
    the structure's deformation by less than 1e-3 of its value (tip deflection)."""
    n = 1.2
    tr = trim(conventional, load_factor=n, bank_angle=0.0)
    s = tr.system
    L = s.layout
    r = s.f(tr.x, tr.u)
    _, r_scale = s.scales(tr.u, airspeed=tr.airspeed_m_s)
    root = L.root_eqs()
    other = np.setdiff1d(np.arange(L.n_eq), root)
    assert np.max(np.abs(r[other]) / r_scale[other]) < 1e-9
    *_, V, W, D = L.split(tr.x)
    wxd = np.cross(W[s.root], D[s.root, 0])
    expect = wxd.copy()
    expect[s.norm_row] = 0.0
    assert r[root] == pytest.approx(expect, abs=1e-12)
    assert np.linalg.norm(wxd) == pytest.approx(G * (n - 1) / U, rel=1e-9)  # |Omega| |d|, Omega normal to d
    h = simulate(conventional, tr, t_end=0.2, dt=0.005)
    o = h.outputs
    q = tr.path_rate_rad_s
    assert o["pitch_rad"][-1] - o["pitch_rad"][0] == pytest.approx(q * 0.2, rel=1e-3)
    tip = o["tip_dz_wing_m"]
    assert abs(tip[-1] - tip[0]) < 1e-3 * abs(tip[0])


# ----------------------------------------------------------------------------- trim axes given by the caller

def test_trim_axes_from_the_caller(conventional):
    """``trim(..., trim_controls=...)`` (``flexbeam.with_trim_controls``, the CLI's
    --trim-controls) replaces the file's axes.  The file's own table gives the file's trim (1e-12
    in every unknown).  A roll axis mixing the rudder in (0.2 rad per rad of the axis) reaches the
    same physical trim, a coordinated 0.05 rad turn: the same aileron and rudder deflections
    (1e-9 rad), the rudder the sum of its two axes' parts (1e-12).  With the roll axis alone the
    rudder stays at zero and the turn is held by the aileron and the bank."""
    mu = 0.05
    ref = trim(conventional, bank_angle=mu)
    same = trim(conventional, bank_angle=mu, trim_controls={"pitch": "elevator", "roll": "aileron", "yaw": "rudder"})
    assert np.max(np.abs(same.x - ref.x)) < 1e-12 * np.max(np.abs(ref.x))
    mixed = trim(conventional, bank_angle=mu,
                 trim_controls={"pitch": "elevator", "roll": {"aileron": 1.0, "rudder": 0.2}, "yaw": "rudder"})
    ax = mixed.trim_axes
    assert mixed.controls_rad["aileron"] == pytest.approx(ax["roll"], abs=1e-12)
    assert mixed.controls_rad["rudder"] == pytest.approx(0.2 * ax["roll"] + ax["yaw"], abs=1e-12)
    for c in ("elevator", "aileron", "rudder"):
        assert mixed.controls_rad[c] == pytest.approx(ref.controls_rad[c], abs=1e-9)
    assert mixed.sideslip_rad == pytest.approx(ref.sideslip_rad, abs=1e-9)
    assert abs(ax["yaw"] - ref.trim_axes["yaw"]) > 1e-3 * abs(ref.trim_axes["yaw"])  # the axes did change
    one = trim(conventional, bank_angle=mu, trim_controls={"pitch": "elevator", "roll": "aileron"})
    assert set(one.trim_axes) == {"pitch", "roll"} and one.controls_rad["rudder"] == 0.0
    assert np.max(np.abs(one.lateral_residual)) < 1e-8
    assert one.turn_rate_rad_s == pytest.approx(G * np.tan(mu) / U, rel=1e-9)


def test_trim_axes_from_the_caller_are_checked(conventional):
    """An unknown control or a malformed value is a ConfigError naming the key; trim_controls
    with a System (whose data hold the file's axes) is refused with the way out."""
    import flexbeam as fb

    with pytest.raises(ConfigError) as err:
        trim(conventional, trim_controls={"pitch": "elevator", "roll": "flaperon"})
    assert "flaperon" in str(err.value) and err.value.key.startswith("flight.trim_controls")
    with pytest.raises(ConfigError) as err:
        fb.with_trim_controls(conventional, {"roll": "aileron"}, source="command line")
    assert "pitch" in str(err.value) and err.value.source == "command line"
    with pytest.raises(ConfigError) as err:
        trim(fb.System.of(conventional), trim_controls=["elevator"])
    assert "with_trim_controls" in str(err.value)


# ----------------------------------------------------------------------------- what cannot be trimmed

def test_flying_wing_without_lateral_controls_refuses_turns():
    """The seed's flying wing (one full-span flap, one motor at midspan) trims pull-ups and
    push-overs but cannot trim a turn or a sideslip: a ConfigError that names the missing axes."""
    ac = load_aircraft(EX / "flying_wing.toml")
    assert trim(ac, load_factor=1.3, bank_angle=0.0).load_factor == pytest.approx(1.3)
    for args in ({"bank_angle": 0.1}, {"load_factor": 1.05}, {"sideslip": 0.02}):
        with pytest.raises(ConfigError) as err:
            trim(ac, **args)
        assert err.value.key == "flight.trim_controls"
        assert "roll" in str(err.value) or "yaw" in str(err.value)


@pytest.mark.parametrize("args, key", [({"bank_angle": 0.1, "load_factor": 1.2}, "load_factor"),
                                       ({"load_factor": 1.2, "sideslip": 0.0}, "sideslip"),
                                       ({"bank_angle": 2.0}, "bank_angle"),
                                       ({"load_factor": 0.9}, "load_factor"),
                                       ({"engine_out": "nope"}, "engine_out"),
                                       ({"engine_out": "motor"}, "engine_out")])
def test_maneuver_arguments_are_checked(conventional, args, key):
    """Over-determined, out-of-range or unknown maneuver arguments are ConfigErrors naming the
    argument (a turn needs n >= 1; a 0.9 g push-over needs bank_angle = 0; the only engine out
    leaves nothing to hold the airspeed)."""
    with pytest.raises(ConfigError) as err:
        trim(conventional, **args)
    assert err.value.key == key


# ----------------------------------------------------------------------------- linear models about maneuvers

def _labelled_as_in_level(st, level, rel):
    """The five flight-dynamic roots once each in ``st`` and ``level``, within ``rel`` of the level ones."""
    for name in ("spiral", "Dutch roll", "phugoid", "short period", "roll"):
        a, b = st.find(name), level.find(name)
        assert len(a) == 1 and len(b) == 1, name
        assert abs(a[0].eigenvalue - b[0].eigenvalue) < rel * abs(b[0].eigenvalue), name


def _extra_poles(lm, eigenvalues):
    """The linear model's poles below 19 rad/s that are not stability's ``eigenvalues`` (upper
    half-plane) or their conjugates to 1e-7 relative."""
    ref = np.concatenate([eigenvalues, np.conj(eigenvalues[np.abs(eigenvalues.imag) > 0])])
    return [l for l in lm.poles[np.abs(lm.poles) < 19.0] if np.min(np.abs(ref - l)) > 1e-7 * (1 + abs(l))]


def test_stability_and_linear_model_about_a_turn(conventional):
    """About the coordinated 0.1 rad turn: stability labels the flight-dynamic roots as in level
    flight (spiral, Dutch roll, phugoid, short period, roll), each within 15 % of its level value
    (the turn couples them: measured at most 10.2 %, the spiral); the linear model's poles are the
    stability eigenvalues (1e-7 relative, below 20 rad/s), with the gravity vector alone and
    with the three inertial axes (yaw output: the heading is then a state that turns with the
    aircraft, a zero root); the python-control export has the named inputs and outputs."""
    from flexbeam.analysis.stability import stability
    from flexbeam.linear.linearize import linearize

    tr = trim(conventional, bank_angle=0.1)
    st = stability(conventional, tr, method="dense", max_frequency=20.0)
    _labelled_as_in_level(st, stability(conventional, trim(conventional)), 0.15)
    for outputs in (None, ["roll_rad", "yaw_rad", "r_rad_s", "beta_rad", "load_factor"]):
        lm = linearize(conventional, tr, outputs=outputs)
        # (with the inertial axes the system also carries the gust-lag states: its own stability)
        ref = st.eigenvalues if lm.trim is tr else \
            stability(lm.trim.system, lm.trim, method="dense", max_frequency=20.0).eigenvalues
        extra = _extra_poles(lm, ref)
        assert all(abs(l) < 1e-8 for l in extra) and len(extra) <= 2  # altitude, heading
        labels = [lab for _, lab in lm.describe_poles(1.0)]
        assert {"spiral", "Dutch roll", "phugoid"} <= set(labels)
        sys_ = lm.to_statespace()
        assert "aileron_rad" in sys_.input_labels and "rudder_rad" in sys_.input_labels
        assert sys_.output_labels[:2] == (outputs or list(lm.output_names))[:2]


@pytest.mark.parametrize("args", [{"sideslip": 0.03}, {"bank_angle": 0.1, "sideslip": 0.0}],
                         ids=["sideslip", "zero-sideslip turn"])
def test_stability_and_linear_model_about_other_steady_trims(conventional, args):
    """About a 0.03 rad sideslip and a zero-sideslip 0.1 rad turn (equilibria: the rates are
    steady in the body axes): the five flight-dynamic roots are labelled once each and within
    25 % of the level ones (measured: 0.24 % in the sideslip; in the turn 21 % for the slow spiral,
    0.0230 against 0.0190 1/s, below 2 % for the others), and the linear model's poles are
    stability's (1e-7 relative below 19 rad/s) but the altitude's zero root."""
    from flexbeam.analysis.stability import stability
    from flexbeam.linear.linearize import linearize

    tr = trim(conventional, **args)
    st = stability(conventional, tr, method="dense", max_frequency=20.0)
    _labelled_as_in_level(st, stability(conventional, trim(conventional)), 0.25)
    extra = _extra_poles(linearize(conventional, tr), st.eigenvalues)
    assert len(extra) <= 1 and all(abs(l) < 1e-8 for l in extra)


def test_linear_model_about_a_turn_matches_nonlinear_responses(conventional):
    """A 0.05 deg aileron step about the coordinated turn: the odd part of the nonlinear
    responses, (y(+u) - y(-u)) / 2, against the linear model's over 4 s (BDF2, dt 5 ms): roll
    angle and sideslip within 1 % of their peaks, the yaw rate within 4 % (measured 2.9 %: the
    reference node's rate carries the wing's chordwise vibration, which dt = 5 ms does not
    resolve, as the level-flight test of tests/verification/test_linearize.py says)."""
    from flexbeam.linear.linearize import linearize

    tr = trim(conventional, bank_angle=0.1)
    names = ["roll_rad", "r_rad_s", "beta_rad"]
    lm = linearize(conventional, tr, outputs=names)
    da = np.radians(0.05)
    a0 = tr.controls_rad["aileron"]
    hp = simulate(conventional, tr, t_end=4.0, dt=0.005, inputs={"aileron_rad": a0 + da})
    hm = simulate(conventional, tr, t_end=4.0, dt=0.005, inputs={"aileron_rad": a0 - da})
    r = lm.response(hp.time_s, {"aileron_rad": da})
    for k in names:
        odd = 0.5 * (hp.outputs[k] - hm.outputs[k])
        lin = r[k]  # (deviations from the trim)
        peak = np.max(np.abs(odd))
        assert peak > 0
        assert np.max(np.abs(lin - odd)) < (0.04 if k == "r_rad_s" else 0.01) * peak, k


def test_linear_model_about_a_pull_up_is_the_instant():
    """About the instant of a 1.2 g pull-up (not an equilibrium: gravity turns in the body axes)
    the linear model is the frozen one, its attitude states measured from the turning reference;
    stability's roots are the same (1e-7): the rates of the carried directions enter both."""
    from flexbeam.analysis.stability import stability
    from flexbeam.linear.linearize import linearize

    ac = load_aircraft(EX / "conventional.toml")
    tr = trim(ac, load_factor=1.2, bank_angle=0.0)
    assert np.any(tr.rates() != 0)
    st = stability(ac, tr, method="dense", max_frequency=20.0)
    extra = _extra_poles(linearize(ac, tr), st.eigenvalues)
    assert len(extra) <= 1 and all(abs(l) < 1e-8 for l in extra)


def test_the_angle_limits_are_the_fmus_declared_range():
    """The trim accepts a bank angle or sideslip of exactly +-80 deg (the FMU's declared min and
    max of trim_bank_angle_rad and trim_sideslip_rad) and refuses the next double beyond."""
    from flexbeam.analysis.maneuver import maneuver_for

    lim = np.radians(80.0)
    for key in ("bank_angle", "sideslip"):
        for v in (lim, -lim):
            maneuver_for(**{key: v})
        with pytest.raises(ConfigError) as err:
            maneuver_for(**{key: np.nextafter(lim, 2.0)})
        assert err.value.key == key
