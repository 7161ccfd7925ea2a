"""The compiled pencil factorisations and local root searches (fmu_src/engine/pencil.c) against
the reference: scipy's SuperLU and the numpy search of flexbeam.analysis.flutter_track.

- factor and solve: (J - s M) x = b for real and complex shifts equal to SuperLU's solution to
  1e-10 (relative; the pencils' condition numbers are ~1e4), backward error below 1e-14;
- the refactorisation on a held pivot order, and its fallback to a new pivot search when a
  pivot falls below the threshold (a 2 x 2 pencil whose pivot must move);
- det sign equal to numpy's slogdet at real shifts (divergence detection rests on it);
- the local search (factor, Arnoldi with the early stop, Ritz pairs from the compiled
  Hessenberg QR, backward errors) equal to the numpy search: every pair converged in the
  reference is converged in the engine, its root equal to 1e-9 relative and its vector's MAC
  above 1 - 1e-9, on the HALE and Goland wings about roots of their dense spectra;
- flutter sweeps (HALE, Goland, hump wing) with the engine equal to the reference path: flutter
  and divergence speeds to 1e-9 relative, the branches and their roots to 1e-8 relative of their
  modulus.
- the C code under AddressSanitizer and UBSan with -Werror (tests/engine/pencil_check.c).
"""
from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

import flexbeam as fb
from flexbeam.analysis import flutter as F
from flexbeam.analysis import flutter_track as FT
from flexbeam.engine import build
from flexbeam.engine.system import System

import pencil_binding as PB  # tests/engine: the test-only calls

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
CASES = {"hale": ROOT / "examples" / "hale_wing.toml", "goland": ROOT / "examples" / "goland_wing.toml",
         "hump": ROOT / "tests" / "data" / "hump_wing.toml"}
FLAGS = ("-std=c99", "-pedantic", "-O1", "-g", "-fno-omit-frame-pointer", "-Wall", "-Wextra", "-Werror",
         "-fsanitize=address,undefined,float-cast-overflow", "-fno-sanitize-recover=all")


@pytest.fixture(scope="module", autouse=True)
def engine():
    try:
        build.library(extra=("-Werror",))
    except build.CompilerNotFound as exc:
        pytest.skip(str(exc))


def pencil_of(name: str, U: float):
    """The reduced flutter pencil of a wing at airspeed U (m/s), as flutter() prepares it."""
    ac = fb.load_aircraft(CASES[name])
    system = System.of(ac)
    sw = F._Sweep(system, system.default_inputs(), ac.flight.density, "undeformed")
    x, u, J, M = sw.linearise(U, system.initial_state())
    xs, rs = system.scales(u)
    Jr, Mr = sw.pencil(J, M)
    return sw, sw.prepared(Jr, Mr, (xs[sw.keep_x], rs[sw.keep_r]), reduced=True), (Jr, Mr)


@pytest.fixture(scope="module")
def hale():
    return pencil_of("hale", 30.0)


@pytest.mark.parametrize("shift", [10.0, 0.0, -3.3, 10 + 20j, 50j, -5 + 90j])
def test_factor_and_solve_equal_superlu(hale, shift):
    _sw, p, (Jr, Mr) = hale
    lu = p.engine_lu()
    rng = np.random.default_rng(1)
    b = rng.standard_normal(p.n) + 1j * rng.standard_normal(p.n)
    A = (Jr - shift * Mr).tocsc()
    lu.factor(p.Jd, p.Md, shift)
    x = PB.solve(lu, b)
    ref = spla.spsolve(A.astype(complex), b)
    assert np.linalg.norm(x - ref) <= 1e-10 * np.linalg.norm(ref)
    backward = np.linalg.norm(A @ x - b) / (spla.norm(A) * np.linalg.norm(x))
    assert backward < 1e-14
    if shift == 0:  # (SuperLU drops the entries of M that are zero then; this LU keeps the pattern)
        return
    # the factor is as sparse as SuperLU's on the same column order (no fill blow-up)
    slu = spla.splu(sp.csc_matrix((p.Jd - shift * p.Md, p.indices, p.indptr), shape=(p.n, p.n)),
                    permc_spec="NATURAL")
    assert PB.fill(lu) <= 1.2 * (slu.L.nnz + slu.U.nnz)


