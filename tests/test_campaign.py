"""Campaigns (flexbeam.campaign): the certification gust, the turbulence spectra and filter,
the standard atmosphere, the campaign file, the frequency responses and resume."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import quad

from flexbeam.campaign import (DrydenFilter, design_gust_velocity, gradient_lengths, load_campaign, run_campaign,
                               spectrum)
from flexbeam.campaign.atmosphere import isa_density
from flexbeam.campaign.cases import gust_field
from flexbeam.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]
WING = ROOT / "examples" / "flying_wing.toml"

SMALL = f"""
[campaign]
name = "small"
aircraft = "{WING.as_posix()}"
[conditions]
airspeed_m_s = [18.0, 22.0]
density_kg_m3 = [0.0889]
[gusts]
gradient_lengths_m = [9.0, 15.0, 25.0]
U_ref_m_s = 1.0
F_g = 0.8
equivalent_airspeed = false
settle_s = 0.5
[linear_models]
save = false
[loads]
members = ["wing"]
"""


def small_campaign(tmp_path, text: str = SMALL, name: str = "small.toml") -> Path:
    """The tests' small campaign (2 speeds x 3 gust lengths x up/down = 12 gust cases)."""
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def read_cases(out: Path) -> dict:
    """Case id -> bytes of its result file."""
    return {p.stem: p.read_bytes() for p in sorted((out / "cases").glob("*.json"))}


# ---------------------------------------------------------------------- the gusts
def test_design_gust_velocity_follows_cs25_341():
    # CS-25.341(a)(5) / 14 CFR 25.341(a)(5): U_ds = U_ref F_g (H / 350 ft)^(1/6), 350 ft = 107 m
    assert design_gust_velocity(107.0, 17.07, 1.0) == pytest.approx(17.07, rel=1e-14)
    assert design_gust_velocity(9.0, 17.07, 0.5) == pytest.approx(17.07 * 0.5 * (9 / 107) ** (1 / 6), rel=1e-14)
    # (9/107)^(1/6) = 0.66251..., computed independently: exp(ln(9/107)/6)
    assert design_gust_velocity(9.0, 1.0, 1.0) == pytest.approx(np.exp(np.log(9 / 107) / 6), rel=1e-14)
    # EAS -> TAS: U sqrt(rho0 / rho)
    assert design_gust_velocity(107.0, 10.0, 1.0, 1.225 / 4) == pytest.approx(20.0, rel=1e-12)
    assert gradient_lengths(3) == [9.0, 58.0, 107.0]


def test_campaign_gusts_have_the_formula_amplitude_and_shape(tmp_path):
    spec = load_campaign(small_campaign(tmp_path))
    gusts = [c for c in spec.cases() if c.kind == "gust"]
    assert len(gusts) == 12 and len(spec.cases()) == 12
    from flexbeam.engine.system import System

    system = System(spec.mass_cases[0].aircraft, inertial_axes=True)
    seen = set()
    for c in gusts:
        H, d = c.params["gradient_length_m"], c.params["direction"]
        seen.add((c.condition.airspeed_m_s, H, d))
        U = 1.0 * 0.8 * (H / 107.0) ** (1 / 6)
        assert c.params["design_velocity_m_s"] == pytest.approx(U, rel=1e-14)
        g, front, t_end = gust_field(c, system)
        s = np.array([0.0, 0.5 * H, H, 1.5 * H, 2 * H, 2 * H + 1.0, -1.0])
        X = np.column_stack([front + s, np.zeros(7), np.zeros(7)])
        w = g(X)[:, 2]
        sign = 1.0 if d == "up" else -1.0
        # CS-25.341(a)(2): U = U_ds / 2 (1 - cos(pi s / H)), 0 <= s <= 2H: peak U_ds at s = H
        np.testing.assert_allclose(w, sign * np.array([0.0, U / 2, U, U / 2, 0.0, 0.0, 0.0]), atol=1e-12)
        # long enough: the gust's end passes the aircraft's rearmost node before the end
        assert t_end * c.condition.airspeed_m_s > front + 2 * H
    assert len(seen) == 12


