"""The native FMUs (FMI 2.0 and 3.0 co-simulation, compiled engine + C wrapper, no Python inside),
exercised through fmpy: packaging, equality with flexbeam.simulate, and the FMI semantics the
standards ask for (docs/references.md [FMI2] section 4.2.4 and [FMI3] section 4.2: state machines, status
codes; every refusal logged with a reason).

The FMUs are built once per session (tests/conftest.py) in a folder whose path has spaces.
"""
from __future__ import annotations

import ctypes
import math
import pickle
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")

from fmpy import read_model_description  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

import flexbeam  # noqa: E402
from flexbeam.fmu.fmu_slave import FMUSlave  # noqa: E402
from flexbeam.engine.system import System  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from fmi3_slave import FMU3Instance  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
FLYING_WING = ROOT / "examples" / "flying_wing.toml"
CONVENTIONAL = ROOT / "examples" / "conventional.toml"
VERSIONS = [2, 3]
DISCARD, ERROR = 2, 3
NAMES = ["airspeed_m_s", "pitch_rad", "tip_dz_wing_m", "alpha_rad", "w_m_s", "q_rad_s", "north_m", "altitude_m",
         "root_M2_wing_Nm"]


@pytest.fixture(scope="module")
def reference():
    """The flying wing's system with the inertial axes (as in the FMU) and its trim."""
    system = System(flexbeam.load_aircraft(FLYING_WING), inertial_axes=True)
    return system, flexbeam.trim(system)


def open_instance(built, version, name="i", aircraft="flying_wing", parameters=None, init=True):
    """An instance of the built FMU (FMUSlave for 2.0, FMU3Instance for 3.0), initialised."""
    d = built.unzipped(aircraft, version)
    s = FMUSlave(d, name) if version == 2 else FMU3Instance(d, name)
    if init:
        s.initialize(parameters or {})
    return s


def do_step(s, version, t, h):
    """doStep through fmpy; returns the FMI status (0 OK) instead of raising."""
    try:
        s.fmu.doStep(t, h)
        return 0
    except FMICallException as exc:
        return exc.status


def logged(s, status, pattern):
    return any(st == status and re.search(pattern, m) for st, m in s.log)


def state_calls(s, version):
    f = s.fmu
    if version == 2:
        return f.getFMUstate, f.setFMUstate, f.freeFMUstate, f.serializeFMUstate, f.deSerializeFMUstate
    return f.getFMUState, f.setFMUState, f.freeFMUState, f.serializeFMUState, f.deserializeFMUState


# ----------------------------------------------------------------------------- packaging
@pytest.mark.parametrize("version", VERSIONS)
def test_fmu_validates_and_declares_only_what_works(built, version):
    path = built.fmu("flying_wing", version)
    assert validate_fmu(str(path)) == []
    md = read_model_description(str(path))
    assert md.fmiVersion == f"{version}.0"
    from xml.etree import ElementTree as ET

    cs = ET.fromstring(zipfile.ZipFile(path).read("modelDescription.xml")).find("CoSimulation").attrib
    assert cs["needsExecutionTool"] == "false" and cs["canBeInstantiatedOnlyOncePerProcess"] == "false"
    if version == 2:
        flags = ("canGetAndSetFMUstate", "canSerializeFMUstate")
        assert cs["providesDirectionalDerivative"] == "false"
    else:
        flags = ("canGetAndSetFMUState", "canSerializeFMUState")
        assert cs["hasEventMode"] == "false" and cs["providesAdjointDerivatives"] == "false"
        assert cs["providesDirectionalDerivatives"] == "false"
    assert all(cs[f] == "true" for f in flags)


