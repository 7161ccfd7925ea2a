"""PyFMI 2.5 checks of flexbeam's FMI 2.0 FMUs (run by tools/build_fmu_hosts.sh with PYFMI=1, in
its own virtual environment: PyFMI 2.5 needs NumPy < 2 and Cython < 3; FMI Library 2.0.3 on
LD_LIBRARY_PATH).  Not part of the test suite.

    python tools/pyfmi_check.py fw2.fmu conv2.fmu hale2.fmu

For each FMU: ``simulate`` 5 s at 0.01 s (result saved as ``<fmu>.pyfmi.npz`` to compare with
FMPy's), then reset, initialise, 100 steps by hand, save the FMU state, move the first control,
100 steps, restore and repeat (equal to the last bit), and that directional derivatives are not
declared (the FMU declares providesDirectionalDerivative false: see fmu_src/README.md).  The FMU is
unpacked under ``$PYFMI_TMP`` (give a path with a space).
"""
import collections
import collections.abc
import os
import sys
import tempfile

collections.MutableSet = collections.abc.MutableSet  # PyFMI 2.5 on Python >= 3.10

import numpy as np  # noqa: E402

np.float = float  # PyFMI 2.5 uses the alias NumPy 1.24 removed

import pyfmi.fmi  # noqa: E402

# PyFMI 2.5's create_temp_dir returns bytes, which its own encode() refuses on Python 3
pyfmi.fmi.create_temp_dir = lambda: tempfile.mkdtemp(prefix="pyfmi ", dir=os.environ.get("PYFMI_TMP"))


def check(path):
    """Run the checks above on the FMI 2.0 FMU at ``path`` and print what they find.

    Parameters
    ----------
    path : str
        The ``.fmu`` file (its results go next to it: ``<path>.pyfmi.npz``, ``.pyfmi.log``).
    """
    # load_fmu passes the unpacked folder as bytes (the same bug): build the CS model directly
    m = pyfmi.fmi.FMUModelCS2(path, log_file_name=path + ".pyfmi.log", log_level=4)
    opts = m.simulate_options()
    opts["ncp"] = 500
    opts["result_handling"] = "memory"
    res = m.simulate(final_time=5.0, options=opts)
    np.savez(path + ".pyfmi.npz", **{n: res[n] for n in ["time"] + list(m.get_output_list())})
    print(path, "simulate: rows", len(res["time"]))
    vr = m.get_variable_valueref
    controls = [n for n in ("flap_rad", "elevator_rad") if n in m.get_model_variables()]
    m.reset()
    m.initialize()
    for k in range(100):
        m.do_step(k * 0.01, 0.01)
    s = m.get_fmu_state()  # (serialize_fmu_state raises NotImplementedError in PyFMI 2.5)
    ys = []
    for _ in range(2):
        m.set_fmu_state(s)
        if controls:
            m.set(controls[0], -0.05)
        for k in range(100, 200):
            m.do_step(k * 0.01, 0.01)
        ys.append(m.get("pitch_rad")[0])
    print("  restored from 1 s twice: pitch_rad at 2 s", repr(ys[0]), repr(ys[1]),
          "equal" if ys[0] == ys[1] else "DIFFERENT")
    print("  providesDirectionalDerivative:", m.get_capability_flags().get("providesDirectionalDerivatives"))
    m.terminate()
    m.free_instance()
    bad = [line for line in m.get_log() if "log level = 1" in line or "log level = 2" in line]
    print("  FMU errors/warnings logged:", bad)


if __name__ == "__main__":
    for f in sys.argv[1:]:
        check(f)