def test_equivalent_airspeed_gusts_scale_with_density(tmp_path):
    text = SMALL.replace("equivalent_airspeed = false", "equivalent_airspeed = true")
    c = load_campaign(small_campaign(tmp_path, text)).cases()[0]
    H = c.params["gradient_length_m"]
    assert c.params["design_velocity_m_s"] == pytest.approx(0.8 * (H / 107) ** (1 / 6) * np.sqrt(1.225 / 0.0889),
                                                            rel=1e-12)


# ---------------------------------------------------------------------- atmosphere, spectra, filter
def test_isa_density_against_the_1976_standard_atmosphere_table():
    # U.S. Standard Atmosphere 1976, Table I (geometric altitude): rho at 0, 5, 10, 20 km
    for h, rho in ((0.0, 1.2250), (5000.0, 0.73643), (10000.0, 0.41351), (20000.0, 0.088910)):
        assert isa_density(h) == pytest.approx(rho, rel=2e-4)
    with pytest.raises(ValueError):
        isa_density(-10.0)


@pytest.mark.parametrize("kind", ["dryden", "von_karman"])
def test_spectra_integrate_to_the_intensity(kind):
    # MIL-F-8785C 3.7.2: the one-sided spectra integrate to sigma^2 (von Karman: a = 1.339
    # rounds Gamma(1/3)/(sqrt(pi) Gamma(5/6)) = 1.33915, hence the 1e-4)
    sigma, L, V = 1.7, 300.0, 25.0
    val, _ = quad(lambda w: spectrum(kind, w, sigma, L, V), 0.0, np.inf, limit=400)
    assert val == pytest.approx(sigma ** 2, rel=1e-4 if kind == "von_karman" else 1e-8)


def test_dryden_filter_samples_have_the_dryden_spectrum():
    sigma, L, V, dt = 0.1, 50.0, 20.0, 0.02
    n = 2 ** 18
    w = DrydenFilter(sigma, L, V).sample(n, dt, seed=7)
    # variance: T = 5243 s of a process with correlation time ~ tau = 2.5 s: relative
    # standard error of the variance sqrt(2 pi int G^2 / T) / sigma^2 (Gaussian process)
    om = np.linspace(0, 2000, 400001)
    G = spectrum("dryden", om, sigma, L, V)
    rel = np.sqrt(2 * np.pi * np.trapezoid(G ** 2, om) / (n * dt)) / sigma ** 2
    assert abs(np.var(w) / sigma ** 2 - 1) < 4 * rel
    # the PSD by Welch averaging (~K = 64 segments: relative error ~ 1/sqrt(K) per bin,
    # averaged over 8 bins): within 4 standard errors at a few frequencies
    from scipy.signal import welch

    f, P = welch(w, fs=1 / dt, nperseg=4096)
    G_est, om_est = P / (2 * np.pi), 2 * np.pi * f
    for k in (5, 20, 100, 400):
        band = slice(k - 4, k + 4)
        est, ref = G_est[band].mean(), spectrum("dryden", om_est[band], sigma, L, V).mean()
        assert abs(est / ref - 1) < 4 / np.sqrt(64 * 8 / 2)
    # same seed, same bits
    np.testing.assert_array_equal(w[:100], DrydenFilter(sigma, L, V).sample(100, dt, seed=7))


# ---------------------------------------------------------------------- the campaign file
@pytest.mark.parametrize("old,new,key,words", [
    ("settle_s = 0.5", "setle_s = 0.5", "gusts.setle_s", "did you mean 'settle_s'"),
    ('directions = ["up"]', 'directions = ["upp"]', "gusts.directions", "did you mean 'up'"),
    ("F_g = 0.8", "F_g = 1.5", "gusts.F_g", "(0, 1]"),
    ("density_kg_m3 = [0.0889]", "density_kg_m3 = [0.0889]\naltitude_m = [100.0]", "conditions.density_kg_m3",
     "not both"),
    ('members = ["wing"]', 'members = ["wnig"]', "loads.members", "did you mean 'wing'"),
    ("[linear_models]", "[linear_model]", "linear_model", "did you mean 'linear_models'"),
    ("U_ref_m_s = 1.0", "", "gusts.U_ref_m_s", "missing U_ref_m_s"),
])
def test_campaign_file_errors_name_file_and_key(tmp_path, old, new, key, words):
    text = SMALL.replace("settle_s = 0.5", "settle_s = 0.5\ndirections = [\"up\"]")
    assert old in text
    p = small_campaign(tmp_path, text.replace(old, new, 1), "bad.toml")
    with pytest.raises(ConfigError) as exc:
        load_campaign(p)
    assert exc.value.source == str(p)
    assert exc.value.key == key
    assert words in str(exc.value)