@pytest.mark.parametrize("version", VERSIONS)
def test_variables_come_from_the_aircraft_file(built, version, reference):
    md = read_model_description(str(built.fmu("flying_wing", version)))
    by = {v.name: v for v in md.modelVariables}
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    assert inputs == ["flap_rad", "thrust_motor_N", "density_kg_m3", "wind_north_m_s", "wind_east_m_s",
                      "wind_down_m_s"]
    for name in NAMES + ["roll_rad", "yaw_rad", "beta_rad", "load_factor", "root_M1_wing_Nm"]:
        assert by[name].causality == "output", name
    assert {"internal_step_s", "initial_altitude_m", "trim_airspeed_m_s"} <= {
        v.name for v in md.modelVariables if v.causality == "parameter"}
    flap = by["flap_rad"]
    assert flap.unit == "rad" and float(flap.min) == -0.5 and float(flap.max) == 0.5  # the file's limits
    assert by["root_M2_wing_Nm"].unit == "N.m" and by["airspeed_m_s"].unit == "m/s"
    assert float(by["flap_rad"].start) == pytest.approx(reference[1].controls_rad["flap"], abs=1e-15)
    for name in ("trim_flap_rad", "trim_pitch_rad", "trim_alpha_rad", "trim_thrust_N"):  # the trim at initialisation
        assert by[name].causality == "calculatedParameter" and by[name].variability == "fixed", name
    if version == 3:
        assert by["time"].causality == "independent" and by["time"].valueReference == 0


@pytest.mark.parametrize("version", VERSIONS)
def test_declared_limits_are_the_accepted_ones(built, version):
    """Issue 26 item 10: every output has a unit (load_factor: "1", dimensionless); the declared
    min and max of the parameters are values setReal accepts (trim_* declared min 0 and refused
    0 before), and just beyond them are refused; internal_step_s has a declared max."""
    from xml.etree import ElementTree as ET

    md = read_model_description(str(built.fmu("flying_wing", version)))
    by = {v.name: v for v in md.modelVariables}
    assert by["load_factor"].unit == "1"
    root = ET.fromstring(zipfile.ZipFile(built.fmu("flying_wing", version)).read("modelDescription.xml"))
    assert any(u.attrib["name"] == "1" for u in root.iter("Unit"))
    assert all(v.unit for v in md.modelVariables if v.causality == "output")
    limits = {"internal_step_s": (1e-9, 1.0), "trim_airspeed_m_s": (0.1, None), "trim_density_kg_m3": (1e-6, None)}
    for name, (lo, hi) in limits.items():
        assert float(by[name].min) == lo and (hi is None and by[name].max is None or float(by[name].max) == hi), name
        for value, ok in [(lo, True), (lo * (1 - 1e-9), False)] + ([(hi, True), (hi * (1 + 1e-9), False)] if hi else []):
            s = open_instance(built, version, init=False)
            try:
                vr = s.vr[name]
                try:
                    (s.fmu.setReal if version == 2 else s.fmu.setFloat64)([vr], [value])
                    status = 0
                except FMICallException as exc:
                    status = exc.status
                assert status == (0 if ok else ERROR), (name, value)
            finally:
                s.close()


@pytest.mark.parametrize("version", VERSIONS)
def test_binary_needs_only_libc_and_libm_and_exports_only_fmi(built, version):
    d = built.unzipped("flying_wing", version)
    bins = [p for p in (d / "binaries").rglob("*") if p.is_file()]
    assert len(bins) == 1, bins  # only the platform built and tested here
    if not sys.platform.startswith("linux") or shutil.which("readelf") is None:
        pytest.skip("reads ELF dynamic sections")
    dyn = subprocess.run(["readelf", "-d", str(bins[0])], capture_output=True, text=True, check=True).stdout
    needed = set(re.findall(r"\(NEEDED\)\s+Shared library: \[([^\]]+)\]", dyn))
    assert needed <= {"libc.so.6", "libm.so.6"}, needed
    syms = subprocess.run(["nm", "-D", "--defined-only", str(bins[0])], capture_output=True, text=True,
                          check=True).stdout.split("\n")
    exported = [ln.split()[-1] for ln in syms if ln.strip() and ln.split()[1] in "TDBR"]
    assert exported and all(s.startswith(f"fmi{version}") for s in exported), exported
    names = zipfile.ZipFile(built.fmu("flying_wing", version)).namelist()
    assert not [n for n in names if n.endswith((".py", ".pyc", ".json"))]  # no Python inside


