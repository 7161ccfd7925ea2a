"""Regressions for what independent FMI hosts found in the native FMUs (docs/fmu.md,
"Checked with": the FMU Compliance Checker, OMSimulator, fmusim and PyFMI, built by
tools/build_fmu_hosts.sh).  Those hosts are not needed here: each test replays the host's
calls through fmpy (fmusim's state-file sequence also runs in the C host, test_c_host.py).

The standards' rules referred to are [FMI2] section 2.2.8 (ModelStructure: an Unknown
without ``dependencies`` depends on all knowns, an empty list on none), [FMI3] section
2.4.8 (the same for ``Output`` elements) and the FMU state functions of both
(docs/references.md).
"""
from __future__ import annotations

import ctypes
import os
import re
import sys
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import pytest

pytest.importorskip("fmpy")

sys.path.insert(0, str(Path(__file__).resolve().parent))
from fmpy.fmi1 import FMICallException  # noqa: E402
from test_fmu import ERROR, VERSIONS, logged, open_instance, state_calls  # noqa: E402


def _structure(path, version):
    """(outputs, initial unknowns) of ModelStructure as lists of their XML attribute dicts."""
    root = ET.fromstring(zipfile.ZipFile(path).read("modelDescription.xml"))
    ms = root.find("ModelStructure")
    if version == 2:
        return ([u.attrib for u in ms.find("Outputs")], [u.attrib for u in ms.find("InitialUnknowns")])
    return ([u.attrib for u in ms.findall("Output")], [u.attrib for u in ms.findall("InitialUnknown")])


def _nudged(md, name, x):
    """An input value near x, inside its limits."""
    v = next(v for v in md.modelVariables if v.name == name)
    y = x + 0.01 * (1.0 + abs(x))
    hi = float(v.max) if v.max is not None else np.inf
    return y if y <= hi else x - 0.01 * (1.0 + abs(x))


@pytest.mark.parametrize("version", VERSIONS)
def test_outputs_declare_and_have_no_direct_feedthrough(built, version):
    """OMSimulator (an output fed back into an input of another FMU) reported an algebraic loop at
    every step: without ``dependencies`` every output is declared a direct function of every
    input.  Ours are not: an input set at a communication point acts from the next doStep on
    (as in flexbeam.simulate).  So every output declares ``dependencies=""``; this test checks
    the declaration and that it is true (setting every input changes no output before the
    step, and the step then responds), and that the initial unknowns keep the default (in
    initialisation mode the airspeed follows the wind input at once)."""
    path = built.fmu("flying_wing", version)
    outputs, initial = _structure(path, version)
    assert outputs and all(u.get("dependencies") == "" for u in outputs)
    assert initial and all("dependencies" not in u for u in initial)

    s = open_instance(built, version, name="feedthrough", init=False)
    try:
        if version == 2:
            s.fmu.setupExperiment(startTime=0.0)
            s.fmu.enterInitializationMode()
        else:
            s.fmu.enterInitializationMode(startTime=0.0)
        v0 = s.value("airspeed_m_s")
        s.set(wind_north_m_s=1.0)  # a 1 m/s tailwind (flying north) lowers the airspeed by about 1
        assert abs(s.value("airspeed_m_s") - v0) > 0.5  # the initial unknown follows at once
        s.set(wind_north_m_s=0.0)
        s.fmu.exitInitializationMode()
        s.time_s = 0.0
        for _ in range(3):
            s.step(0.01)
        before = s.get(s.outputs)
        s.set(**{n: _nudged(s.md, n, s.value(n)) for n in s.inputs})
        np.testing.assert_array_equal(s.get(s.outputs), before)  # no direct feedthrough
        s.step(0.01)
        after = s.get(s.outputs)
    finally:
        s.close()
    moved = np.abs(after - before) > 1e-9 * (1.0 + np.abs(before))
    assert moved.sum() >= 5  # ... the inputs act at the next step


def _raw_free(s, version):
    """The FMU's freeFMUState function and the instance handle, as the C ABI has them."""
    f = s.fmu
    return (f.fmi2FreeFMUstate if version == 2 else f.fmi3FreeFMUState), f.component


