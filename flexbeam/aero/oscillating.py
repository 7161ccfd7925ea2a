"""A two-dimensional section in prescribed pitch: the strip model alone, as in a wind tunnel.

The section pitches about its quarter chord, theta(t) = mean + amplitude sin(omega t), in a
uniform stream of speed U, as in the oscillating-airfoil experiments of McAlister et al.
(1982, NASA TM-84245, [MPMC82]).  Its loads are flexbeam's own strip model (one strip of
:mod:`flexbeam.aero.strip`, with an airfoil table, Peters' inflow of :mod:`flexbeam.aero.inflow`
as the attached-flow lag, apparent mass and, optionally, the dynamic-stall states of
:mod:`flexbeam.aero.stall`), integrated in time; nothing here is a second copy of them.

Frames (the strip's a frame, seed convention): a2 toward the leading edge, a3 normal to the
chord, theta nose up about a1.  The host reference point is the pivot, the quarter chord; the
mid-chord lies b/2 behind it.  The section moves at U along the inertial horizontal, so in the
a frame its pivot velocity is V = (0, U cos theta, -U sin theta) and Omega = (theta', 0, 0).
Lift is normal to the stream, drag along it, the moment about the quarter chord nose up;
coefficients on the chord 2 b and the free-stream dynamic pressure (air density 1, they are
linear in it).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .airfoils import AirfoilTable
from .inflow import peters_matrices
from .stall import DynamicStall, moment_coefficients, separation_table, stall_equations
from .strip import StripParams, apparent_mass, effective_flow, rate_rows, strip_loads, strip_velocity


@dataclass(frozen=True)
class PitchOscillation:
    """A pitch oscillation about the quarter chord.

    Attributes
    ----------
    mean_rad, amplitude_rad : float
        theta(t) = mean + amplitude sin(omega t), rad.
    reduced_frequency : float
        k = omega b / U (omega c / (2 U)), dimensionless.
    airspeed_m_s : float
        Free-stream speed U, m/s.
    semichord_m : float
        b, m.
    """

    mean_rad: float
    amplitude_rad: float
    reduced_frequency: float
    airspeed_m_s: float = 100.0
    semichord_m: float = 0.305

    @property
    def omega_rad_s(self) -> float:
        """Circular frequency omega = k U / b, rad/s."""
        return self.reduced_frequency * self.airspeed_m_s / self.semichord_m

    def pitch(self, t):
        """theta, theta' and theta'' at times ``t`` (s): rad, rad/s, rad/s^2."""
        w = self.omega_rad_s
        s, c = np.sin(w * t), np.cos(w * t)
        return (self.mean_rad + self.amplitude_rad * s, self.amplitude_rad * w * c,
                -self.amplitude_rad * w * w * s)


@dataclass(frozen=True)
class SectionLoop:
    """The last cycle of a section in pitch oscillation.

    Attributes
    ----------
    t_s : ndarray
        Times, s.
    alpha_rad : ndarray
        Pitch angle theta (the geometric angle of attack), rad.
    Cl, Cd, Cn, Cm : ndarray
        Lift, drag, normal-force (along a3) and quarter-chord moment (nose up) coefficients.
    f : ndarray or None
        Separation state of the dynamic-stall model (None without it).
    """

    t_s: np.ndarray
    alpha_rad: np.ndarray
    Cl: np.ndarray
    Cd: np.ndarray
    Cn: np.ndarray
    Cm: np.ndarray
    f: np.ndarray | None = None


def section_strip(table: AirfoilTable, semichord_m: float, stall: DynamicStall | None) -> StripParams:
    """One strip with an airfoil table, its host point at the quarter chord (a frame = host frame).

    Parameters
    ----------
    table : AirfoilTable
        The section's coefficients; its slope and zero-lift angle give Cl_a and alpha_0.
    semichord_m : float
        b, m.
    stall : DynamicStall or None
        With it, the strip carries the dynamic-stall model (its separation table and the
        moment coefficients fitted to ``table``, :func:`flexbeam.aero.stall.moment_coefficients`).

    Returns
    -------
    StripParams
        One strip; the mid-chord b/2 behind the host point, the aerodynamic centre on it.
    """
    one, z = np.ones(1), np.zeros(1)
    cla, a0 = table.lift_slope(), table.zero_lift_alpha()
    extra = {}
    if stall is not None:
        sep = separation_table(table, cla, a0)
        K1, K2 = moment_coefficients(table, sep, a0)
        extra = dict(sep_tables=(sep,), bl=np.ones(1, bool), Tp=stall.Tp * one, Tf=stall.Tf * one,
                     alpha0=a0 * one, K1=K1 * one, K2=K2 * one)
    return StripParams(R=np.eye(3)[None], b=semichord_m * one, r_mc=np.array([[0.0, -semichord_m / 2, 0.0]]),
                       r_ac=np.zeros((1, 3)), Cl0=z, Cla=cla * one, Cd0=z, Cm0=z, Cma=z, Cld=z, Cmd=z, Cdd2=z,
                       ctrl=-one.astype(int), gain=z, tables=(table,), itab=np.zeros(1, int), **extra)