@pytest.mark.parametrize("version", VERSIONS)
def test_sources_compile_into_a_binary_that_runs_the_same(built, version, tmp_path):
    """What the sources folder is for: an importer compiles the listed files with the standard
    FMI headers (shipped in sources/include/fmi2 or fmi3) into a shared library (the standard names:
    FMI*_OVERRIDE_FUNCTION_PREFIX) and gets the same results."""
    from flexbeam.engine.build import compiler

    d = tmp_path / "copy"
    shutil.copytree(built.unzipped("flying_wing", version), d)
    if version == 2:
        md = (d / "modelDescription.xml").read_text()
        files = re.findall(r'<File name="([^"]+)"', md)
    else:
        files = re.findall(r'<SourceFile name="([^"]+)"', (d / "sources" / "buildDescription.xml").read_text())
    assert "fmi/fmi_common.c" in files and f"fmi/fmi{version}Functions.c" in files
    binary = next(p for p in (d / "binaries").rglob("*") if p.is_file())
    binary.unlink()
    subprocess.run([*compiler().split(), "-shared", "-std=c99", "-O2", "-fPIC", "-fvisibility=hidden", "-Wall",
                    "-Wextra", "-Werror", f"-DFMI{version}_OVERRIDE_FUNCTION_PREFIX",
                    f"-I{d / 'sources' / 'include' / f'fmi{version}'}", *[str(d / "sources" / f) for f in files], "-o",
                    str(binary), "-lm"], check=True)

    def run(unzipped):
        s = FMUSlave(unzipped, "src") if version == 2 else FMU3Instance(unzipped, "src")
        try:
            s.initialize()
            s.set(flap_rad=s.value("flap_rad") + 0.01)
            for _ in range(5):
                s.step(0.02)
            return s.get(NAMES)
        finally:
            s.close()

    np.testing.assert_array_equal(run(d), run(built.unzipped("flying_wing", version)))


def test_build_refuses_a_clamped_structure_without_aerodynamics(tmp_path):
    """A clamped file builds a wind-tunnel FMU (below); without aerodynamics there is nothing
    to run in the tunnel: refused with the file and key, nothing written."""
    from flexbeam.fmu import build_fmu

    with pytest.raises(flexbeam.ConfigError, match="needs aerodynamics") as err:
        build_fmu(ROOT / "examples" / "verification" / "hale_cantilever.toml", tmp_path / "beam.fmu")
    assert "hale_cantilever.toml" in str(err.value)
    assert not (tmp_path / "beam.fmu").exists()


# ----------------------------------------------------------------------------- runs
def _simulate_reference(reference, inputs, t_end, dt=0.01):
    """flexbeam.simulate on the native engine: the FMU's names, axes and units."""
    system, tr = reference
    return flexbeam.simulate(system, tr, t_end=t_end, dt=dt, inputs=inputs, engine="native").outputs


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("h", [0.01, 0.1])
def test_steps_equal_simulate_on_the_native_engine(built, version, reference, tmp_path, monkeypatch, h):
    """1 s with the flap +0.01 rad from 0.3 s, in communication steps of one or ten internal
    steps (0.01 s): equal to simulate at 0.01 s to 1e-9."""
    tol = 1e-9
    monkeypatch.chdir(tmp_path)  # run from another folder
    _, tr = reference
    flap0 = tr.controls_rad["flap"]
    n = int(round(1.0 / h))
    s = open_instance(built, version)
    try:
        assert s.value("trim_flap_rad") == pytest.approx(flap0, abs=1e-15)
        got = [s.get(NAMES)]
        for i in range(n):
            if abs(i * h - 0.3) < 1e-9:
                s.set(flap_rad=flap0 + 0.01)
            s.step(h)
            got.append(s.get(NAMES))
    finally:
        s.close()
    ref = _simulate_reference(reference, {"flap_rad": lambda t: flap0 + (0.01 if t > 0.3 + 1e-9 else 0.0)}, 1.0)
    got = np.array(got)
    k = int(round(h / 0.01))
    for j, name in enumerate(NAMES):
        r = np.asarray(ref[name])[::k]
        np.testing.assert_allclose(got[:, j], r, rtol=tol, atol=tol * max(1.0, np.abs(r).max()), err_msg=name)
    assert abs(got[-1, 1] - got[0, 1]) > 1e-3  # the flap did something