@pytest.mark.parametrize("version", VERSIONS)
def test_free_state_given_the_state_itself_frees_it_without_a_crash(built, version):
    """fmusim 0.0.39 (the FMI Reference FMUs' simulator, --final-fmu-state-file and
    --initial-fmu-state-file) calls freeFMUState(instance, state) instead of (instance, &state):
    the FMU used to free the state's first word and crash (SIGSEGV in fb_state_free).  Now a
    live state passed that way is freed with a logged warning (status OK, fmusim stops at any
    other); a pointer to something that is not a live state is an error, nothing freed."""
    s = open_instance(built, version, name="free")
    try:
        get, set_, free, _, _ = state_calls(s, version)
        raw, inst = _raw_free(s, version)
        s.step(0.01)
        state, spare = get(), get()
        assert raw(inst, ctypes.cast(state, ctypes.POINTER(ctypes.c_void_p))) == 0  # OK, and no crash
        assert logged(s, 1, r"given the FMU state itself instead of the address")
        stranger = ctypes.c_void_p(ctypes.addressof(ctypes.c_double(1.0)))  # *ps is not a state
        with pytest.raises(FMICallException):
            raw(inst, ctypes.byref(stranger))
        assert logged(s, ERROR, r"is not a live FMU state")
        set_(spare)  # out of the error mode through a saved state, as the standards allow
        s.step(0.01)
        free(spare)  # the standard's call frees and clears the variable
        assert spare.value is None
    finally:
        s.close()


@pytest.mark.parametrize("version", VERSIONS)
def test_a_state_set_into_a_fresh_instance_continues_the_run(built, version):
    """fmusim --initial-fmu-state-file: instantiate, deserialise, set the state, doStep (no
    initialisation).  The mode is part of the FMU state (it used to stay 'instantiated', so the
    step was refused): the fresh instance continues bit for bit as the saved run does, with
    the saved parameters (internal_step_s 0.005, not the fresh instance's default)."""
    a = open_instance(built, version, name="saved", parameters={"internal_step_s": 0.005})
    b = open_instance(built, version, name="fresh", init=False)
    try:
        get_a, _, _, ser_a, _ = state_calls(a, version)
        _, set_b, free_b, _, deser_b = state_calls(b, version)
        a.set(flap_rad=a.value("flap_rad") - 0.02)
        for _ in range(5):
            a.step(0.02)
        blob = bytes(ser_a(get_a()))
        state = deser_b(blob)
        set_b(state)
        free_b(state)
        b.time_s = a.time_s
        assert b.value("internal_step_s") == 0.005
        ya, yb = [], []
        for _ in range(5):
            a.step(0.02)
            b.step(0.02)
            ya.append(a.get(a.outputs))
            yb.append(b.get(b.outputs))
        np.testing.assert_array_equal(np.array(yb), np.array(ya))
        assert np.ptp(np.array(ya)[:, a.outputs.index("pitch_rad")]) > 1e-6  # the flap acts
    finally:
        a.close()
        b.close()


@pytest.mark.parametrize("flags, why", [
    ({"eventModeUsed": True}, r"eventModeUsed is true, but this FMU has no event mode"),
    ({"requiredIntermediateVariables": [12, 13]},
     r"requiredIntermediateVariables lists 2 variables, but none of this FMU's has intermediateUpdate = true"),
])
def test_fmi3_instantiation_refuses_event_mode_and_intermediate_variables_with_the_reason(built, flags, why):
    """fmusim --event-mode-used / --record-intermediate-values (the latter passes every output as
    a required intermediate variable): [FMI3] section 4.2 allows neither here (hasEventMode and
    providesIntermediateUpdate are false, no variable has intermediateUpdate = true), so
    instantiation fails, and the message names the argument at fault (it used to blame the
    event mode for both)."""
    from fmpy import read_model_description
    from fmpy.fmi3 import (FMU3Slave, fmi3Boolean, fmi3InstanceEnvironment, fmi3IntermediateUpdateCallback,
                           fmi3LogMessageCallback, fmi3ValueReference)

    d = built.unzipped("flying_wing", 3)
    md = read_model_description(str(d))
    log = []
    f = FMU3Slave(guid=md.guid, unzipDirectory=str(d), modelIdentifier=md.coSimulation.modelIdentifier)
    # fmi3InstantiateCoSimulation called directly: FMPy's instantiate() passes no required
    # intermediate variables before 0.3.32, the oldest FMPy pyproject allows is 0.3.20
    logger = fmi3LogMessageCallback(lambda env, status, cat, msg: log.append(msg.decode()))
    required = flags.get("requiredIntermediateVariables", [])
    refs = (fmi3ValueReference * max(len(required), 1))(*required)
    inst = f.fmi3InstantiateCoSimulation(
        b"refused", md.guid.encode(), (str(d / "resources") + os.sep).encode(), fmi3Boolean(False),
        fmi3Boolean(True), fmi3Boolean(flags.get("eventModeUsed", False)), fmi3Boolean(False),
        refs if required else None, ctypes.c_size_t(len(required)), fmi3InstanceEnvironment(), logger,
        fmi3IntermediateUpdateCallback())
    assert not inst  # instantiation failed
    assert any(re.search(why, m) for m in log), log
    f.freeLibrary()
