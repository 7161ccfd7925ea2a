"""What the FMU interface costs per communication step: :func:`fmu_step_ratio`."""
from __future__ import annotations

import shutil
import tempfile
import time
from pathlib import Path

import numpy as np


def fmu_step_ratio(aircraft_path=None, fmu_path=None, n_steps: int = 100, repeats: int = 10,
                   step_size: float = 0.01, read_outputs: bool = True, details: bool = False):
    """Cost of one FMU doStep over the cost of one step of the compiled engine driven directly.

    The FMU (FMI 2.0, built here unless ``fmu_path`` is given) is loaded in this process with
    :class:`~flexbeam.fmu.fmu_slave.FMUSlave` and stepped with communication steps of
    ``step_size`` equal to its internal step; the direct loop steps a
    :class:`flexbeam.engine.native.NativeEngine` of the same system from the same trim with
    the same held inputs.  With ``read_outputs`` both read every output after each step (FMU:
    one ``fmi2GetReal`` of all outputs; engine: ``fb_engine_outputs``), into preallocated arrays.  Blocks of ``n_steps``
    steps alternate ``repeats`` times after a warm-up; the ratio is that of the fastest blocks.

    Parameters
    ----------
    aircraft_path : str or Path, optional
        Aircraft file (used for the direct loop, and to build the FMU); default the source
        tree's ``examples/flying_wing.toml``.
    fmu_path : str or Path, optional
        A built FMI 2.0 FMU of the same aircraft file.
    n_steps, repeats : int
    step_size : float
        Communication (and internal) step, s.
    read_outputs : bool
        Read every output after each step.
    details : bool
        Return a dict with the times as well.

    Returns
    -------
    float or dict
        The ratio (target <= 1.1), or with ``details`` a dict: ``ratio``, ``fmu_step_s``,
        ``engine_step_s``, ``real_time_factor`` (simulated over wall time of the FMU loop),
        ``n_steps``, ``repeats``, ``read_outputs``.
    """
    from ..analysis.trim import trim
    from ..engine.native import NativeEngine
    from ..model.config import load_aircraft
    from ..engine.system import System
    from .build import build_fmu
    from .fmu_slave import FMUSlave

    if aircraft_path is None:
        aircraft_path = Path(__file__).resolve().parents[2] / "examples" / "flying_wing.toml"
    tmp = Path(tempfile.mkdtemp(prefix="flexbeam_ratio_"))
    slave = None
    try:
        if fmu_path is None:
            fmu_path = build_fmu(aircraft_path, tmp / "aircraft.fmu", internal_step_s=step_size, validate=False)
        from fmpy.fmi2 import fmi2Real, fmi2True, fmi2ValueReference

        slave = FMUSlave(fmu_path, "ratio")
        outputs = [slave.vr[n] for n in slave.outputs]
        slave.initialize({"internal_step_s": step_size})
        fmu = slave.fmu
        # the raw FMI calls on preallocated arrays, as a compiled master makes them (the engine
        # loop below also reads into a preallocated buffer)
        comp, do_step, get_real = fmu.component, fmu.fmi2DoStep, fmu.fmi2GetReal
        n_out = len(outputs)
        vr_arr, val_arr = (fmi2ValueReference * n_out)(*outputs), (fmi2Real * n_out)()

        def fmu_block(n):
            t = slave.time_s
            t0 = time.perf_counter()
            for _ in range(n):
                do_step(comp, t, step_size, fmi2True)
                t += step_size
                if read_outputs:
                    get_real(comp, vr_arr, n_out, val_arr)
            slave.time_s = t
            return time.perf_counter() - t0

        system = System(load_aircraft(aircraft_path), inertial_axes=True)
        tr = trim(system)
        engine = NativeEngine(system, tr.x, tr.u, attitude=tr.attitude(), internal_step_s=step_size)

        def engine_block(n):
            t0 = time.perf_counter()
            for _ in range(n):
                engine.step(step_size)
                if read_outputs:
                    engine.outputs()
            return time.perf_counter() - t0

        fmu_block(max(10, n_steps // 10))
        engine_block(max(10, n_steps // 10))
        tf, te = [], []
        for _ in range(repeats):
            tf.append(fmu_block(n_steps))
            te.append(engine_block(n_steps))
        ratio = float(min(tf) / min(te))
        if not details:
            return ratio
        return {"ratio": ratio, "fmu_step_s": min(tf) / n_steps, "engine_step_s": min(te) / n_steps,
                "real_time_factor": step_size * n_steps / min(tf), "n_steps": n_steps, "repeats": repeats,
                "read_outputs": read_outputs, "fmu_blocks_s": np.array(tf), "engine_blocks_s": np.array(te)}
    finally:
        if slave is not None:
            slave.close()
        shutil.rmtree(tmp, ignore_errors=True)


__all__ = ["fmu_step_ratio"]