@pytest.mark.parametrize("version", VERSIONS)
def test_fmpy_simulate_from_another_folder_saves_a_result(built, version, tmp_path):
    """The FMU page's command line (docs/fmu.md): `fmpy simulate` prints or saves a result."""
    out = tmp_path / "result.csv"
    cmd = [sys.executable, "-m", "fmpy", "simulate", str(built.fmu("flying_wing", version)),
           "--stop-time", "0.5", "--output-interval", "0.1", "--output-file", str(out)]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert proc.returncode == 0, proc.stderr
    header = out.read_text().splitlines()[0]
    assert "airspeed_m_s" in header and "pitch_rad" in header
    r = np.genfromtxt(out, delimiter=",", names=True)
    assert r["time"][-1] == pytest.approx(0.5)
    np.testing.assert_allclose(r["airspeed_m_s"], 20.0, atol=1e-6)  # the trim holds


def test_two_fmus_and_two_instances_in_one_process_are_independent(built, reference):
    """Two different FMUs (flying wing, conventional) and two instances of one, interleaved: each
    equals its run alone (hidden symbols, no shared state)."""
    def alone(aircraft, flap):
        s = open_instance(built, 2, "alone", aircraft)
        try:
            if flap:
                s.set(flap_rad=s.value("flap_rad") + flap)
            for _ in range(4):
                s.step(0.05)
            return s.get(["airspeed_m_s", "pitch_rad", "altitude_m"])
        finally:
            s.close()

    a = open_instance(built, 2, "a")
    b = open_instance(built, 2, "b")
    c = open_instance(built, 2, "c", "conventional")
    try:
        a.set(flap_rad=a.value("flap_rad") + 0.02)
        for _ in range(4):
            for s in (a, b, c):
                s.step(0.05)
        got = [s.get(["airspeed_m_s", "pitch_rad", "altitude_m"]) for s in (a, b, c)]
    finally:
        for s in (a, b, c):
            s.close()
    np.testing.assert_array_equal(got[0], alone("flying_wing", 0.02))
    np.testing.assert_array_equal(got[1], alone("flying_wing", 0.0))
    np.testing.assert_array_equal(got[2], alone("conventional", 0.0))
    assert got[0][1] != got[1][1]


# ----------------------------------------------------------------------------- the state machine
@pytest.mark.parametrize("version", VERSIONS)
def test_calls_out_of_order_are_errors(built, version):
    s = open_instance(built, version, init=False)
    try:
        assert do_step(s, version, 0.0, 0.01) == ERROR  # before initialisation
        assert logged(s, ERROR, r"DoStep may not be called in state 'instantiated'")
    finally:
        s.close()
    s = open_instance(built, version)
    try:
        s.step(0.01)
        s.fmu.terminate()
        assert do_step(s, version, 0.01, 0.01) == ERROR  # after terminate
        assert logged(s, ERROR, r"DoStep may not be called in state 'terminated'")
        s._live = False
        s.fmu.freeInstance()
    finally:
        s.close()


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("t, h, why", [(math.nan, 0.01, "must be finite"), (0.0, -0.01, "step >= 0"),
                                       (0.0, math.nan, "must be finite"), (0.5, 0.01, "the FMU is at t = 0")])
def test_bad_times_and_steps_are_errors(built, version, t, h, why):
    s = open_instance(built, version)
    try:
        assert do_step(s, version, t, h) == ERROR
        assert logged(s, ERROR, why)
    finally:
        s.close()


@pytest.mark.parametrize("version", VERSIONS)
def test_a_tiny_step_advances_time_with_the_state_held(built, version):
    """OMSimulator ends runs with a ~6e-14 s step: accepted, the state held."""
    s = open_instance(built, version)
    try:
        s.step(0.01)
        before = s.get(NAMES)
        assert do_step(s, version, 0.01, 6e-14) == 0
        np.testing.assert_array_equal(s.get(NAMES), before)
        assert do_step(s, version, 0.01 + 6e-14, 0.01) == 0  # time moved on by the tiny step
        if version == 2:
            assert s.fmu.getRealStatus(2) == pytest.approx(0.02 + 6e-14, abs=1e-15)  # fmi2LastSuccessfulTime
        else:
            assert s.fmu.getFloat64([0])[0] == pytest.approx(0.02 + 6e-14, abs=1e-15)
    finally:
        s.close()


