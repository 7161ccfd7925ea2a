"""Regressions for what independent FMI hosts found in the native FMUs (fmu_src/README.md,
"Checked with": the FMU Compliance Checker and OMSimulator, built by tools/build_fmu_hosts.sh).
Those hosts are not needed here: each test replays the host's calls through fmpy.

The standards' rules referred to are [FMI2] section 2.2.8 (ModelStructure: an Unknown
without ``dependencies`` depends on all knowns, an empty list on none) and [FMI3] section
2.4.8 (the same for ``Output`` elements); docs/references.md.
"""
from __future__ import annotations

import sys
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import pytest

pytest.importorskip("fmpy")

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_fmu import VERSIONS, open_instance  # noqa: E402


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