def test_a_real_shift_stays_real(hale):
    _sw, p, (Jr, Mr) = hale
    lu = p.engine_lu()
    lu.factor(p.Jd, p.Md, 7.0)
    x = PB.solve(lu, np.random.default_rng(2).standard_normal(p.n))
    assert np.all(x.imag == 0.0)
    assert np.allclose(x.real, spla.spsolve((Jr - 7.0 * Mr).tocsc(), np.random.default_rng(2).standard_normal(p.n)),
                       rtol=1e-10, atol=1e-10 * np.abs(x).max())


def test_refactorisation_and_its_fallback_to_a_pivot_search():
    from flexbeam.engine.pencil import PencilLU

    # A(s) = J - s M with column 0 = [1 - s, -s]: at s = 0 row 0 pivots; at s = 0.5 it still may
    # (|0.5| >= 0.1 |-0.5|); at s = 1 its entry is 0 and the pivot must move to row 1
    indptr, indices, perm = [0, 2, 4], [0, 1, 0, 1], [0, 1]
    Jd = np.array([1.0, 0.0, 2.0, 3.0])
    Md = np.array([1.0, 1.0, 0.0, 0.0])
    lu = PencilLU(indptr, indices, perm, slots=1)
    b = np.array([1.0, 2.0])
    counts = []
    for s in (0.0, 0.5, 1.0, 1.2):
        lu.factor(Jd, Md, s)
        A = np.array([[1.0 - s, 2.0], [-s, 3.0]])
        assert np.allclose(PB.solve(lu, b).real, np.linalg.solve(A, b), rtol=1e-14)
        assert lu.det_sign == int(np.sign(np.linalg.det(A)))
        counts.append(PB.counts(lu))
    assert counts == [(1, 0), (1, 1), (2, 1), (2, 2)]


def test_slots_keep_the_orders_of_distinct_shift_regions(hale):
    """Shifts cycling through three regions of the HALE pencil (as a sweep following three roots
    does): every solve is right, and most factorisations reuse a kept order (a region may take
    over another's slot when that order suits it too, so a few more searches can follow)."""
    from flexbeam.engine.pencil import PencilLU

    _sw, p, (Jr, Mr) = hale
    b = np.random.default_rng(4).standard_normal(p.n) + 0j
    regions = (-3.3, 9.0 + 20j, -0.5 + 90j)
    searches = {}
    for slots in (1, 3):
        lu = PencilLU(p.indptr, p.indices, p.perm, slots=slots)
        for k in range(4):
            for s0 in regions:
                s = s0 * (1 + 1e-3 * k)
                lu.factor(p.Jd, p.Md, s)
                A = (Jr - s * Mr).tocsc().astype(complex)
                x = PB.solve(lu, b)
                assert np.linalg.norm(A @ x - b) <= 1e-13 * spla.norm(A) * np.linalg.norm(x)
        full, refactored = PB.counts(lu)
        assert full + refactored == 12
        searches[slots] = full
    assert searches[3] <= 4 and searches[3] < searches[1]  # (measured: 3 against 8)


@pytest.mark.parametrize("shift", [0.0, 2.5, -4.0, 30.0])
def test_det_sign_equals_numpy(hale, shift):
    _sw, p, (Jr, Mr) = hale
    lu = p.engine_lu()
    lu.factor(p.Jd, p.Md, shift)
    sign, _ = np.linalg.slogdet((Jr - shift * Mr).toarray())
    assert lu.det_sign == int(sign)
    lu.factor(p.Jd, p.Md, shift + 1j)
    assert lu.det_sign == 0  # a complex shift has no sign


def test_capacity_grows_when_the_fill_needs_it(hale):
    from flexbeam.engine.pencil import PencilLU

    _sw, p, (Jr, Mr) = hale
    lu = PencilLU(p.indptr, p.indices, p.perm, capacity=len(p.indices) + p.n)  # the least allowed
    lu.factor(p.Jd, p.Md, 3.0 + 4j)
    assert lu.capacity > len(p.indices) + p.n
    b = np.ones(p.n, complex)
    assert np.allclose(PB.solve(lu, b), spla.spsolve((Jr - (3.0 + 4j) * Mr).tocsc().astype(complex), b), rtol=1e-10)