@pytest.mark.parametrize("version", VERSIONS)
def test_reset_starts_the_run_again(built, version):
    def run(s):
        s.set(flap_rad=s.value("trim_flap_rad") + 0.02)
        for _ in range(5):
            s.step(0.02)
        return s.get(NAMES)

    s = open_instance(built, version)
    try:
        first = run(s)
        s.fmu.reset()
        s.initialize()  # the same instance, from the start again
        assert s.value("flap_rad") == s.value("trim_flap_rad")  # inputs back at their start values
        np.testing.assert_array_equal(run(s), first)
    finally:
        s.close()


@pytest.mark.parametrize("version", VERSIONS)
def test_a_wrong_guid_is_refused(built, version):
    d = built.unzipped("flying_wing", version)
    md = read_model_description(str(d))
    log = []
    if version == 2:
        from fmpy.fmi2 import FMU2Slave

        f = FMU2Slave(guid="{00000000-0000-0000-0000-000000000000}", unzipDirectory=str(d),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="g")
        with pytest.raises(Exception):
            f.instantiate(loggingOn=True, callbacks=None)
    else:
        from fmpy.fmi3 import FMU3Slave

        f = FMU3Slave(guid="{00000000-0000-0000-0000-000000000000}", unzipDirectory=str(d),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="g")
        with pytest.raises(Exception):
            f.instantiate(loggingOn=True, logMessage=lambda env, st, cat, msg: log.append(msg.decode()))
        assert any("instantiation token" in m and "not this FMU" in m for m in log), log


@pytest.mark.parametrize("version", VERSIONS)
def test_fixed_parameters_are_refused_after_initialisation(built, version):
    s = open_instance(built, version)
    try:
        with pytest.raises(FMICallException) as err:
            s.set(internal_step_s=0.005)
        assert err.value.status == ERROR
        assert logged(s, ERROR, "internal_step_s' is fixed: it can be set only before exitInitializationMode")
    finally:
        s.close()


@pytest.mark.parametrize("version", VERSIONS)
def test_parameters_act(built, version, reference):
    """internal_step_s changes the march (compared with simulate at that step), initial_altitude_m
    offsets the altitude."""
    s = open_instance(built, version, parameters={"internal_step_s": 0.005, "initial_altitude_m": 1000.0})
    try:
        _, tr = reference
        s.set(flap_rad=tr.controls_rad["flap"] + 0.01)
        for _ in range(4):
            s.step(0.01)
        got = s.get(["pitch_rad", "altitude_m"])
    finally:
        s.close()
    flap0 = tr.controls_rad["flap"]
    ref = _simulate_reference(reference, {"flap_rad": lambda t: flap0 + (0.01 if t > 1e-9 else 0.0)}, 0.04, dt=0.005)
    assert got[0] == pytest.approx(ref["pitch_rad"][-1], abs=1e-9)
    assert got[1] == pytest.approx(1000.0 + ref["altitude_m"][-1], abs=1e-9)


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("inputs, what", [({"flap_rad": math.nan}, "flap_rad' = nan"),
                                          ({"flap_rad": 0.6}, r"flap_rad' = 0.6 is outside its limits \[-0.5, 0.5\]"),
                                          ({"density_kg_m3": -0.1}, "density_kg_m3' = -0.1 is outside"),
                                          ({"wind_east_m_s": math.inf}, "wind_east_m_s' = inf")])
def test_inputs_outside_limits_are_discarded_at_the_step(built, version, reference, inputs, what):
    s = open_instance(built, version)
    get, set_, free, _, _ = state_calls(s, version)
    try:
        s.step(0.1)
        before = s.get(NAMES)
        saved = get()
        s.set(**inputs)  # accepted here, refused by the step that would use it
        assert do_step(s, version, 0.1, 0.1) == DISCARD
        assert logged(s, DISCARD, what + ".*the step was not taken")
        np.testing.assert_array_equal(s.get(NAMES), before)  # nothing moved
        if version == 2:  # stepFailed: only a restored state steps again (FMI 2.0 state machine)
            assert do_step(s, version, 0.1, 0.1) == ERROR
            set_(saved)
        else:  # FMI 3.0 stays in Step Mode
            _, tr = reference
            s.set(flap_rad=tr.controls_rad["flap"], density_kg_m3=tr.density_kg_m3, wind_east_m_s=0.0)
        free(saved)
        assert do_step(s, version, 0.1, 0.1) == 0
        assert s.value("airspeed_m_s") == pytest.approx(20.0, abs=1e-6)
    finally:
        s.close()


