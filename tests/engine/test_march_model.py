"""The compiled stepper on the compiled aircraft model (fb_model_dae of
fmu_src/engine/model.c, another branch's work): the all-C time step equals the Python
Stepper on the Python System, to 1e-10 of each unknown's scale, with equal work counters.
Skipped until flexbeam.engine.model is on this branch."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import flexbeam as fb
from flexbeam.engine.build import CompilerNotFound
from flexbeam.timedomain.integrate import Stepper

model = pytest.importorskip("flexbeam.engine.model", reason="the compiled model (engine-model branch) is not merged")
try:
    from march_binding import CompiledMarch, engine_library

    engine_library()
except (CompilerNotFound, RuntimeError) as exc:  # pragma: no cover
    pytest.skip(f"the C engine cannot be built here: {exc}", allow_module_level=True)

EX = Path(__file__).resolve().parents[2] / "examples"


@pytest.mark.parametrize("name", ["flying_wing", "hale_wing"])
@pytest.mark.parametrize("method", ["bdf2", "trapezoid"])
def test_all_c_step_matches_the_python_stepper(name, method):
    ac = fb.load_aircraft(EX / f"{name}.toml")
    start = fb.solve_static(ac) if name == "hale_wing" else fb.trim(ac, tol=1e-12)
    s = start.system
    L = s.layout
    py, nat = Stepper(s, method=method, engine="python"), CompiledMarch(s, method=method, dae=model.NativeModel(s))
    a, b = py.initial_state(start.x, start.u), nat.initial_state(start.x, start.u)
    worst = worst_q = 0.0
    for i in range(200):
        u = start.u.copy()
        if name == "flying_wing":
            u[L.u_controls.start] += 0.02
        else:
            u[L.u_wind] = [-30.0, 0.0, 1.0]
        a, b = py.step(a, u, 0.01, restart=i == 0), nat.step(b, u, 0.01, restart=i == 0)
        worst = max(worst, float(np.max(np.abs(a.x - b.x) / py.x_scale)))
        worst_q = max(worst_q, float(np.max(np.abs(a.quaternion - b.quaternion))))
    assert worst < 1e-10 and worst_q < 1e-12, (worst, worst_q)
    ps, ns = py.stats, nat.stats
    assert (ps.steps, ps.iterations, ps.factorizations, ps.jacobians, ps.rejected) == \
        (ns.steps, ns.iterations, ns.factorizations, ns.jacobians, ns.rejected)