def test_bad_input_is_refused():
    from flexbeam.engine.pencil import PencilLU, SingularPencil

    with pytest.raises(ValueError, match="not strictly increasing"):
        PencilLU([0, 2, 3], [1, 0, 1], [0, 1])
    with pytest.raises(ValueError, match="not a permutation"):
        PencilLU([0, 1, 2], [0, 1], [0, 0])
    lu = PencilLU([0, 1, 2], [0, 1], [0, 1])
    with pytest.raises(SingularPencil):
        lu.factor(np.array([1.0, 0.0]), np.array([0.0, 0.0]), 0.0)
    with pytest.raises(ValueError, match="not finite"):
        lu.factor(np.array([1.0, np.nan]), np.array([0.0, 0.0]), 0.0)
    with pytest.raises(RuntimeError, match="no factor"):
        PB.solve(lu, np.ones(2))
    with pytest.raises(ValueError, match="expected 2 values"):
        lu.factor(np.ones(3), np.ones(2), 0.0)
    with pytest.raises(ValueError, match="a vector of 2"):
        PB.solve(lu, np.ones(3))


def test_residual_equals_the_reference(hale):
    _sw, p, _m = hale
    lu = p.engine_lu()
    rng = np.random.default_rng(5)
    lam = np.array([-1.0 + 20j, -3.3])
    X = rng.standard_normal((p.n, 2)) + 1j * rng.standard_normal((p.n, 2))
    got = PB.residual(lu, p.Jd, p.Md, p.x_scale, p.r_scale, p.norms, lam, X)
    assert np.allclose(got, p.residual(lam, X), rtol=1e-12)