def test_missing_aircraft_file_is_named(tmp_path):
    p = small_campaign(tmp_path, SMALL.replace(WING.as_posix(), "nowhere.toml"), "bad.toml")
    with pytest.raises(ConfigError, match="nowhere.toml") as exc:
        load_campaign(p)
    assert exc.value.key == "campaign.aircraft"


# ---------------------------------------------------------------------- linear models
def test_descriptor_frequency_response_matches_the_state_space_model():
    """The loads' responses to a vertical wind from the descriptor form (which also gives the
    root forces) agree with the explicit state-space model's C (jw - A)^-1 B + D."""
    import flexbeam as fb
    from flexbeam.campaign.loads import default_load_names, frequency_response, load_table

    ac = fb.load_aircraft(WING)
    s = fb.System(ac, inertial_axes=True)
    tr = fb.trim(s, airspeed=20.0)
    loads = load_table(s, default_load_names(s))
    sig = [ld for ld in loads if ld.member is None]
    lm = fb.linearize(s, tr, inputs=["wind_down_m_s"], outputs=[ld.name for ld in sig])
    om = np.array([0.05, 0.6, 3.0, 20.0])
    H = frequency_response(lm, loads, om)
    A, B, C, D = lm.ss_A, lm.ss_B[:, 0], lm.ss_C, lm.ss_D[:, 0]
    for k, w in enumerate(om):
        Hss = C @ np.linalg.solve(1j * w * np.eye(len(A)) - A, B) + D
        for i, ld in enumerate(sig):
            if ld.name == "root_M1_wing_Nm":
                # no torsion at the midspan of the symmetric wing: round-off in both forms
                assert abs(H[ld.name][k]) < 1e-6 and abs(Hss[i]) < 1e-6
                continue
            # the state-space form residualises the roots beyond 1e4 rad/s and is formed through
            # an ill-conditioned elimination: measured agreement ~1e-5 at worst
            assert abs(H[ld.name][k] - Hss[i]) <= 1e-4 * abs(Hss[i]), ld.name
    # the root shear at low frequency: the quasi-static change of half the wing's lift
    assert np.all(np.isfinite(H["root_F3_wing_N"]))


def test_root_shear_balances_half_the_payload_in_trim():
    """In trimmed level flight of the symmetric flying wing (payload at midspan) the root shear
    of each half carries half the payload's weight: lift of the half minus its own weight."""
    import flexbeam as fb
    from flexbeam.campaign.loads import root_force

    ac = fb.load_aircraft(WING)
    s = fb.System(ac, inertial_axes=True)
    tr = fb.trim(s, airspeed=20.0)
    F = root_force(s, tr.x, "wing")
    W_payload = 17.75 * 9.80665
    assert abs(F[2]) == pytest.approx(W_payload / 2, rel=0.02)  # thrust/drag and the tilt of lift: ~1 %


# ---------------------------------------------------------------------- running
def test_failed_cases_are_recorded_and_the_rest_go_on(tmp_path):
    text = SMALL.replace("airspeed_m_s = [18.0, 22.0]", "airspeed_m_s = [1.0, 20.0]").replace(
        "gradient_lengths_m = [9.0, 15.0, 25.0]", "gradient_lengths_m = [9.0]")
    res = run_campaign(small_campaign(tmp_path, text), tmp_path / "out", progress=False, plots=False)
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["cases"] == 4 and summary["completed"] == 4
    assert [f["case"] for f in summary["failed"]] == [c for c in res.cases if "V1_" in c]
    assert all("ConvergenceError" in f["reason"] and "too low" in f["reason"] for f in summary["failed"])
    env = (tmp_path / "out" / "envelope.csv").read_text().splitlines()
    assert env[0].startswith("load,unit,max,max_case")
    assert all("V20_" in line for line in env[1:])