def oscillate_section(table: AirfoilTable, motion: PitchOscillation, stall: DynamicStall | None = None,
                      inflow_states: int = 8, cycles: int = 3, points_per_cycle: int = 361) -> SectionLoop:
    """Integrate the section through ``cycles`` pitch cycles and return the last one.

    Parameters
    ----------
    table : AirfoilTable
        The section's static coefficients.
    motion : PitchOscillation
    stall : DynamicStall, optional
        The dynamic-stall model (None: the table at the effective angle, no stall states).
    inflow_states : int
        Peters inflow states N (the attached-flow lag).
    cycles : int
        Cycles integrated from the mean angle with the lags at rest (the last is returned: the
        start-up transient, a few semichords, has died out; 3 and 5 cycles differ by < 1e-3
        in Cl and Cm for frame 10022 of [MPMC82]).
    points_per_cycle : int
        Output points in the last cycle.

    Returns
    -------
    SectionLoop
    """
    from scipy.integrate import solve_ivp

    b, U = motion.semichord_m, motion.airspeed_m_s
    P = section_strip(table, b, stall)
    inf = peters_matrices(inflow_states)
    N = inflow_states
    rows_v3, rows_w1 = rate_rows(P, np.zeros(3), 0)
    am = apparent_mass(P, rows_v3, rows_w1)[0]  # (6, 6) on the host rates [V'; Omega']
    Ainv = np.linalg.inv(inf.A)

    def kinematics(t):
        th, thd, thdd = motion.pitch(t)
        V = np.array([[0.0, U * np.cos(th), -U * np.sin(th)]])
        W = np.array([[thd, 0.0, 0.0]])
        rates = np.array([0.0, -U * np.sin(th) * thd, -U * np.cos(th) * thd, thdd, 0.0, 0.0])
        return th, V, W, rates

    def rhs(t, y):
        lam = y[:N]
        _, V, W, rates = kinematics(t)
        v, om = strip_velocity(P, V, W, np.zeros((1, 3)))
        VT = np.hypot(v[0, 1], v[0, 2])
        wdot = -(rows_v3[0] @ rates) + (b / 2) * (rows_w1[0] @ rates)  # -v3' + (b/2) omega1'
        dlam = Ainv @ (inf.c * wdot - (VT / b) * lam)
        if stall is None:
            return dlam
        lam0 = np.array([inf.lambda0(lam)])
        ef = effective_flow(P, np.arange(1), v[:, 1], v[:, 2], om[:, 0], lam0)
        r, _, _ = stall_equations(P, ef, y[N:].reshape(1, 2))
        return np.concatenate([dlam, -r.ravel()])

    th0 = motion.mean_rad
    y0 = np.zeros(N)
    if stall is not None:
        (f0, _, _), _ = P.sep_tables[0].evaluate(np.array([th0]))
        y0 = np.concatenate([y0, [th0, float(f0[0])]])
    T = 2 * np.pi / motion.omega_rad_s
    sol = solve_ivp(rhs, (0.0, cycles * T), y0, method="LSODA", rtol=1e-6, atol=1e-8, dense_output=True)
    t = np.linspace((cycles - 1) * T, cycles * T, points_per_cycle)
    Y = sol.sol(t)
    q = 0.5 * U * U
    out = {k: np.zeros(len(t)) for k in ("alpha", "Cl", "Cd", "Cn", "Cm")}
    for i, ti in enumerate(t):
        th, V, W, rates = kinematics(ti)
        lam = Y[:N, i]
        s = Y[N:, i].reshape(1, 2) if stall is not None else None
        loads = strip_loads(P, V, W, np.zeros((1, 3)), 1.0, np.zeros(1), np.array([inf.lambda0(lam)]),
                            stall=s)[0] + am @ rates
        F2, F3, M1 = loads[1], loads[2], loads[3]
        out["alpha"][i] = th
        out["Cl"][i] = (F2 * np.sin(th) + F3 * np.cos(th)) / (q * 2 * b)
        out["Cd"][i] = -(F2 * np.cos(th) - F3 * np.sin(th)) / (q * 2 * b)
        out["Cn"][i] = F3 / (q * 2 * b)
        out["Cm"][i] = M1 / (q * 4 * b * b)
    return SectionLoop(t, out["alpha"], out["Cl"], out["Cd"], out["Cn"], out["Cm"],
                       Y[N + 1] if stall is not None else None)


__all__ = ["PitchOscillation", "SectionLoop", "oscillate_section", "section_strip"]