@pytest.mark.parametrize("version", VERSIONS)
def test_inputs_outside_limits_at_initialisation_are_an_error_not_a_warning(built, version):
    s = open_instance(built, version, init=False)
    try:
        s.set(flap_rad=0.7)
        with pytest.raises(FMICallException) as err:
            s.initialize()
        assert err.value.status == ERROR
        assert logged(s, ERROR, r"flap_rad' = 0.7 is outside its limits .*initial inputs must be within them")
    finally:
        s.close()


@pytest.mark.parametrize("version", VERSIONS)
def test_a_numerical_failure_is_discarded_at_the_last_successful_time(built, version):
    s = open_instance(built, version)
    get, set_, free, _, _ = state_calls(s, version)
    try:
        s.step(0.1)
        saved = get()
        s.set(wind_down_m_s=-1e5)  # an absurd updraft: Newton fails at every step size
        if version == 2:
            assert do_step(s, version, 0.1, 0.1) == DISCARD
            last = s.fmu.getRealStatus(2)  # fmi2LastSuccessfulTime
        else:
            assert do_step(s, version, 0.1, 0.1) == DISCARD
            last = s.fmu.getFloat64([0])[0]  # time: the last successful time
        assert 0.1 <= last < 0.2
        assert logged(s, DISCARD, r"doStep from t = 0.1 s over 0.1 s failed at t = .*restore a saved FMU state")
        set_(saved)
        free(saved)
        s.set(wind_down_m_s=0.0)
        assert do_step(s, version, 0.1, 0.1) == 0
        assert s.value("airspeed_m_s") == pytest.approx(20.0, abs=1e-6)
    finally:
        s.close()


# ----------------------------------------------------------------------------- FMU state
@pytest.mark.parametrize("version", VERSIONS)
def test_state_save_restore_and_serialise_reproduce(built, version, reference):
    _, tr = reference
    flap0 = tr.controls_rad["flap"]
    s = open_instance(built, version)
    get, set_, free, ser, deser = state_calls(s, version)
    try:
        s.set(flap_rad=flap0 + 0.02)
        for _ in range(3):
            s.step(0.05)
        state = get()
        t_saved = s.time_s

        def run():
            out = []
            for i in range(6):
                if i == 2:
                    s.set(flap_rad=flap0 - 0.01, wind_down_m_s=-0.5)
                s.step(0.05)
                out.append(s.get(NAMES))
            return np.array(out)

        first = run()
        set_(state)
        s.time_s = t_saved
        assert s.value("flap_rad") == flap0 + 0.02  # the inputs are part of the state
        np.testing.assert_array_equal(run(), first)
        blob = bytes(ser(state))
        again = deser(blob)
        set_(again)
        s.time_s = t_saved
        np.testing.assert_array_equal(run(), first)  # bit-identical through the bytes too
        free(again)
        free(state)
    finally:
        s.close()


