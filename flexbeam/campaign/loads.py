"""Monitored loads of a campaign: names, units and how each is read from a simulation or a
linear model.

Every load carries a signal name of :mod:`flexbeam.system.signals` (NED body axes, SI units), e.g.
``root_M2_wing_Nm``, ``tip_dz_wing_m``, ``load_factor``, ``q_rad_s``, plus the root shear
forces, which are not FMU signals: ``root_F1/2/3_<member>_N``, the internal force (beam frame
of the member's root element, N) at the same place as the root moments (the member's node
nearest the reference node, see :class:`flexbeam.timedomain.simulate._Outputs`), read directly from the
intrinsic unknowns F of the element end there.

Defaults per member: root torsion ``root_M1`` (about the beam axis b1), root bending
``root_M2`` (about b2: out-of-plane bending of a wing whose b3 is its normal), root shear
``root_F3`` (along b3) and the tip deflection ``tip_dz``; plus ``load_factor`` and the pitch
rate ``q_rad_s``.
"""
from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from ..system.signals import identifier, output_signals

_FORCE = re.compile(r"^root_F([123])_(.+)_N$")


@dataclass(frozen=True)
class Load:
    """One monitored load.

    Attributes
    ----------
    name : str
        Signal name (units in the name).
    unit : str
    description : str
    member : str or None
        The member of a root force (its name in the aircraft file), else None.
    component : int
        1, 2 or 3 for a root force, else 0.
    """

    name: str
    unit: str
    description: str
    member: str | None = None
    component: int = 0


def default_load_names(system, members=None) -> list[str]:
    """The default monitored loads of ``members`` (default: every member of ``system``); a
    clamped structure's root does not move, so its load factor and pitch rate are left out."""
    members = list(system.mesh.member_nodes) if members is None else list(members)
    names = []
    for m in members:
        i = identifier(m)
        names += [f"root_M2_{i}_Nm", f"root_M1_{i}_Nm", f"root_F3_{i}_N", f"tip_dz_{i}_m"]
    if system.aircraft.boundary.kind == "clamped":
        return names
    return names + ["load_factor", "q_rad_s"]


def load_table(system, names) -> list[Load]:
    """The :class:`Load` of each name (a signal of :func:`flexbeam.system.signals.output_signals` or a
    root force ``root_F<j>_<member>_N``).

    Raises
    ------
    KeyError
        With the unknown name and the valid ones.
    """
    signals = {d["name"]: d for d in output_signals(system)}
    by_id = {identifier(m): m for m in system.mesh.member_nodes}
    out = []
    for n in names:
        mf = _FORCE.match(n)
        if n in signals:
            d = signals[n]
            out.append(Load(n, d["unit"] or "1", d["description"]))
        elif mf and mf.group(2) in by_id:
            member, j = by_id[mf.group(2)], int(mf.group(1))
            out.append(Load(n, "N", f"Internal force F{j} (beam frame) at the root of member {member!r}",
                            member=member, component=j))
        else:
            valid = [k for k in signals if k not in ("north_m", "east_m")] + [
                f"root_F{j}_{i}_N" for i in by_id for j in (1, 2, 3)]
            raise KeyError(f"unknown load {n!r}; loads of this aircraft are {', '.join(valid)}")
    return out


def root_end(system, member: str) -> tuple[int, int, str]:
    """Where a member's root loads are taken: (element, index within the member, end "a"/"b").

    The member's node nearest the reference node, as in :class:`flexbeam.timedomain.simulate._Outputs`:
    the start of the element leaving it, or the end of the member's last element.
    """
    m = system.mesh
    nodes = m.member_nodes[member]
    d = np.linalg.norm(m.node_pos[nodes] - m.node_pos[system.root], axis=1)
    k = int(np.argmin(d))
    elems = m.member_elements[member]
    if k < len(elems):
        return int(elems[k]), k, "a"
    return int(elems[-1]), len(elems) - 1, "b"


def root_force(system, x: np.ndarray, member: str) -> np.ndarray:
    """Internal force (3,) at a member's root from the unknowns ``x``, N, beam frame."""
    Fa, _Ma, Fb, _Mb, *_ = system.layout.split(x)
    e, _k, end = root_end(system, member)
    return np.asarray(Fa[e] if end == "a" else Fb[e], float)


def simulation_signals(history) -> dict:
    """The simulation outputs of ``history`` under their :mod:`flexbeam.system.signals` names.

    The one place that knows how :class:`flexbeam.timedomain.simulate.TimeHistory` names its outputs
    (already the signal names; the altitude, a climb from the start there, is left out).

    Parameters
    ----------
    history : TimeHistory

    Returns
    -------
    dict
        Signal name -> ndarray over ``history.time_s``.
    """
    return {k: np.asarray(v, float) for k, v in history.outputs.items() if k != "altitude_m"}


def load_histories(history, loads: list[Load]) -> dict:
    """Every monitored load over the saved times of ``history``.

    Parameters
    ----------
    history : TimeHistory
    loads : list of Load

    Returns
    -------
    dict
        Load name -> ndarray.
    """
    sig = simulation_signals(history)
    out = {}
    for ld in loads:
        if ld.member is not None:
            out[ld.name] = np.array([root_force(history.system, x, ld.member)[ld.component - 1]
                                     for x in history.states])
        else:
            out[ld.name] = sig[ld.name]
    return out


def frequency_response(model, loads: list[Load], omega, input_name: str = "wind_down_m_s") -> dict:
    """Frequency response of every load to one input of a linear model, from its descriptor
    form: H(j w) = (C + j w F) (j w E - A)^-1 b + d (a root force: its unknown's row).

    The descriptor form is used because the root forces are unknowns of it but not outputs of
    the state-space part; for the signal outputs both forms agree (checked in the tests).

    Parameters
    ----------
    model : flexbeam.LinearModel
        Whose outputs include every signal load.
    loads : list of Load
    omega : array_like
        rad/s, > 0 (the pencil has zero roots: heading, altitude).
    input_name : str

    Returns
    -------
    dict
        Load name -> complex ndarray over ``omega`` (load unit per input unit).
    """
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    j = model.input_names.index(input_name)
    E, A = sp.csc_matrix(model.E), sp.csc_matrix(model.A)
    b = np.asarray(model.B[:, j], float)
    rows = []
    for ld in loads:
        if ld.member is None:
            i = model.output_names.index(ld.name)
            rows.append((model.C[i], model.F[i], model.D[i, j]))
        else:
            n = _force_state_index(model, ld)
            c = np.zeros(model.A.shape[0])
            c[n] = 1.0
            rows.append((c, np.zeros_like(c), 0.0))
    Cm = np.array([r[0] for r in rows])
    Fm = np.array([r[1] for r in rows])
    dm = np.array([r[2] for r in rows])
    H = np.empty((len(loads), len(omega)), complex)
    for k, w in enumerate(np.asarray(omega, float)):
        z = spla.splu((1j * w * E - A).tocsc()).solve(b.astype(complex))
        H[:, k] = (Cm + 1j * w * Fm) @ z + dm
    return {ld.name: H[i] for i, ld in enumerate(loads)}


def _force_state_index(model, ld: Load) -> int:
    """Index of a root force's unknown among the descriptor states of ``model``."""
    system = model.trim.system
    _e, k, end = root_end(system, ld.member)
    name = f"{ld.member}.e{k}.F{ld.component}{end}_N"
    return model.state_names.index(name)