def test_resume_computes_only_the_missing_cases(tmp_path):
    one_speed = SMALL.replace("airspeed_m_s = [18.0, 22.0]", "airspeed_m_s = [20.0]")
    path = small_campaign(tmp_path, one_speed)
    full = run_campaign(path, tmp_path / "full", progress=False, plots=False)
    assert len(full.computed) == 6 and not full.failed

    class Interrupted(Exception):
        pass

    def stop_after_two(result, seen=[]):
        seen.append(result["case"])
        if len(seen) == 2:
            raise Interrupted

    with pytest.raises(Interrupted):
        run_campaign(path, tmp_path / "part", progress=False, on_result=stop_after_two, plots=False)
    first = set(read_cases(tmp_path / "part"))
    assert len(first) == 2
    (tmp_path / "part" / "cases" / ".leftover.tmp").write_text("{")  # a torn write is ignored
    again = run_campaign(path, tmp_path / "part", progress=False, plots=False)
    assert set(again.computed) == set(full.cases) - first
    assert len(again.completed) == 6
    assert read_cases(tmp_path / "part") == read_cases(tmp_path / "full")
    # a rerun of the complete campaign computes nothing
    assert run_campaign(path, tmp_path / "part", progress=False, plots=False).computed == []
    # a changed campaign (another F_g) does not reuse the stored results
    from flexbeam.campaign.run import read_result

    changed = load_campaign(small_campaign(tmp_path, one_speed.replace("F_g = 0.8", "F_g = 0.7"), "changed.toml"))
    assert [c.id for c in changed.cases()] == full.cases
    assert all(read_result(tmp_path / "part", c) is None for c in changed.cases())


def test_cli_runs_serial_and_writes_the_outputs(tmp_path, capsys):
    """The campaign's stdout counts its warnings (by kind, as summary.json lists them: here the
    short settle_s leaves extremes at the end of the runs); progress goes to stderr (silent with
    --quiet)."""
    from flexbeam.cli import main

    text = SMALL.replace("gradient_lengths_m = [9.0, 15.0, 25.0]", "gradient_lengths_m = [9.0]").replace(
        "settle_s = 0.5", "settle_s = 0.0")
    out = tmp_path / "out"
    assert main(["campaign", str(small_campaign(tmp_path, text)), "--out", str(out), "--serial", "--quiet"]) == 0
    for f in ("summary.json", "envelope.csv", "envelope.png", "correlated_loads.png"):
        assert (out / f).is_file(), f
    s = json.loads((out / "summary.json").read_text())
    assert (s["cases"], s["completed"], s["failed"]) == (4, 4, [])
    stdout, stderr = capsys.readouterr()
    n, cases = len(s["warnings"]), len({w["case"] for w in s["warnings"]})
    assert n > 0 and stderr == ""
    assert f"4/4 cases completed (4 computed now, 0 failed, {n} warnings in {cases} case" in stdout
    extreme = sum("extreme in the last 5 %" in w["warning"] for w in s["warnings"])
    assert f"  {extreme} x in " in stdout and "extreme in the last 5 % of the run; gusts.settle_s may be too short" \
        in stdout and "summary.json" in stdout
    r = json.loads(next((out / "cases").glob("*H9_up.json")).read_text())
    # an up gust bends the wing up: the root bending grows in magnitude, the tip rises
    assert r["loads"]["tip_dz_wing_m"]["max"] > r["loads"]["tip_dz_wing_m"]["trim"] + 0.01
    assert main(["campaign", str(tmp_path / "nope.toml"), "--out", str(out), "--serial"]) == 2


