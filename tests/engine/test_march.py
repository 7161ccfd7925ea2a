"""The compiled stepper (fmu_src/engine/march.c through flexbeam.engine.march.CompiledMarch)
against the Python one (flexbeam.timedomain.integrate.Stepper) it ports.

Both make the same decisions (BDF1/BDF2 choice, predictor, factor reuse and refresh, halving)
on the same residual and Jacobian values; only the sparse LU differs (band LU here, SuperLU
there), so the states agree to rounding amplified by the Newton iteration -- asserted at 1e-10
of each unknown's typical magnitude (System.scales), far below the Newton tolerance 1e-6 -- and
the work counters (steps, iterations, factorisations, Jacobians, rejections) are equal.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import flexbeam as fb
from flexbeam.engine.build import CompilerNotFound
from flexbeam.system import kernels
from flexbeam.timedomain.integrate import IntegrationError, Stepper, matrix_to_quat

try:
    from march_binding import CompiledMarch, engine_library

    engine_library()
except (CompilerNotFound, RuntimeError) as exc:  # pragma: no cover - no compiler on this machine
    pytest.skip(f"the C engine cannot be built here: {exc}", allow_module_level=True)

EX = Path(__file__).resolve().parents[2] / "examples"
TOL_X = 1e-10  # states, relative to x_scale
TOL_Q = 1e-12  # quaternion components; position relative to max(1 m, |position|)


@pytest.fixture(scope="module")
def wing():
    tr = fb.trim(fb.load_aircraft(EX / "flying_wing.toml"), tol=1e-12)
    return tr, tr.attitude()  # as flexbeam.simulate


@pytest.fixture(scope="module")
def hale():
    sr = fb.solve_static(fb.load_aircraft(EX / "hale_wing.toml"))
    return sr


def _schedule(u0, flap_col, n=200):
    """(u, dt, restart) per step: a flap step at once (restart), a second at step 100
    (restart), then steps of changing size: halved (BDF2 ratio 0.5), doubled, a jump of x10
    (beyond 1 + sqrt(2): Euler) and back."""
    out = []
    for i in range(n):
        u = u0.copy()
        u[flap_col] += 0.02 if i < 100 else -0.01
        out.append((u, 0.01, i in (0, 100)))
    u = out[-1][0]
    for dt in (0.005, 0.005, 0.01, 0.02, 0.002, 0.02, 0.01):
        out.append((u, dt, False))
    return out


def _compare(py, nat, a, b, schedule):
    worst = worst_q = 0.0
    for u, dt, restart in schedule:
        a = py.step(a, u, dt, restart=restart)
        b = nat.step(b, u, dt, restart=restart)
        assert b.t == a.t and b.dt_prev == a.dt_prev and (b.x_prev is None) == (a.x_prev is None)
        worst = max(worst, float(np.max(np.abs(a.x - b.x) / py.x_scale)))
        worst_q = max(worst_q, float(np.max(np.abs(a.quaternion - b.quaternion))),
                      float(np.max(np.abs(a.position - b.position))) / max(1.0, float(np.linalg.norm(a.position))))
        np.testing.assert_array_equal(a.u, b.u)
    assert worst < TOL_X, worst
    assert worst_q < TOL_Q, worst_q
    # xdot = a x + c multiplies the state difference by a ~ 2 / dt
    assert float(np.max(np.abs(a.xdot - b.xdot) / py.x_scale)) < TOL_X * 2 / 0.002
    ps, ns = py.stats, nat.stats
    assert (ps.steps, ps.iterations, ps.factorizations, ps.jacobians, ps.rejected) == \
        (ns.steps, ns.iterations, ns.factorizations, ns.jacobians, ns.rejected)
    return a, b


@pytest.mark.parametrize("method", ["bdf2", "trapezoid"])
def test_flying_wing_flap_steps_match_the_python_stepper(wing, method):
    tr, attitude = wing
    s = tr.system
    py, nat = Stepper(s, method=method, engine="python"), CompiledMarch(s, method=method)
    a = py.initial_state(tr.x, tr.u, attitude=attitude)
    b = nat.initial_state(tr.x, tr.u, attitude=attitude)
    a, _ = _compare(py, nat, a, b, _schedule(tr.u, s.layout.u_controls.start))
    assert np.max(np.abs(a.x - tr.x) / py.x_scale) > 1e-3  # the flap moved the aircraft
    assert abs(a.position[0]) > 30.0  # and it flew on (m)


@pytest.mark.parametrize("method", ["bdf2", "trapezoid"])
def test_clamped_hale_wing_gust_tunnel_matches_the_python_stepper(hale, method):
    """Clamped (no projection of the attitude), three carried axes, a wind change at once
    (the E(u) cache is refreshed)."""
    sr = hale
    s = sr.system
    L = s.layout
    py, nat = Stepper(s, method=method, engine="python"), CompiledMarch(s, method=method)
    a, b = py.initial_state(sr.x, sr.u), nat.initial_state(sr.x, sr.u)
    u = sr.u.copy()
    u[L.u_wind] = [-30.0, 0.0, 1.0]
    a, _ = _compare(py, nat, a, b, [(u, 0.01, i == 0) for i in range(220)])
    assert np.max(np.abs(a.x - sr.x) / py.x_scale) > 0.1  # a real transient


def test_free_flight_with_inertial_axes_through_wind_matches(wing):
    """A free aircraft carrying the three inertial axes (the attitude is the polar factor of
    the carried axes at every step) flying through a smooth vertical wind (E(u) changes)."""
    tr0, _ = wing
    tr = fb.trim(fb.System(tr0.system.aircraft, inertial_axes=True), tol=1e-12)
    s = tr.system
    assert s.directions.n_dir == 3 and not s.clamped
    py, nat = Stepper(s, engine="python"), CompiledMarch(s)
    sched = []
    for i in range(200):
        u = tr.u.copy()
        u[s.layout.u_wind] = [0.0, 0.0, -np.sin(0.05 * i) ** 2]
        sched.append((u, 0.01, False))
    _compare(py, nat, py.initial_state(tr.x, tr.u), nat.initial_state(tr.x, tr.u), sched)


def test_python_dae_scatter_keeps_dropped_zeros_in_place(wing):
    """scipy drops explicit zeros in sums (E0 + apparent mass); the scatter into the fixed
    pattern must give the same values either way."""
    import ctypes as C

    from march_binding import PythonDAE

    tr, _ = wing
    dae = PythonDAE(tr.system)
    M = tr.system.jacobian(np.zeros_like(tr.x), tr.x, tr.u)
    pruned = M.copy()
    pruned.data[::7] = 0.0
    full = pruned.copy()
    pruned.eliminate_zeros()
    assert pruned.nnz < full.nnz
    out = [(C.c_double * len(dae.indices))() for _ in range(2)]
    dae._scatter(full, C.cast(out[0], C.POINTER(C.c_double)))
    dae._scatter(pruned, C.cast(out[1], C.POINTER(C.c_double)))
    a, b = np.frombuffer(out[0]), np.frombuffer(out[1])
    assert np.array_equal(a, b)
    import scipy.sparse as sp

    rebuilt = sp.csc_matrix((a, dae.indices, dae.indptr), shape=M.shape)
    assert abs(rebuilt - full).max() == 0.0


def test_failing_step_halves_then_raises_the_same_error(wing):
    """An absurd thrust (1e7 N on a 20 m/s flying wing): six halvings, then IntegrationError
    with the same time, step and message as the Python stepper; the state is untouched."""
    tr, _ = wing
    s = tr.system
    u = tr.u.copy()
    u[s.layout.u_thrust] = 1e7
    errors = []
    for stp in (Stepper(s, engine="python"), CompiledMarch(s)):
        st = stp.initial_state(tr.x, tr.u)
        x0 = st.x.copy()
        with pytest.raises(IntegrationError) as err:
            stp.step(st, u, 1.0)
        np.testing.assert_array_equal(st.x, x0)
        errors.append((err.value, stp.stats))
    (pe, ps), (ne, ns) = errors
    assert "failed after 6 halvings" in str(ne) and "scaled Newton step" in str(ne)
    assert str(ne) == str(pe) and ne.time == pe.time and ne.dt == pe.dt == 1.0 / 64
    assert ne.residual == pytest.approx(pe.residual, rel=1e-6)  # a diverging iterate
    assert ns.rejected == ps.rejected == 7 and ns.iterations == ps.iterations


def test_non_finite_inputs_and_bad_steps_are_refused(wing):
    tr, _ = wing
    s = tr.system
    nat = CompiledMarch(s)
    st = nat.initial_state(tr.x, tr.u)
    u = tr.u.copy()
    u[s.layout.u_density] = np.nan
    with pytest.raises(IntegrationError, match="inputs are not finite at t = 0 s") as err:
        nat.step(st, u, 0.01)
    assert err.value.time == 0.0
    for dt in (0.0, -0.01, np.inf):
        with pytest.raises(IntegrationError, match="must be positive and finite"):
            nat.step(st, tr.u, dt)
    # the stepper is still usable, and the refused calls did not count as work
    st = nat.step(st, tr.u, 0.01)
    assert np.all(np.isfinite(st.x)) and nat.stats.steps == 1 and nat.stats.rejected == 0


def test_save_restore_continues_bit_identically(wing):
    """Save after 40 steps, march 30 more with input changes; restore (into the same stepper,
    and into a fresh one whose caches differ) and march the same 30: identical bits."""
    tr, attitude = wing
    s = tr.system
    flap = s.layout.u_controls.start
    sched = _schedule(tr.u, flap, n=200)
    nat = CompiledMarch(s)
    st = nat.initial_state(tr.x, tr.u, attitude=attitude)
    for u, dt, r in sched[:40]:
        st = nat.step(st, u, dt, r)
    saved = nat.save()

    def run(stp, st):
        out = []
        for k, (u, dt, r) in enumerate(sched[95:125]):  # includes the restart at step 100
            u = u.copy()
            u[s.layout.u_density] *= 1.0 + 0.01 * (k % 3)  # E(u) changes too
            st = stp.step(st, u, dt, r)
            out.append(np.concatenate([[st.t], st.x, st.xdot, st.position, st.quaternion]))
        return np.array(out)

    first = run(nat, st)
    st2 = nat.restore(saved)
    np.testing.assert_array_equal(st2.x, st.x)
    again = run(nat, st2)
    assert np.array_equal(first, again)
    other = CompiledMarch(s)
    junk = other.initial_state(tr.x, tr.u)
    u = tr.u.copy()
    u[s.layout.u_density] *= 1.1
    u[flap] += 0.01
    other.step(junk, u, 0.02, True)  # a different factor and E in its caches
    third = run(other, other.restore(saved))
    assert np.array_equal(first, third)
    # without the caches (a plain MarchState into a fresh stepper) the run differs in the last
    # digits (the modified-Newton factor is another one): what restore() carries matters
    plain = run(CompiledMarch(s), st.copy())
    assert np.max(np.abs(plain[:, 1:1 + s.layout.n_x] - first[:, 1:1 + s.layout.n_x]) / nat.x_scale) < 1e-5
    assert not np.array_equal(plain, first)


def test_restore_refuses_a_foreign_buffer(wing):
    tr, _ = wing
    nat = CompiledMarch(tr.system)
    st = nat.step(nat.initial_state(tr.x, tr.u), tr.u, 0.01)
    buf = nat.save()
    for bad in (buf[:-1], np.concatenate([[1.0], buf[1:]]), np.where(np.arange(len(buf)) == 10, np.nan, buf)):
        with pytest.raises(ValueError, match="unreadable"):
            nat.restore(bad)
    assert st.t == 0.01


def test_callback_exception_propagates(wing):
    tr, _ = wing
    nat = CompiledMarch(tr.system)

    def boom(x, u):
        raise KeyError("from the model")

    nat.python_dae.s = type("Broken", (), {"f": staticmethod(boom), "jacobian": tr.system.jacobian,
                                           "rate_jacobian": tr.system.rate_jacobian})()
    with pytest.raises(KeyError, match="from the model"):
        nat.step(nat.initial_state(tr.x, tr.u), tr.u, 0.01)


@pytest.mark.parametrize("nd", [0, 1, 3])
@pytest.mark.parametrize("w", [0.0, 0.5])
def test_kinematics_matches_the_kernel(rng, nd, w):
    """fb_kinematics_step against flexbeam.system.kernels.kinematics_step on random rates and
    directions (slightly off a rotation, as integrated directions are)."""
    import ctypes as C

    import scipy.spatial.transform as sst

    from march_binding import Kinematics

    lib = engine_library()
    for trial in range(10):
        q0 = matrix_to_quat(sst.Rotation.from_rotvec(rng.normal(size=3)).as_matrix())
        pos0, V0, W0, V1, W1 = (rng.normal(size=3) for _ in range(5))
        axes = np.eye(3) if nd == 3 else (np.array([[0.0, 0.0, -1.0]]) if nd == 1 else np.zeros((0, 3)))
        D = axes @ sst.Rotation.from_rotvec(rng.normal(size=3)).as_matrix() + 1e-4 * rng.normal(size=(nd, 3))
        project = trial % 2 == 0
        pos, q = kernels.kinematics_step(q0, pos0, V0, W0, V1, W1, 0.02, w, D, axes, project)
        x0 = np.concatenate([V0, W0, np.zeros(3 * nd)])
        x1 = np.concatenate([V1, W1, D.ravel()])
        k = Kinematics()
        k.v_col[:], k.w_col[:], k.n_dir, k.project = [0, 1, 2], [3, 4, 5], nd, int(project)
        k.d_col[:3 * nd] = list(range(6, 6 + 3 * nd))
        k.axes[:3 * nd] = axes.ravel().tolist()
        qc, pc = np.zeros(4), np.zeros(3)
        dp = C.POINTER(C.c_double)
        rc = lib.fb_kinematics_step(C.byref(k), q0.ctypes.data_as(dp), pos0.ctypes.data_as(dp),
                                    x0.ctypes.data_as(dp), x1.ctypes.data_as(dp), 0.02, w,
                                    qc.ctypes.data_as(dp), pc.ctypes.data_as(dp))
        assert rc == 0
        np.testing.assert_allclose(qc, q, rtol=0, atol=1e-13)
        np.testing.assert_allclose(pc, pos, rtol=0, atol=1e-13)