def _searches(name: str, U: float, n: int):
    """(pencil, shift, v0, target) about n roots of the dense spectrum below 2 R, shifted by
    1e-3 of their modulus (a prediction's error), from random start vectors (fixed seed)."""
    sw, p, (Jr, Mr) = pencil_of(name, U)
    lam = F._finite_roots(Jr, Mr, 1.0)
    lam = lam[(lam.imag >= 0) & (np.abs(lam) > 1e-6)]
    lam = lam[np.argsort(np.abs(lam))]
    osc = np.abs(lam.imag) > 1e-6 * np.abs(lam)
    lam = np.concatenate([lam[~osc][:n // 2], lam[osc][:n - n // 2]])  # real and complex roots
    rng = np.random.default_rng(3)
    out = []
    for l in lam:
        guess = l * (1 + 1e-3) + 1e-3
        real = abs(l.imag) <= 1e-9 * abs(l)
        v0 = rng.standard_normal(p.n) if real else rng.standard_normal(p.n) + 1j * rng.standard_normal(p.n)
        out.append((p, guess.real if real else guess, v0, guess))
    return out


@pytest.mark.parametrize("name", ["hale", "goland"])
@pytest.mark.parametrize("with_target", [True, False])
def test_search_equals_the_numpy_search(name, with_target, monkeypatch):
    converged = 0
    for p, shift, v0, target in _searches(name, 30.0 if name == "hale" else 150.0, 12):
        got = FT.local_roots(p, shift, v0, target=target if with_target else None)
        monkeypatch.setattr(FT, "ENGINE", False)
        ref = FT.local_roots(p, shift, v0, target=target if with_target else None)
        monkeypatch.setattr(FT, "ENGINE", True)
        lam_g, vec_g, res_g = got
        lam_r, vec_r, res_r = ref
        assert len(lam_g) == len(lam_r)
        if np.isrealobj(v0) and np.isreal(shift):
            assert np.all(lam_g.imag[np.abs(lam_r.imag) == 0] == 0)
        for j in np.flatnonzero(res_r < FT.LOCAL_RESIDUAL):
            k = int(np.argmin(np.abs(lam_g - lam_r[j])))
            assert abs(lam_g[k] - lam_r[j]) <= 1e-9 * max(1.0, abs(lam_r[j]))
            assert res_g[k] < FT.LOCAL_RESIDUAL
            sc = p.x_scale[:, None]
            assert FT.mac(vec_r[:, j:j + 1] / sc, vec_g[:, k:k + 1] / sc)[0, 0] > 1 - 1e-9
        assert np.sum(res_g < FT.LOCAL_RESIDUAL) == np.sum(res_r < FT.LOCAL_RESIDUAL)
        converged += bool(np.any(res_r < FT.LOCAL_RESIDUAL))
    assert converged >= 8  # (a random start vector converges in ten steps or not, alike in both)


@pytest.mark.parametrize("name,speeds", [("hale", np.linspace(20, 45, 26)), ("goland", np.linspace(100, 180, 17)),
                                         ("hump", np.linspace(20, 60, 41))])
def test_flutter_with_the_engine_equals_the_reference(name, speeds, monkeypatch):
    ac = fb.load_aircraft(CASES[name])
    got = fb.flutter(ac, speeds)
    monkeypatch.setattr(FT, "ENGINE", False)
    ref = fb.flutter(ac, speeds)
    for key in ("flutter_speed_m_s", "flutter_frequency_rad_s", "divergence_speed_m_s"):
        a, b = getattr(got, key), getattr(ref, key)
        assert (a is None) == (b is None), key
        if a is not None:
            assert a == pytest.approx(b, rel=1e-9), key
    assert got.method == ref.method and len(got.branches) == len(ref.branches)
    assert [(c.kind, c.branch, c.destabilising) for c in got.crossings] == \
        [(c.kind, c.branch, c.destabilising) for c in ref.crossings]
    for a, b in zip(got.crossings, ref.crossings):
        assert a.speed_m_s == pytest.approx(b.speed_m_s, rel=1e-9)
    for a, b in zip(got.branches, ref.branches):
        assert np.array_equal(a.speeds_m_s, b.speeds_m_s) and a.label == b.label
        assert np.all(np.abs(a.eigenvalues - b.eigenvalues) <= 1e-8 * np.maximum(1.0, np.abs(b.eigenvalues)))


def test_pencil_under_sanitizers(hale, tmp_path):
    """pencil_check.c on the HALE pencil: the searches' roots equal the optimised library's, and
    every error path; memory errors, leaks and undefined behaviour fail the run."""
    cc = build.compiler()
    exe = tmp_path / "pencil_check"
    cmd = [*cc.split(), *FLAGS, f"-I{build.ENGINE_DIR}", f"-I{build.INCLUDE_DIR}", str(HERE / "pencil_check.c"),
           str(build.ENGINE_DIR / "pencil.c"), str(build.ENGINE_DIR / "lu.c"), "-o", str(exe), "-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0 and "san" in proc.stderr and ("cannot find" in proc.stderr or "unrecognized" in proc.stderr):
        pytest.skip(f"no sanitizer runtime for this compiler: {proc.stderr[-300:]}")
    assert proc.returncode == 0, proc.stderr
    _sw, p, _m = hale
    data = tmp_path / "pencil.txt"
    searches = [(complex(s), t) for _p, s, _v, t in _searches("hale", 30.0, 6)]
    with open(data, "w") as f:
        f.write(f"{p.n} {len(p.indices)} {len(searches)}\n")
        for a in (p.indptr, p.indices, p.perm):
            f.write(" ".join(str(int(v)) for v in a) + "\n")
        for a in (p.Jd, p.Md, p.x_scale, p.r_scale):
            f.write(" ".join(repr(float(v)) for v in a) + "\n")
        f.write(f"{p.norms[0]!r} {p.norms[1]!r}\n")
        for s, t in searches:
            f.write(f"{s.real!r} {s.imag!r} {complex(t).real!r} {complex(t).imag!r}\n")
    run = subprocess.run([str(exe), str(data)], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-3000:]
    lines = run.stdout.split("\n")
    assert "errors ok" in lines
    # the searches from the start vector of ones: the sanitized build's nearest roots equal the
    # optimised library's
    got = [complex(float(a), float(b)) for a, b in (ln.split()[1:3] for ln in lines if ln.startswith("root "))]
    assert len(got) == len(searches)
    for (s, t), g in zip(searches, got):
        real = s.imag == 0
        v0 = np.ones(p.n) if real else np.ones(p.n, complex)
        lam, _vec, res = FT.local_roots(p, s.real if real else s, v0, target=t)
        assert abs(lam[0] - g) <= 1e-10 * max(1.0, abs(g))