def test_linear_case_saves_a_model_family(tmp_path):
    text = SMALL.replace("[gusts]", "[gustsx]").split("[gustsx]")[0] + """
[linear_models]
save = true
inputs = ["flap_rad", "wind_down_m_s"]
n_modes = 4
[loads]
members = ["wing"]
"""
    text = text.replace("airspeed_m_s = [18.0, 22.0]", "airspeed_m_s = [19.0, 21.0]")
    out = tmp_path / "out"
    res = run_campaign(small_campaign(tmp_path, text), out, progress=False, plots=False)
    assert not res.failed and len(res.cases) == 2
    fam = json.loads((out / "models" / "family.json").read_text())["nominal"]
    assert fam["same_signals"] and fam["same_descriptor_states"]
    assert fam["input_names"] == ["flap_rad", "wind_down_m_s"]
    assert "root_M2_wing_Nm" in fam["output_names"]
    import flexbeam as fb

    for m in fam["models"]:
        lm = fb.LinearModel.load(out / m["file"])
        assert lm.input_names == fam["input_names"] and lm.output_names == fam["output_names"]
        assert lm.operating_point["airspeed_m_s"] == m["airspeed_m_s"]
    # the descriptor states (flexbeam's unknowns) are the same for every condition
    a, b = (fb.LinearModel.load(out / m["file"]) for m in fam["models"])
    assert a.state_names == b.state_names
    r = json.loads((out / "cases" / f"{res.cases[0]}.json").read_text())
    assert r["stable"] in (True, False) and len(r["modes"]) == 4
    # the same case computed again gives the same model file, bit for bit
    from flexbeam.campaign import run_case
    from flexbeam.campaign.run import _store

    c = load_campaign(tmp_path / "small.toml").cases()[0]
    _store(tmp_path / "again", run_case(c))
    assert (tmp_path / "again" / fam["models"][0]["file"]).read_bytes() == (out / fam["models"][0]["file"]).read_bytes()


TUNNEL = f"""
[campaign]
name = "tunnel"
aircraft = "{(ROOT / 'examples' / 'hale_wing.toml').as_posix()}"
[conditions]
airspeed_m_s = [20.0]
density_kg_m3 = [0.0889]
[gusts]
gradient_lengths_m = [5.0]
amplitude_m_s = 0.5
settle_s = 0.3
[linear_models]
save = false
[loads]
signals = ["root_M2_wing_Nm", "root_M3_wing_Nm", "tip_dz_wing_m"]
"""


def test_a_clamped_gust_campaign_runs_in_the_tunnel_from_the_static_equilibrium(tmp_path):
    """A campaign of the clamped HALE wing (2 gust cases, serial): each starts from the static
    aeroelastic equilibrium at its condition's airspeed (20 m/s, not the file's 25; the drag's
    in-plane root moment M3 tells), the tunnel flow carries the gust past the wing, and an up
    gust bends it up, a down gust down.  A linear case of a clamped wing is skipped with the reason."""
    import flexbeam as fb
    from flexbeam.campaign.cases import run_case
    from flexbeam.engine.system import System

    res = run_campaign(small_campaign(tmp_path, TUNNEL, "tunnel.toml"), tmp_path / "out", progress=False,
                       plots=False)
    assert len(res.cases) == 2 and not res.failed
    ac = fb.load_aircraft(ROOT / "examples" / "hale_wing.toml")
    system = System(ac, inertial_axes=True)
    u = system.default_inputs()
    u[system.layout.u_wind] = [-20.0, 0.0, 0.0]
    st = fb.solve_static(system, u=u)
    M3 = -float(system.reaction(st.x, st.u)[5])  # (the output's sign: the FMU test of the same wing)
    assert abs(M3) > 1.0
    r = {d: json.loads(next((tmp_path / "out" / "cases").glob(f"*H5_{d}.json")).read_text()) for d in ("up", "down")}
    for d in ("up", "down"):
        assert r[d]["trim"]["static_aeroelastic_equilibrium"]
        loads = r[d]["loads"]
        assert loads["root_M3_wing_Nm"]["trim"] == pytest.approx(M3, rel=1e-6)
        assert loads["tip_dz_wing_m"]["trim"] == pytest.approx(0.0, abs=1e-9)  # zero angle: no lift
        assert r[d]["series"]["tip_dz_wing_m"][1] == pytest.approx(0.0, abs=1e-9)  # calm before the gust
    assert r["up"]["loads"]["tip_dz_wing_m"]["max"] > 0.01 and r["up"]["loads"]["tip_dz_wing_m"]["min"] > -0.01
    assert r["down"]["loads"]["tip_dz_wing_m"]["min"] < -0.01
    np.testing.assert_allclose(r["down"]["series"]["tip_dz_wing_m"], -np.array(r["up"]["series"]["tip_dz_wing_m"]),
                               atol=0.02 * r["up"]["loads"]["tip_dz_wing_m"]["max"])  # small: nearly linear
    spec = load_campaign(small_campaign(tmp_path, TUNNEL.replace("save = false", "save = true"), "lin.toml"))
    lin = [c for c in spec.cases() if c.kind == "linear"]
    out = run_case(lin[0])
    assert out["status"] == "ok" and "skipped" in out and "flexbeam flutter" in out["skipped"]


