"""Solution of the cases of a sweep: trim and stability of one case, and of a chunk of cases
in order (the task of a worker process; module-level, so it pickles)."""
from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import Callable

import numpy as np

from ..errors import FlexbeamError
from .results import SweepPoint
from .spec import SweepSpec


@dataclass(frozen=True, eq=False)
class _Chunk:
    """A contiguous run of values, solved in order by one worker (picklable)."""

    spec: SweepSpec
    values: tuple


def _tip_deflection(tr) -> float:
    s = tr.system
    ac = s.aircraft
    name = "wing" if any(m.name == "wing" for m in ac.members) else ac.members[0].name
    pos = np.asarray(tr.members[name].positions)
    ids = s.mesh.member_nodes[name]
    pos0 = s.mesh.node_pos[ids]
    n = len(ids)
    ref = ac.boundary.at.node - 1 if ac.boundary.at.member == name else (n + 1) // 2 - 1
    g = np.asarray(ac.gravity, float)
    up = -g / np.linalg.norm(g) if np.linalg.norm(g) > 0 else np.array([0.0, 0.0, 1.0])
    dz = (pos - pos[ref]) @ up - (pos0 - pos0[ref]) @ up
    # the signed deflection (up positive) of the end that moved most
    return float(dz[0] if abs(dz[0]) > abs(dz[-1]) else dz[-1])


def _same_layout(a, b) -> bool:
    la, lb = a.layout, b.layout
    return (la.n_x, la.n_u, la.n_eq) == (lb.n_x, lb.n_u, lb.n_eq)


def _solve_case(spec: SweepSpec, value: float, system, prev):
    """Trim and stability of one case; returns (SweepPoint, trim result or None, system)."""
    from ..analysis.stability import stability
    from ..analysis.trim import trim
    from ..engine.system import System

    t0 = time.perf_counter()
    try:
        ac = spec.variant(value)
        fl = ac.flight
        kw = dict(airspeed=fl.airspeed, density=fl.density, flight_path_angle=fl.flight_path_angle)
        if spec.kind.same_system:
            system = system or System(ac)
            tr = trim(system, initial=prev, **kw)
        else:
            system = System(ac)
            try:
                tr = trim(system, **kw)
            except FlexbeamError:
                # the model changed, so the previous trim belongs to another System; with the
                # same layout its state is still a good start (a fallback only, so converged
                # cases do not depend on how the values were split into chunks)
                if prev is None or not _same_layout(prev.system, system):
                    raise
                tr = trim(system, initial=replace(prev, system=system), **kw)
        st = stability(system, tr, method="sparse", n=max(40, 2 * spec.n_modes + 10))
        modes = st.modes[:spec.n_modes]
        point = SweepPoint(value=float(value), converged=True, angle_of_attack_rad=float(tr.angle_of_attack_rad),
                           thrust_N=float(tr.thrust_N),
                           controls_rad={k: float(v) for k, v in tr.controls_rad.items()},
                           tip_deflection_m=_tip_deflection(tr),
                           eigenvalues=np.array([m.eigenvalue for m in modes], dtype=complex),
                           labels=tuple(m.label for m in modes), seconds=time.perf_counter() - t0)
        return point, tr, system
    except (FlexbeamError, np.linalg.LinAlgError, RuntimeError) as err:
        msg = str(err) if isinstance(err, FlexbeamError) else f"{type(err).__name__}: {err}"
        return SweepPoint(value=float(value), converged=False, message=msg,
                          seconds=time.perf_counter() - t0), None, system


def _run_chunk(chunk: _Chunk, on_case: Callable[[SweepPoint], None] | None = None) -> list[SweepPoint]:
    """Solve the values of a chunk in order, each restarting from the last converged one."""
    points, prev, system = [], None, None
    for v in chunk.values:
        point, tr, system = _solve_case(chunk.spec, v, system, prev)
        if tr is not None:
            prev = tr
        points.append(point)
        if on_case is not None:
            on_case(point)
    return points
