"""The co-simulation master (JSBSim atmosphere + flexbeam FMU): atmosphere, trim hold,
equivalence with ``flexbeam.simulate``, macro-step convergence, scenario errors, CLI output."""
from __future__ import annotations

import csv
import dataclasses
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("jsbsim")
pytest.importorskip("fmpy")

import flexbeam  # noqa: E402
from flexbeam.errors import ConfigError  # noqa: E402
from flexbeam.engine.system import System  # noqa: E402

from cosim.__main__ import main  # noqa: E402
from cosim.atmosphere import JSBSimAtmosphere  # noqa: E402
from cosim.master import run  # noqa: E402
from cosim.scenario import load_scenario, scenario_from_dict  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "examples" / "scenarios"
FLYING_WING = ROOT / "examples" / "flying_wing.toml"


@pytest.fixture(scope="module")
def fmu(cosim_fmu):
    return cosim_fmu


@pytest.mark.parametrize("h, rho", [(0.0, 1.225), (11000.0, 0.36480), (11019.1, 0.36391), (20000.0, 0.08891)])
def test_jsbsim_density_matches_us1976(h, rho):
    # US 1976 at geometric altitudes: 11 km geometric is 0.36480; 0.36391 is the value at 11 km
    # geopotential (11019.1 m geometric).
    atm = JSBSimAtmosphere(altitude_m=h)
    s = atm.sample(h)
    assert s.density_kg_m3 == pytest.approx(rho, rel=5e-3)
    assert atm.density(h) == pytest.approx(rho, rel=5e-3)


def test_jsbsim_steady_wind_and_units():
    atm = JSBSimAtmosphere(altitude_m=0.0, wind_ned_m_s=(3.0, -2.0, 1.0))
    s = atm.sample(0.0)
    np.testing.assert_allclose(s.wind_ned_m_s, [3.0, -2.0, 1.0], atol=1e-9)
    assert s.temperature_K == pytest.approx(288.15, abs=1e-6)
    assert s.speed_of_sound_m_s == pytest.approx(340.294, abs=1e-2)


def test_calm_scenario_holds_trim(fmu):
    rec = run(SCENARIOS / "flying_wing_calm.toml", fmu_path=fmu)
    assert rec.status == "ok"
    assert rec.time_s[-1] == pytest.approx(10.0)
    assert np.max(np.abs(rec.airspeed_m_s - 20.0)) < 0.01
    assert np.max(np.abs(rec.altitude_m - 20000.0)) < 0.5
    np.testing.assert_allclose(rec.density_kg_m3, 0.08891, rtol=5e-3)


def test_constant_density_cosim_equals_simulate(session_fmu):
    fmu = session_fmu  # trimmed at the file's density, 0.0889 kg/m^3: the density held here
    rho, dflap, t_change, t_end = 0.0889, 0.01, 1.0, 3.0
    sc = scenario_from_dict({
        "scenario": {"fmu": str(fmu), "duration_s": t_end, "macro_step_s": 0.1, "altitude_m": 20000.0,
                     "airspeed_m_s": 20.0},
        "atmosphere": {"density_kg_m3": rho},
        "commands": {"flap_rad": {"time_s": [0.0, t_change], "delta": [0.0, dflap]}}})
    rec = run(sc)
    assert rec.status == "ok"
    system = System(flexbeam.load_aircraft(FLYING_WING), inertial_axes=True)
    tr = flexbeam.trim(system, airspeed=20.0, density=rho)
    flap0 = tr.controls_rad["flap"]
    th = flexbeam.simulate(system, tr, t_end=t_end, dt=0.01,
                           inputs={"flap_rad": lambda t: flap0 + (dflap if t > t_change + 1e-9 else 0.0),
                                   "density_kg_m3": rho})
    ref_v = th.outputs["airspeed_m_s"][::10]
    ref_pitch = th.outputs["pitch_rad"][::10]
    assert len(ref_v) == len(rec.time_s)
    assert np.ptp(rec.airspeed_m_s) > 1e-3  # the flap step did something
    np.testing.assert_allclose(rec.airspeed_m_s, ref_v, atol=1e-6)
    np.testing.assert_allclose(rec.pitch_rad, ref_pitch, atol=1e-6)