@pytest.mark.parametrize("version", VERSIONS)
def test_garbage_or_truncated_state_bytes_are_errors_never_code(built, version, tmp_path):
    s = open_instance(built, version)
    get, set_, free, ser, deser = state_calls(s, version)
    try:
        state = get()
        blob = bytes(ser(state))
        free(state)
        marker = tmp_path / "pwned"

        class Evil:
            def __reduce__(self):
                return (Path.touch, (marker,))

        flipped = [bytes(blob[:k]) + bytes([blob[k] ^ 0x10]) + bytes(blob[k + 1:])
                   for k in (0, 9, 20, 40, len(blob) // 2, len(blob) - 1)]
        for bad in [b"", blob[:10], blob[:-1], blob + b"\0", pickle.dumps(Evil()), b"\x80" * len(blob), *flipped]:
            with pytest.raises(FMICallException) as err:
                deser(bad)
            assert err.value.status == ERROR
        assert not marker.exists()
        msgs = " | ".join(m for st, m in s.log if st == ERROR)
        for why in ("not a flexbeam FMU state", "wrong size", "checksum mismatch"):
            assert why in msgs, msgs
    finally:
        s.close()


def test_resource_uris_are_decoded(built):
    """fmi2Instantiate with the URI forms hosts send: percent-encoded (a space), file:/,
    file:///, file://localhost/; another host or scheme is refused."""
    d = built.unzipped("flying_wing", 2)
    md = read_model_description(str(d))
    lib = ctypes.CDLL(str(next(p for p in (d / "binaries").rglob("*") if p.is_file())))
    lib.fmi2Instantiate.restype = ctypes.c_void_p
    lib.fmi2Instantiate.argtypes = [ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p, ctypes.c_void_p,
                                    ctypes.c_int, ctypes.c_int]
    lib.fmi2FreeInstance.argtypes = [ctypes.c_void_p]
    res = (d / "resources").resolve().as_posix()
    assert " " in res
    enc = res.replace(" ", "%20")
    good = [f"file://{enc}", f"file:{enc}", f"file://localhost{enc}", f"file://{res}", f"file://{enc}/"]
    for uri in good:
        c = lib.fmi2Instantiate(b"u", 1, md.guid.encode(), uri.encode(), None, 0, 0)
        assert c, uri
        lib.fmi2FreeInstance(c)
    for uri in (f"file://otherhost{enc}", f"http://localhost{enc}", f"file://{enc}%2"):
        assert not lib.fmi2Instantiate(b"u", 1, md.guid.encode(), uri.encode(), None, 0, 0), uri


# ----------------------------------------------------------------------------- derivatives
@pytest.mark.parametrize("version", VERSIONS)
def test_directional_derivatives_are_not_provided(built, version):
    """The standard partials of the declared model structure (outputs with dependencies="", no
    direct feedthrough) are zero in step mode; the FMU declares providesDirectionalDerivative(s)
    false and refuses the call with the reason, instead of answering with another quantity (the
    response after the next step, which flexbeam.linear.fmu_linear measures).  Issue 26 item 10."""
    from xml.etree import ElementTree as ET

    root = ET.fromstring(zipfile.ZipFile(built.fmu("flying_wing", version)).read("modelDescription.xml"))
    flag = "providesDirectionalDerivative" if version == 2 else "providesDirectionalDerivatives"
    assert root.find("CoSimulation").attrib[flag] == "false"
    deps = [u.attrib.get("dependencies") for u in root.iter("Unknown" if version == 2 else "Output")
            if u in list(root.find("ModelStructure").find("Outputs") if version == 2 else root.find("ModelStructure"))]
    assert deps and all(d == "" for d in deps)  # no output depends directly on an input
    s = open_instance(built, version)
    try:
        vr = s.vr
        with pytest.raises(FMICallException) as err:
            if version == 2:
                s.fmu.getDirectionalDerivative([vr["pitch_rad"]], [vr["flap_rad"]], [1.0])
            else:
                s.fmu.getDirectionalDerivative([vr["pitch_rad"]], [vr["flap_rad"]], [1.0], 1)
        assert err.value.status == ERROR
        assert logged(s, ERROR, "DirectionalDerivative.*is false")
        s.step(0.01)  # the instance goes on
    finally:
        s.close()


def test_fmu_step_ratio_runs(built):
    from flexbeam.fmu import fmu_step_ratio

    r = fmu_step_ratio(FLYING_WING, built.fmu("flying_wing", 2), n_steps=5, repeats=2, details=True)
    assert r["ratio"] > 0 and r["real_time_factor"] > 0 and r["read_outputs"]


@pytest.mark.parametrize("version", VERSIONS)
def test_a_null_instance_is_an_error_not_a_crash(built, version):
    d = built.unzipped("flying_wing", version)
    lib = ctypes.CDLL(str(next(p for p in (d / "binaries").rglob("*") if p.is_file())))
    v = f"fmi{version}"
    for name, args in (("DoStep", (ctypes.c_double(0.0), ctypes.c_double(0.01), ctypes.c_int(1))),
                       ("Terminate", ()), ("Reset", ()), ("ExitInitializationMode", ())):
        if version == 3 and name == "DoStep":
            args = (*args, None, None, None, None)
        assert getattr(lib, v + name)(None, *args) == ERROR, name
    getattr(lib, v + "FreeInstance")(None)


# ----------------------------------------------------------------------------- a clamped wing
TUNNEL_NAMES = ["tip_dz_wing_m", "root_M1_wing_Nm", "root_M2_wing_Nm", "root_M3_wing_Nm", "north_m", "pitch_rad"]


@pytest.mark.parametrize("version", VERSIONS)
def test_a_clamped_wing_fmu_is_a_wind_tunnel_model_equal_to_simulate(built, version):
    """The clamped HALE wing (examples/hale_wing.toml, 25 m/s tunnel flow): the FMU starts from
    the static aeroelastic equilibrium (flexbeam.solve_static), has no trim variables, and its
    march through a wind_down_m_s input (an updraft of 0.5 m/s added to the tunnel flow from
    0.1 s) equals flexbeam.simulate(engine="native") on the same input to 1e-9."""
    tol = 1e-9
    system = System(flexbeam.load_aircraft(ROOT / "examples" / "hale_wing.toml"), inertial_axes=True)
    md = read_model_description(str(built.fmu("hale_wing", version)))
    names = {v.name: v for v in md.modelVariables}
    assert not any(n.startswith("trim_") for n in names)
    assert float(names["tunnel_airspeed_m_s"].start) == pytest.approx(25.0)
    assert float(names["tunnel_airspeed_m_s"].min) == 0.1  # declared = what setReal accepts (issue 26 item 10)
    assert {"wind_north_m_s", "wind_east_m_s", "wind_down_m_s", *TUNNEL_NAMES} <= set(names)
    assert float(names["wind_down_m_s"].start) == 0.0  # a gust on top of the tunnel flow
    st = flexbeam.solve_static(system)
    s = open_instance(built, version, aircraft="hale_wing", parameters={"tunnel_airspeed_m_s": 30.0})
    try:  # another tunnel speed: the equilibrium re-solved in C at initialisation, at rest there
        at30 = [s.get(TUNNEL_NAMES)]
        for _ in range(5):
            s.step(0.01)
            at30.append(s.get(TUNNEL_NAMES))
    finally:
        s.close()
    u30 = st.u.copy()
    u30[system.layout.u_wind] *= 30.0 / 25.0
    st30 = flexbeam.solve_static(system, u=u30, x0=st.x)
    np.testing.assert_allclose(at30[0][3], -float(system.reaction(st30.x, st30.u)[5]), rtol=1e-9)
    np.testing.assert_allclose(np.array(at30), np.tile(at30[0], (6, 1)), rtol=1e-8, atol=1e-8)
    assert abs(at30[0][3] / float(system.reaction(st.x, st.u)[5]) + (30.0 / 25.0) ** 2) < 0.05  # ~ q
    s = open_instance(built, version, aircraft="hale_wing")
    try:
        got = [s.get(TUNNEL_NAMES)]
        h = 0.01
        for i in range(50):
            if i == 10:
                s.set(wind_down_m_s=-0.5)
            s.step(h)
            got.append(s.get(TUNNEL_NAMES))
    finally:
        s.close()
    ref = flexbeam.simulate(system, t_end=0.5, dt=h, engine="native",
                            inputs={"wind_down_m_s": lambda t: -0.5 if t > 0.1 + 1e-9 else 0.0}).outputs
    got = np.array(got)
    for j, name in enumerate(TUNNEL_NAMES):
        r = np.asarray(ref[name])
        np.testing.assert_allclose(got[:, j], r, rtol=tol, atol=tol * max(1.0, np.abs(r).max()), err_msg=name)
    assert np.ptp(got[:, 2]) > 10.0  # the updraft loads the wing
    # the start is the equilibrium: at rest before the gust, the drag's in-plane moment carried
    M3_static = float(system.reaction(st.x, st.u)[5])
    assert abs(M3_static) > 1.0
    np.testing.assert_allclose(got[0, 3], -M3_static, rtol=1e-6)
    np.testing.assert_allclose(got[:11, 1:4], np.tile(got[0, 1:4], (11, 1)), rtol=1e-8, atol=1e-8)
    np.testing.assert_allclose(got[:, 4], 0.0, atol=1e-12)  # a clamped root stays put