def test_cases_report_validity_and_the_summary_flags_those_that_left_the_range(tmp_path):
    # a 9 m gust of U_ref 14 m/s (7.4 m/s at 20 m/s) on the trim's 5 deg: down, the strips pass the
    # attached range alpha_stall_rad (15 deg, no airfoil table) at -16 deg; up they peak near 13.6 deg
    text = SMALL.replace("airspeed_m_s = [18.0, 22.0]", "airspeed_m_s = [20.0]").replace(
        "gradient_lengths_m = [9.0, 15.0, 25.0]", "gradient_lengths_m = [9.0]").replace(
        "U_ref_m_s = 1.0", "U_ref_m_s = 14.0")
    out = tmp_path / "out"
    res = run_campaign(small_campaign(tmp_path, text), out, progress=False, plots=False)
    assert not res.failed and len(res.cases) == 2
    up, down = (next(c for c in res.cases if c.endswith(s)) for s in ("_up", "_down"))
    r_up, r_down = (json.loads((out / "cases" / f"{c}.json").read_text()) for c in (up, down))
    stall = np.radians(15.0)
    w_up, w_down = r_up["validity"]["surfaces"]["wing"], r_down["validity"]["surfaces"]["wing"]
    assert (w_down["low_rad"], w_down["high_rad"]) == pytest.approx((-stall, stall), abs=1e-15)
    assert w_down["max_abs_alpha_rad"] > stall and w_down["first_outside_s"] is not None
    assert 0.0 < w_up["max_abs_alpha_rad"] < stall and w_up["first_outside_s"] is None
    assert r_down["validity"]["ok"] is False and r_up["validity"]["ok"] is True
    assert any(w.startswith("validity: surface 'wing'") for w in r_down["warnings"])
    assert not any(w.startswith("validity") for w in r_up["warnings"])
    summary = json.loads((out / "summary.json").read_text())
    assert summary["left_range"] == [down]
    assert any(w["case"] == down and "validity" in w["warning"] for w in summary["warnings"])
    rows = (out / "validity.csv").read_text().splitlines()
    assert rows[0].split(",")[:3] == ["case", "kind", "surface"] and len(rows) == 3
    flagged = {line.split(",")[0]: line.split(",")[-1] for line in rows[1:]}
    assert flagged == {up: "False", down: "True"}


@pytest.mark.slow
def test_the_bundled_campaign_converges_its_envelope(tmp_path):
    """examples/campaigns/flying_wing_gusts.toml flies each gust run one phugoid period past the
    gust: no case has an extreme in the last 5 % of its run, no case fails, and the campaign's
    own warnings are zero (66 cases; a few minutes serially)."""
    spec = load_campaign(ROOT / "examples" / "campaigns" / "flying_wing_gusts.toml")
    res = run_campaign(spec, tmp_path / "out", progress=False, plots=False)
    assert len(res.completed) == 66 and res.failed == []
    assert res.warnings == [], res.warning_counts()
    for c in spec.cases():
        r = json.loads((tmp_path / "out" / "cases" / f"{c.id}.json").read_text())
        if c.kind == "gust":  # the root bending's extremes, directly: inside the run
            ld = r["loads"]["root_M2_wing_Nm"]
            assert max(ld["t_max_s"], ld["t_min_s"]) < 0.95 * r["t_end_s"], c.id