def test_halving_the_macro_step_after_a_gust(fmu):
    sc = load_scenario(SCENARIOS / "flying_wing_gust.toml")
    a = run(sc, fmu_path=fmu)
    b = run(dataclasses.replace(sc, macro_step_s=sc.macro_step_s / 2), fmu_path=fmu)
    assert np.ptp(a.airspeed_m_s) > 0.1  # the gust acts
    # measured: 0.008 m/s of a 0.31 m/s excursion (0.1 s vs 0.05 s macro steps)
    assert np.max(np.abs(a.airspeed_m_s - b.airspeed_m_s[::2])) < 0.02


def test_bad_key_names_file_and_key(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text(f'[scenario]\naircraft = "{FLYING_WING}"\nduration_s = 1.0\nmacro_stepp_s = 0.1\n')
    with pytest.raises(ConfigError) as e:
        load_scenario(p)
    assert e.value.key == "scenario.macro_stepp_s"
    assert str(p) in str(e.value)
    p.write_text(f'[scenario]\naircraft = "{FLYING_WING}"\nduration_s = 1.0\n[atmosphere.gust]\namplitude = 1\n')
    with pytest.raises(ConfigError, match="atmosphere.gust.amplitude"):
        load_scenario(p)


def test_cli_bad_scenario_exits_2(tmp_path, capsys):
    p = tmp_path / "bad.toml"
    p.write_text("[scenario]\nduration_s = -1\n")
    assert main(["run", str(p), "--no-progress"]) == 2
    assert "error" in capsys.readouterr().err


def test_gust_scenario_writes_csv_and_plot(fmu, tmp_path, monkeypatch):
    import cosim.master as master

    monkeypatch.setattr(master, "fmu_for", lambda aircraft, cache_dir=None, **condition: fmu)
    out, png = tmp_path / "gust.csv", tmp_path / "gust.png"
    assert main(["run", str(SCENARIOS / "flying_wing_gust.toml"), "--out", str(out), "--plot", str(png),
                 "--no-progress"]) == 0
    with out.open() as fh:
        rows = list(csv.DictReader(fh))
    for col in ("time_s", "altitude_m", "airspeed_m_s", "alpha_rad", "tip_dz_wing_m", "thrust_N", "wind_down_m_s",
                "flap_rad", "thrust_motor_N", "density_kg_m3"):
        assert col in rows[0]
    assert "throttle" not in rows[0]  # no JSBSim motors: the run never set a throttle
    # the times as exact decimals k H, not accumulated (no 0.30000000000000004)
    assert [r["time_s"] for r in rows] == [repr(round(0.1 * k, 1)) for k in range(61)]
    assert rows[-1]["time_s"] == "6.0"
    assert png.stat().st_size > 1000


def test_quick_start_plot_reads_without_a_legend(fmu):
    """The README's first command's plot: the title names the aircraft, the scenario and the
    gust; the first panel is the wind JSBSim gave (updraft, in red); the constant thrust and flap
    have no panel but are listed under it; angles are in degrees from the radians of the data;
    no axis carries an offset (+2e4 on altitude before).  The recording prints a short summary."""
    sc = load_scenario(SCENARIOS / "flying_wing_gust.toml")
    rec = run(dataclasses.replace(sc, duration_s=3.0), fmu_path=fmu, progress=False)
    fig = rec.plot()
    title = fig._suptitle.get_text()
    assert title.startswith("Seed flying wing") and "flying_wing_gust" in title and "1-cos gust 1 m/s up" in title
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert labels[0] == "uniform wind, up\n[m/s]"
    np.testing.assert_allclose(fig.axes[0].get_lines()[0].get_ydata(), -rec.inputs["wind_down_m_s"])
    assert fig.axes[0].get_lines()[0].get_color() == "tab:red" and fig.axes[0].get_lines()[0].get_ydata().max() > 0.9
    assert not any("thrust" in lab or "throttle" in lab for lab in labels)
    assert "thrust, motor" in fig.texts[-1].get_text() and "flap" in fig.texts[-1].get_text()
    pitch = fig.axes[labels.index("pitch\n[deg]")].get_lines()[0]
    np.testing.assert_allclose(pitch.get_ydata(), np.degrees(rec.pitch_rad))
    altitude = fig.axes[labels.index("altitude\n[m]")]
    fig.canvas.draw()
    assert all(ax.yaxis.get_major_formatter().get_offset() == "" for ax in fig.axes)
    assert all("e" not in t.get_text() for t in altitude.get_yticklabels())  # 20000.5, not 0.5 +2e4
    text = repr(rec)
    assert len(text) < 1000 and "array(" not in text and text.startswith(f"Recording ({rec.title})")


def test_discarded_step_stops_and_keeps_the_recording(fmu, tmp_path):
    sc = scenario_from_dict({"scenario": {"fmu": str(fmu), "duration_s": 2.0},
                             "commands": {"flap_rad": {"time_s": [0.0, 1.0], "delta": [0.0, 5.0]}}})
    out = tmp_path / "stopped.csv"
    rec = run(sc, out=out)
    assert rec.status == "stopped"
    assert "discard" in rec.message and "flap_rad" in rec.message
    assert rec.time_s[-1] == pytest.approx(1.0)
    assert len(out.read_text().splitlines()) == len(rec.time_s) + 1


def test_turbulence_reproducible_by_seed_and_of_the_nominal_intensity(fmu):
    """The co-simulation passes JSBSim's turbulence on unchanged and reproducibly.

    Independent references, both JSBSim's own at run time: (1) JSBSim run alone for 20000 s
    with the same settings gives the intensity its MIL-F-8785C model produces (the RMS of a
    long record; ~3 % statistical scatter for ~700 correlation times L/V = 533 m / 20 m/s),
    which our tabulated copy (``nominal_sigma_m_s``, 1.46 m/s at 20 km, severity 5) must match
    within 8 %; (2) JSBSim run alone with the same seed, steps, airspeeds and altitudes as the
    co-simulation gives its recorded wind samples (to rounding): the wind reaches the FMU
    neither rescaled, nor delayed, nor along the wrong axis.
    """
    sc = dataclasses.replace(load_scenario(SCENARIOS / "flying_wing_turbulence.toml"), duration_s=5.0)
    a = run(sc, fmu_path=fmu)
    b = run(sc, fmu_path=fmu)
    c = run(dataclasses.replace(sc, turbulence=dataclasses.replace(sc.turbulence, seed=2)), fmu_path=fmu)
    assert a.status == b.status == c.status == "ok"
    np.testing.assert_array_equal(a.inputs["wind_down_m_s"], b.inputs["wind_down_m_s"])
    np.testing.assert_array_equal(a.airspeed_m_s, b.airspeed_m_s)
    assert np.max(np.abs(a.inputs["wind_down_m_s"] - c.inputs["wind_down_m_s"])) > 0.05

    def alone(airspeed, altitude):
        atm = JSBSimAtmosphere(altitude_m=sc.altitude_m, dt=sc.macro_step_s, turbulence=sc.turbulence,
                               airspeed_m_s=sc.airspeed_m_s)
        atm.density(sc.altitude_m)  # as the master does first (one JSBSim step, clock suspended)
        out = []
        for v, h in zip(airspeed, altitude):
            atm.set_airspeed(v)
            out.append(atm.sample(h).wind_ned_m_s)
        return np.array(out)

    n = 200_000
    sigma_jsbsim = np.sqrt(np.mean(alone(np.full(n, sc.airspeed_m_s), np.full(n, sc.altitude_m)) ** 2, axis=0))
    nominal = sc.turbulence.nominal_sigma_m_s(sc.altitude_m)
    np.testing.assert_allclose(sigma_jsbsim, nominal, rtol=0.08)
    # JSBSim alone, driven with the airspeed and altitude the co-simulation recorded
    same = alone(a.airspeed_m_s[:-1], a.altitude_m[:-1])
    for i, comp in enumerate(("wind_north_m_s", "wind_east_m_s", "wind_down_m_s")):
        rec = a.inputs[comp][:-1]
        assert np.sqrt(np.mean(rec ** 2)) > 0.2 * nominal, comp  # 5 s of turbulence, not calm
        np.testing.assert_allclose(rec, same[:, i], rtol=0, atol=1e-9 * nominal, err_msg=comp)


def test_turbulence_table_errors(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text(f'[scenario]\naircraft = "{FLYING_WING}"\nduration_s = 1.0\n'
                 '[atmosphere.turbulence]\ntype = "dryden"\nseverity = 3\n')
    with pytest.raises(ConfigError, match="atmosphere.turbulence.type"):
        load_scenario(p)


def test_jsbsim_thrust_matches_jsbsim_alone(fmu):
    rec = run(SCENARIOS / "flying_wing_throttle_step.toml", fmu_path=fmu)
    assert rec.status == "ok"
    th = rec.inputs["throttle"]
    assert 0.3 < th[0] < 0.7  # trim near mid throttle
    assert th[-1] == pytest.approx(th[0] + 0.1)
    # t = 0: JSBSim, trimmed and spun up alone, gives the FMU's trim thrust (the fixed-thrust value)
    fixed = run(dataclasses.replace(load_scenario(SCENARIOS / "flying_wing_calm.toml"), duration_s=0.1), fmu_path=fmu)
    assert rec.thrust_N[0] == pytest.approx(fixed.thrust_N[0], rel=1e-3)
    alone = JSBSimAtmosphere(altitude_m=rec.altitude_m[-1], dt=0.01, engines=1, airspeed_m_s=rec.airspeed_m_s[-1])
    alone.sample(rec.altitude_m[-1])
    alone.set_throttle(th[-1])
    t_alone = float(np.sum(alone.spin_up()))
    assert rec.thrust_N[-1] > rec.thrust_N[0] * 1.1  # the throttle step acted
    assert rec.thrust_N[-1] == pytest.approx(t_alone, rel=0.02)


def test_cost_ratio_times_the_same_macro_steps(fmu):
    """The benchmark helper's two timings cover the same macro steps (it checks the recording
    and raises otherwise); its value is a benchmark figure, not asserted (no timing in tests)."""
    from cosim.master import cost_ratio

    r = cost_ratio(SCENARIOS / "flying_wing_throttle_step.toml", n_steps=5, fmu_path=fmu)
    assert np.isfinite(r) and r > 0.0


def test_fmu_alone_replays_the_cosimulation_bit_for_bit(fmu):
    """The reference of cost_ratio does the co-simulation's FMU work: fed the inputs the master
    set (gust: the density and vertical wind change at every macro step), the FMU alone gives
    the recorded outputs exactly; with the inputs held it does not (the gust is missing)."""
    from cosim.master import replay

    sc = dataclasses.replace(load_scenario(SCENARIOS / "flying_wing_gust.toml"), duration_s=1.5)
    rec = run(sc, fmu_path=fmu, progress=False)
    assert rec.status == "ok" and len(rec.time_s) == 16
    assert np.count_nonzero(np.diff(rec.inputs["wind_down_m_s"])) >= 4
    ref = np.column_stack(list(rec.outputs.values()))
    rho0 = JSBSimAtmosphere(sc.altitude_m).density(sc.altitude_m)  # the trim density, as run takes it
    _, _, Y = replay(fmu, sc, rec, rho0)
    np.testing.assert_array_equal(Y, ref)
    _, _, Yh = replay(fmu, sc, rec, rho0, held=True)
    k = list(rec.outputs).index("tip_dz_wing_m")
    assert np.max(np.abs(Yh[:, k] - ref[:, k])) > 1e-3  # the gust bent the wing in the co-simulation only


def test_rollback_state_updated_in_place_restores_the_later_point(fmu):
    """The master's rollback state: one FMU state overwritten by fmi2GetFMUstate at each step
    (no allocation) restores the point of the last save, and the run from there repeats bit for
    bit; inputs and outputs go through one fmi2SetReal / fmi2GetReal (RealPort)."""
    from cosim.master import _open_slave

    sc = load_scenario(SCENARIOS / "flying_wing_gust.toml")
    slave = _open_slave(Path(fmu), sc, JSBSimAtmosphere(sc.altitude_m).density(sc.altitude_m))
    try:
        out, inp = slave.port(slave.outputs), slave.port(["wind_down_m_s"])
        np.testing.assert_array_equal(out.read(), slave.get(slave.outputs))
        state = slave.save_state()
        address = state.value
        inp.write([-0.5])
        assert slave.value("wind_down_m_s") == -0.5
        slave.step(0.1)
        assert slave.save_state(state) is state and state.value == address  # overwritten in place
        t_saved = slave.time_s

        def later():
            rows = []
            for _ in range(3):
                slave.step(0.1)
                rows.append(out.read().copy())
            return np.array(rows)

        first = later()
        slave.fmu.setFMUState(state)
        slave.time_s = t_saved
        np.testing.assert_array_equal(later(), first)
        slave.fmu.freeFMUState(state)
    finally:
        slave.close()


def test_recorder_grows_past_its_preallocated_rows():
    """Rows beyond the preallocated count are kept, in order."""
    from cosim.recording import Recorder

    r = Recorder(["altitude_m", "airspeed_m_s", "alpha_rad", "pitch_rad"], ["density_kg_m3", "flap_rad"],
                 ["pitch_rad"], rows=2)
    for k in range(5):
        r.add(0.1 * k, [k, 20.0, 0.0, 0.0], {"density_kg_m3": 1.0 + k}, np.nan, 3.0, {"pitch_rad": -k})
    rec = r.recording("ok", "", [], None, 0.0)
    np.testing.assert_array_equal(rec.altitude_m, np.arange(5.0))
    np.testing.assert_array_equal(rec.density_kg_m3, 1.0 + np.arange(5.0))
    assert np.all(np.isnan(rec.inputs["flap_rad"]))  # an input the coupler did not give
    np.testing.assert_array_equal(rec.inputs["setpoint:pitch_rad"], -np.arange(5.0))
    np.testing.assert_array_equal(rec.thrust_N, np.full(5, 3.0))


def test_jsbsim_cosine_gust_follows_the_one_minus_cosine_profile():
    """JSBSim's cosine gust (FGWinds), armed and started as the master does, gives the 1-cos
    profile of Gust.wind_down at every macro-step sample (to 1e-9 m/s)."""
    pytest.importorskip("jsbsim")
    from cosim.atmosphere import JSBSimAtmosphere
    from cosim.scenario import Gust

    H, U = 0.1, 20.0
    g = Gust(amplitude_m_s=1.5, length_m=16.0, start_s=1.0)
    atm = JSBSimAtmosphere(altitude_m=20000.0, dt=H)
    atm.set_cosine_gust(-g.amplitude_m_s, g.length_m / U)
    peak = 0.0
    for k in range(30):
        t = k * H
        if k == 10:
            atm.start_gust()
        w = atm.sample(20000.0).wind_ned_m_s
        assert w[2] == pytest.approx(g.wind_down(t, U), abs=1e-9)
        assert abs(w[0]) < 1e-12 and abs(w[1]) < 1e-12
        peak = min(peak, w[2])
    assert peak == pytest.approx(-1.5, abs=1e-9)


def test_rollback_redoes_a_refused_macro_step_from_the_saved_state(fmu, monkeypatch):
    """A macro step the FMU refuses once (a Discard injected at t = 1 s) is redone from the FMU
    state saved before it, in two sub-steps: the run completes, the retry is recorded, and the
    result equals the undisturbed run to 1e-12 (two held half steps make the same internal
    steps of 0.01 s as one); without rollback the run stops there."""
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave

    sc = dataclasses.replace(load_scenario(SCENARIOS / "flying_wing_gust.toml"), duration_s=3.0)
    ref = run(sc, fmu_path=fmu, progress=False)
    real = FMU2Slave.doStep
    state = {"armed": True}

    def flaky(self, currentCommunicationPoint, communicationStepSize, noSetFMUStatePriorToCurrentPoint=True):
        if state["armed"] and abs(currentCommunicationPoint - 1.0) < 1e-9 and communicationStepSize > 0.09:
            state["armed"] = False
            raise FMICallException("fmi2DoStep", 2)  # fmi2Discard
        return real(self, currentCommunicationPoint, communicationStepSize, noSetFMUStatePriorToCurrentPoint)

    monkeypatch.setattr(FMU2Slave, "doStep", flaky)
    rec = run(sc, fmu_path=fmu, progress=False)
    assert rec.status == "ok" and rec.retries == [(pytest.approx(1.0), 2)]
    for k in ("airspeed_m_s", "pitch_rad", "tip_dz_wing_m"):
        np.testing.assert_allclose(rec.outputs[k], ref.outputs[k], rtol=0, atol=1e-12)
    state["armed"] = True
    stopped = run(dataclasses.replace(sc, rollback=False), fmu_path=fmu, progress=False)
    assert stopped.status == "stopped" and stopped.time_s[-1] == pytest.approx(1.0)


def test_recorded_signals_chosen_by_the_scenario(fmu, tmp_path):
    """``record`` keeps time, the main signals and the listed ones in the CSV; an unknown name
    is refused with the FMU's signals listed."""
    sc = scenario_from_dict({"scenario": {"fmu": str(fmu), "duration_s": 0.3, "record": ["q_rad_s", "flap_rad"]}})
    rec = run(sc, out=tmp_path / "r.csv", progress=False)
    with (tmp_path / "r.csv").open() as fh:
        header = fh.readline().strip().split(",")
    assert header[:3] == ["time_s", "altitude_m", "airspeed_m_s"] and "q_rad_s" in header and "flap_rad" in header
    assert "root_M1_wing_Nm" not in header and "tip_dz_wing_m" in header
    assert rec.outputs["root_M1_wing_Nm"].shape == rec.time_s.shape  # the Recording keeps everything
    bad = scenario_from_dict({"scenario": {"fmu": str(fmu), "duration_s": 0.3, "record": ["q_deg_s"]}})
    with pytest.raises(ConfigError, match="q_deg_s") as e:
        run(bad, progress=False)
    assert e.value.key == "scenario.record"
    with pytest.raises(ConfigError, match="list of signal names"):
        scenario_from_dict({"scenario": {"fmu": str(fmu), "duration_s": 0.3, "record": "q_rad_s"}})


def test_recording_plot_leaves_the_pyplot_backend_alone(tmp_path):
    """Recording.plot draws on a stand-alone figure: a notebook's (here: the svg) pyplot backend
    stays; the renamed time attribute names its new name; an input the run never set (the
    throttle without JSBSim's motors) has no column in the CSV."""
    import matplotlib

    from cosim.recording import Recording

    n = 4
    z = np.linspace(0.0, 1.0, n)
    rec = Recording(time_s=0.1 * np.arange(n), altitude_m=z, airspeed_m_s=z, alpha_rad=z, pitch_rad=z,
                    tip_dz_wing_m=z, thrust_N=z, density_kg_m3=z, inputs={"throttle": np.full(n, np.nan)},
                    status="stopped", message="test")
    before = matplotlib.get_backend()
    matplotlib.use("svg")
    try:
        rec.plot(tmp_path / "r.png")
        assert matplotlib.get_backend() == "svg"
    finally:
        matplotlib.use(before)
    assert (tmp_path / "r.png").stat().st_size > 1000
    with pytest.raises(AttributeError, match="time_s"):
        rec.time
    rec.to_csv(tmp_path / "r.csv")
    rows = list(csv.DictReader((tmp_path / "r.csv").open()))
    assert rows[0]["time_s"] == "0.0" and "throttle" not in rows[0]


def test_recording_carries_the_validity_of_the_fmu(fmu, tmp_path, capsys, monkeypatch):
    """A 12 m/s 1-cos updraft of 20 m (flying_wing_gust.toml scaled up) takes the flying wing's
    strips past the attached range (15 deg, no airfoil table): the recording holds the FMU's
    max_alpha_wing_rad, its validity report says when (the first macro-step boundary past
    alpha_stall_rad, where the FMU logged its one warning) and the CLI warns."""
    sc = load_scenario(SCENARIOS / "flying_wing_gust.toml")
    sc = dataclasses.replace(sc, duration_s=3.0, gust=dataclasses.replace(sc.gust, amplitude_m_s=12.0))
    rec = run(sc, fmu_path=fmu, progress=False)
    a = rec.outputs["max_alpha_wing_rad"]
    stall = np.radians(15.0)
    v = rec.validity.surfaces["wing"]
    assert (v.low_rad, v.high_rad) == pytest.approx((-stall, stall), abs=1e-15)
    k = int(np.nonzero(np.abs(a) > stall)[0][0])
    assert v.first_outside_s == pytest.approx(rec.time_s[k], abs=1e-12)
    assert v.max_abs_alpha_rad == pytest.approx(np.max(np.abs(a)), abs=1e-15)
    assert not rec.validity.ok and rec.validity.sideslip_first_outside_s is None
    assert len(rec.validity_log) == 1 and "surface 'wing'" in rec.validity_log[0]
    t_log = float(rec.validity_log[0].split("from t = ")[1].split(" s")[0])
    assert t_log == pytest.approx(rec.time_s[k], abs=1e-9)  # logged at the end of the same macro step
    # a calm start stays within: the same run's first second
    assert np.all(np.abs(a[rec.time_s < 1.0]) < stall)
    # the CLI reports it, and the CSV carries the output
    import cosim.master as master

    monkeypatch.setattr(master, "fmu_for", lambda aircraft, cache_dir=None, **condition: fmu)
    p = tmp_path / "gust8.toml"
    p.write_text((SCENARIOS / "flying_wing_gust.toml").read_text().replace("amplitude_m_s = 1.0", "amplitude_m_s = 12.0")
                 .replace("duration_s = 6.0", "duration_s = 3.0").replace('"../flying_wing.toml"',
                                                                         f'"{FLYING_WING.as_posix()}"'))
    out = tmp_path / "g.csv"
    assert main(["run", str(p), "--out", str(out), "--no-progress"]) == 0
    assert "cosim: warning: surface 'wing': angle of attack outside" in capsys.readouterr().err
    assert "max_alpha_wing_rad" in out.read_text().splitlines()[0]
