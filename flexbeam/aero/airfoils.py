"""Airfoil coefficient tables over the full range of angle of attack, and built-in sections.

A table gives the section's lift, drag and quarter-chord moment coefficients Cl, Cd, Cm at
increasing angles of attack alpha (rad).  Between its points each coefficient is a piecewise
cubic Hermite interpolant whose node slopes follow Fritsch & Carlson (1980) (monotone between
monotone data, continuously differentiable, C1): Newton sees continuous derivatives and no
overshoot past the data.  A table that spans exactly -pi..pi with equal end values is periodic
(the slopes at +-pi wrap around); any other table extends linearly with its end slopes beyond
its range, and the strips that go there are reported by the validity monitoring
(:mod:`flexbeam.timedomain.validity`).

Built-in sections (:data:`BUILTIN`), each with its published source:

``naca0015_sk1981_re1e6``
    NACA 0015 at a chord Reynolds number of 1e6, Sheldahl & Klimas (1981), SAND80-2114,
    -180..180 deg (the report's 0..180 deg table, mirrored: the section is symmetric).  The
    report gives Cl and Cd only; Cm about the quarter chord is zero (a symmetric section's
    aerodynamic centre in attached flow), so the post-stall pitching moment is absent.
``naca0012_sk1981_re2e6``
    NACA 0012 at a chord Reynolds number of 2e6, Sheldahl & Klimas (1981), SAND80-2114,
    Table 2, -180..180 deg (mirrored).  Cl and Cd from the report's table (0..25 deg at
    Re = 2e6; 30..180 deg, where the report's rows do not depend on the Reynolds number);
    Cm from the report's measured quarter-chord moment at Re = 1.76e6, the nearest measured
    Reynolds number, from 0 to 20 deg.  Beyond 20 deg the report gives no moment used here:
    Cm = -C_N (x_cp - 1/4), C_N = Cl cos(alpha) + Cd sin(alpha) the normal force, with the
    centre of pressure x_cp/c - 1/4 moving linearly from its measured value at 20 deg
    (0.126) to 1/4 (mid-chord) at 90 deg and to 1/2 (the three-quarter chord, where the
    reversed section's quarter chord is) at 180 deg: a derived column, as the flat plate's.
``flat_plate``
    The classic post-stall flat plate: normal force coefficient C_N = 2 sin(alpha) (Hoerner
    1965, ch. 3: a two-dimensional plate normal to the flow has C_D close to 2), lift
    C_N cos(alpha), drag C_N sin(alpha), the centre of pressure moving linearly from the
    quarter chord at 0 to the mid-chord at 90 deg (symmetry).  It describes separated flow:
    its slope at zero lift is 2 per rad, far below a real attached section's 2 pi.

All angles in rad, coefficients per the chord and dynamic pressure of the section.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

TWO_PI = 2.0 * np.pi


def _pchip_slopes(x: np.ndarray, y: np.ndarray, periodic: bool) -> np.ndarray:
    """Node slopes of the Fritsch-Carlson monotone piecewise cubic through (x, y)."""
    h = np.diff(x)
    d = np.diff(y) / h
    n = len(x)
    m = np.zeros(n)
    for k in range(n):
        if 0 < k < n - 1:
            dl, dr, hl, hr = d[k - 1], d[k], h[k - 1], h[k]
        elif periodic:  # the two ends are one point: its neighbours are x[-2] and x[1]
            dl, dr, hl, hr = d[-1], d[0], h[-1], h[0]
        else:
            m[k] = d[0] if k == 0 else d[-1]
            continue
        if dl * dr <= 0.0:
            m[k] = 0.0
        else:  # weighted harmonic mean (Fritsch & Butland 1984): stays within the data's slopes
            w1, w2 = 2.0 * hr + hl, hr + 2.0 * hl
            m[k] = (w1 + w2) / (w1 / dl + w2 / dr)
    return m


@dataclass(frozen=True, eq=False)
class AirfoilTable:
    """Cl, Cd, Cm of a section against the angle of attack, C1 interpolated.

    Attributes
    ----------
    alpha : ndarray
        Angles of attack, rad, strictly increasing.
    Cl, Cd, Cm : ndarray
        Lift, drag and quarter-chord pitching-moment (nose up) coefficients at ``alpha``.
    source : str
        Where the numbers come from (a built-in's reference, or the aircraft file's key).
    """

    alpha: np.ndarray
    Cl: np.ndarray
    Cd: np.ndarray
    Cm: np.ndarray
    source: str = ""
    _slopes: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        a = np.asarray(self.alpha, float)
        y = np.stack([np.asarray(self.Cl, float), np.asarray(self.Cd, float), np.asarray(self.Cm, float)])
        if a.ndim != 1 or len(a) < 2 or y.shape[1] != len(a):
            raise ValueError("an airfoil table needs at least two angles and one Cl, Cd, Cm per angle")
        if np.any(np.diff(a) <= 0):
            raise ValueError("the angles of attack of an airfoil table must increase strictly")
        if not np.all(np.isfinite(a)) or not np.all(np.isfinite(y)):
            raise ValueError("an airfoil table holds a non-finite number")
        if a[0] < -np.pi - 1e-9 or a[-1] > np.pi + 1e-9:
            raise ValueError("airfoil table angles must lie within -pi..pi rad (-180..180 deg)")
        object.__setattr__(self, "alpha", a)
        object.__setattr__(self, "Cl", y[0])
        object.__setattr__(self, "Cd", y[1])
        object.__setattr__(self, "Cm", y[2])
        if self.periodic and np.any(np.abs(y[:, 0] - y[:, -1]) > 1e-9):
            raise ValueError("a table over -180..180 deg must have the same Cl, Cd, Cm at both ends")
        object.__setattr__(self, "_slopes", np.stack([_pchip_slopes(a, yk, self.periodic) for yk in y]))

    @property
    def periodic(self) -> bool:
        """True if the table spans the whole circle -pi..pi."""
        return bool(abs(self.alpha[0] + np.pi) < 1e-9 and abs(self.alpha[-1] - np.pi) < 1e-9)

    @property
    def alpha_range(self) -> tuple[float, float]:
        """(lowest, highest) angle of the data, rad ((-inf, inf) for a periodic table)."""
        if self.periodic:
            return (-np.inf, np.inf)
        return (float(self.alpha[0]), float(self.alpha[-1]))

    def evaluate(self, alpha):
        """Coefficients and their slopes at ``alpha`` (any shape, real or complex).

        Complex angles evaluate the same cubic (for complex-step derivatives); the interval
        is chosen by the real part.

        Returns
        -------
        values : ndarray (3, ...)
            Cl, Cd, Cm.
        slopes : ndarray (3, ...)
            Their derivatives with respect to alpha, 1/rad.
        """
        a = np.asarray(alpha)
        x, lo, hi = self.alpha, self.alpha[0], self.alpha[-1]
        if self.periodic:
            a = a - TWO_PI * np.floor((a.real - lo) / TWO_PI)
        k = np.clip(np.searchsorted(x, a.real, side="right") - 1, 0, len(x) - 2)
        h = x[k + 1] - x[k]
        t = (a - x[k]) / h
        Y = np.stack([self.Cl, self.Cd, self.Cm])
        y0, y1 = Y[:, k], Y[:, k + 1]
        m0, m1 = self._slopes[:, k] * h, self._slopes[:, k + 1] * h
        t2, t3 = t * t, t * t * t
        val = (2 * t3 - 3 * t2 + 1) * y0 + (t3 - 2 * t2 + t) * m0 + (-2 * t3 + 3 * t2) * y1 + (t3 - t2) * m1
        der = ((6 * t2 - 6 * t) * y0 + (3 * t2 - 4 * t + 1) * m0 + (-6 * t2 + 6 * t) * y1
               + (3 * t2 - 2 * t) * m1) / h
        if not self.periodic:  # linear beyond the data, with the end slopes (C1)
            below, above = a.real < lo, a.real > hi
            for mask, j in ((below, 0), (above, -1)):
                if np.any(mask):
                    s = self._slopes[:, j][:, None] * np.ones(np.shape(a))[None]
                    s = s.reshape((3,) + np.shape(a))
                    lin = Y[:, j].reshape((3,) + (1,) * a.ndim) + s * (a - x[j])
                    val = np.where(mask, lin, val)
                    der = np.where(mask, s, der)
        return val, der

    def zero_lift_alpha(self) -> float:
        """The zero-lift angle nearest to 0 on a rising part of Cl, rad."""
        x, y = self.alpha, self.Cl
        best = None
        for k in range(len(x) - 1):
            if (y[k] <= 0.0 <= y[k + 1]) and (y[k] != y[k + 1]):
                a = x[k] - y[k] * (x[k + 1] - x[k]) / (y[k + 1] - y[k])
                for _ in range(50):  # Newton on the cubic, kept inside the interval
                    (v, _, _), (d, _, _) = self.evaluate(np.array(a))
                    if d <= 0:
                        break
                    step = float(v / d)
                    a = float(np.clip(a - step, x[k], x[k + 1]))
                    if abs(step) < 1e-14:
                        break
                if best is None or abs(a) < abs(best):
                    best = a
        if best is None:
            raise ValueError("the airfoil table's Cl never rises through zero: no zero-lift angle")
        return float(best)

    def lift_slope(self) -> float:
        """dCl/dalpha at the zero-lift angle, 1/rad (the attached-flow slope)."""
        _, d = self.evaluate(np.array(self.zero_lift_alpha()))
        return float(d[0])

    def stall_alpha(self) -> float:
        """Angle of the first lift maximum above the zero-lift angle, rad (a table's stall)."""
        a0 = self.zero_lift_alpha()
        top = a0 + np.pi / 2 if self.periodic else min(a0 + np.pi / 2, float(self.alpha[-1]))
        grid = np.linspace(a0, top, 2001)
        v, _ = self.evaluate(grid)
        cl = v[0]
        k = int(np.argmax(np.diff(cl) < 0)) if np.any(np.diff(cl) < 0) else len(cl) - 1
        return float(grid[k])


# --------------------------------------------------------------------------- built-in data
# Sheldahl & Klimas (1981), SAND80-2114, NACA 0015 at Re = 1e6: alpha (deg), Cl, Cd from 0 to 180.
_NACA0015_RE1E6 = np.array([
    [0, 0.0000, 0.0074], [1, 0.1100, 0.0075], [2, 0.2200, 0.0076], [3, 0.3300, 0.0079],
    [4, 0.4400, 0.0083], [5, 0.5500, 0.0091], [6, 0.6600, 0.0101], [7, 0.7700, 0.0111],
    [8, 0.8504, 0.0126], [9, 0.9387, 0.0138], [10, 1.0141, 0.0152], [11, 1.0686, 0.0168],
    [12, 1.0971, 0.0186], [13, 1.0957, 0.0205], [14, 1.0656, 0.0225], [15, 1.0145, 0.0249],
    [16, 0.9567, 0.0275], [17, 0.8996, 0.0303], [18, 0.8566, 0.1450], [19, 0.8226, 0.2600],
    [20, 0.8089, 0.2820], [21, 0.8063, 0.3050], [22, 0.8189, 0.3290], [23, 0.8408, 0.3540],
    [24, 0.8668, 0.3790], [25, 0.9023, 0.4050], [26, 0.9406, 0.4320], [27, 0.9912, 0.4600],
    [30, 0.8550, 0.5700], [35, 0.9800, 0.7450], [40, 1.0350, 0.9200], [45, 1.0500, 1.0750],
    [50, 1.0200, 1.2150], [55, 0.9550, 1.3450], [60, 0.8750, 1.4700], [65, 0.7600, 1.5750],
    [70, 0.6300, 1.6650], [75, 0.5000, 1.7350], [80, 0.3650, 1.7800], [85, 0.2300, 1.8000],
    [90, 0.0900, 1.8000], [95, -0.0500, 1.7800], [100, -0.1850, 1.7500], [105, -0.3200, 1.7000],
    [110, -0.4500, 1.6350], [115, -0.5750, 1.5550], [120, -0.6700, 1.4650], [125, -0.7600, 1.3500],
    [130, -0.8500, 1.2250], [135, -0.9300, 1.0850], [140, -0.9800, 0.9250], [145, -0.9000, 0.7550],
    [150, -0.7700, 0.5750], [155, -0.6700, 0.4200], [160, -0.6350, 0.3200], [165, -0.6800, 0.2300],
    [170, -0.8500, 0.1400], [175, -0.6600, 0.0550], [180, 0.0000, 0.0250]])
NACA0015_SOURCE = ("Sheldahl & Klimas (1981), SAND80-2114, NACA 0015, Re = 1e6 (Cl, Cd; "
                   "mirrored for negative angles; Cm = 0)")
# Sheldahl & Klimas (1981), SAND80-2114, Table 2, NACA 0012: alpha (deg), Cl, Cd.  0..25 deg at
# Re = 2e6; 30..180 deg the rows the report gives for every Reynolds number (its Cl at 95..180
# deg read at Re = 1e6).  Transcribed from the report's table as quoted in public projects
# (docs/references.md [SK81]; the drag at 0..16 deg also agrees with L. Lazauskas'
# transcription of the same table); not every row of the report is kept (its 1-degree rows
# at 1, 3, 5, 7, 9, 19, 21, 23, 24, 26 and 27 deg are not).
_NACA0012_RE2E6 = np.array([
    [0, 0.0000, 0.0064], [2, 0.2200, 0.0066], [4, 0.4400, 0.0073], [6, 0.6600, 0.0090],
    [8, 0.8800, 0.0105], [10, 1.0727, 0.0128], [11, 1.1539, 0.0140], [12, 1.2072, 0.0155],
    [13, 1.2169, 0.0172], [14, 1.1614, 0.0191], [15, 1.0478, 0.0213], [16, 0.9221, 0.0237],
    [17, 0.7826, 0.1380], [18, 0.7163, 0.2520], [20, 0.7269, 0.2970], [22, 0.7981, 0.3440],
    [25, 0.9352, 0.4200], [30, 0.9150, 0.5700], [35, 1.0200, 0.7450], [40, 1.0750, 0.9200],
    [45, 1.0850, 1.0750], [50, 1.0400, 1.2150], [55, 0.9650, 1.3450], [60, 0.8750, 1.4700],
    [65, 0.7650, 1.5750], [70, 0.6500, 1.6650], [75, 0.5150, 1.7350], [80, 0.3700, 1.7800],
    [85, 0.2200, 1.8000], [90, 0.0700, 1.8000], [95, -0.0700, 1.7800], [100, -0.2200, 1.7500],
    [105, -0.3700, 1.7000], [110, -0.5100, 1.6350], [115, -0.6250, 1.5550], [120, -0.7350, 1.4650],
    [125, -0.8400, 1.3500], [130, -0.9100, 1.2250], [135, -0.9450, 1.0850], [140, -0.9450, 0.9250],
    [145, -0.9100, 0.7550], [150, -0.8500, 0.5750], [155, -0.7400, 0.4200], [160, -0.6600, 0.3200],
    [165, -0.6750, 0.2300], [170, -0.8500, 0.1400], [175, -0.6900, 0.0550], [180, 0.0000, 0.0250]])
# Sheldahl & Klimas (1981), NACA 0012 quarter-chord moment measured at Re = 1.76e6 (from L.
# Lazauskas' transcription of the report): alpha (deg), Cm, at the angles of the table above.
_NACA0012_CM_RE176E6 = np.array([
    [0, 0.000], [2, 0.000], [4, 0.003], [6, 0.004], [8, 0.000], [10, 0.009], [11, 0.013],
    [12, 0.017], [13, 0.020], [14, 0.021], [15, -0.050], [16, -0.053], [17, -0.062], [18, -0.054],
    [20, -0.099]])
NACA0012_SOURCE = ("Sheldahl & Klimas (1981), SAND80-2114, Table 2, NACA 0012, Re = 2e6 (Cl, Cd; "
                   "Cm measured at Re = 1.76e6 to 20 deg, derived from a moving centre of pressure "
                   "beyond; mirrored for negative angles)")
FLAT_PLATE_SOURCE = "flat plate, C_N = 2 sin(alpha) (Hoerner 1965, Fluid-Dynamic Drag, ch. 3)"


def _symmetric(half: np.ndarray, source: str) -> AirfoilTable:
    """A symmetric section's table from its 0..180 deg half: Cl odd, Cd even, Cm odd."""
    a = np.radians(half[:, 0])
    A = np.concatenate([-a[:0:-1], a])
    Cl = np.concatenate([-half[:0:-1, 1], half[:, 1]])
    Cd = np.concatenate([half[:0:-1, 2], half[:, 2]])
    Cm = np.concatenate([-half[:0:-1, 3], half[:, 3]]) if half.shape[1] > 3 else np.zeros_like(A)
    return AirfoilTable(A, Cl, Cd, Cm, source)


def naca0015_sk1981() -> AirfoilTable:
    """NACA 0015 at Re = 1e6 over -180..180 deg (Sheldahl & Klimas 1981)."""
    return _symmetric(_NACA0015_RE1E6, NACA0015_SOURCE)


def _naca0012_moment(half: np.ndarray) -> np.ndarray:
    """Cm of the NACA 0012 half table: measured to 20 deg, beyond it -C_N (x_cp - 1/4) with the
    centre of pressure moving linearly to the mid-chord at 90 deg and to 3/4 at 180 deg."""
    deg, cl, cd = half[:, 0], half[:, 1], half[:, 2]
    a = np.radians(deg)
    cn = cl * np.cos(a) + cd * np.sin(a)
    measured = dict(map(tuple, _NACA0012_CM_RE176E6))
    last = _NACA0012_CM_RE176E6[-1, 0]
    d_last = -measured[last] / float(cn[deg == last][0])  # x_cp - 1/4 at the last measured angle
    d = np.where(deg <= 90.0, d_last + (0.25 - d_last) * (deg - last) / (90.0 - last),
                 0.25 + 0.25 * (deg - 90.0) / 90.0)
    cm = -cn * d
    cm[-1] = 0.0  # 180 deg: no normal force (cl = 0, sin = 0); exact zero for the periodic ends
    for k, dk in enumerate(deg):
        if dk <= last:
            cm[k] = measured[dk]
    return cm


def naca0012_sk1981() -> AirfoilTable:
    """NACA 0012 at Re = 2e6 over -180..180 deg (Sheldahl & Klimas 1981; Cm as described in
    the module docstring)."""
    half = np.column_stack([_NACA0012_RE2E6, _naca0012_moment(_NACA0012_RE2E6)])
    return _symmetric(half, NACA0012_SOURCE)


def flat_plate(step_deg: float = 5.0) -> AirfoilTable:
    """The post-stall flat plate over -180..180 deg, sampled every ``step_deg``.

    C_N = 2 sin(alpha); Cl = C_N cos(alpha), Cd = C_N sin(alpha); centre of pressure at
    x_cp/c = 1/4 + (1/4) |alpha| / 90 deg for |alpha| <= 90 deg and its mirror image beyond
    (the plate is symmetric fore and aft), so Cm about the quarter chord = -C_N (x_cp - 1/4).
    """
    a = np.radians(np.arange(0.0, 180.0 + step_deg / 2, step_deg))
    cn = 2.0 * np.sin(a)
    frac = np.where(a <= np.pi / 2, a, np.pi - a) / (np.pi / 2)  # 0 at 0 and 180 deg, 1 at 90
    # past 90 deg the trailing edge leads: the centre of pressure is 1/4 chord from it
    xcp = np.where(a <= np.pi / 2, 0.25 + 0.25 * frac, 0.75 - 0.25 * frac)
    half = np.column_stack([np.degrees(a), cn * np.cos(a), cn * np.sin(a), -cn * (xcp - 0.25)])
    half[-1, 1] = 0.0
    return _symmetric(half, FLAT_PLATE_SOURCE)


BUILTIN = {"naca0015_sk1981_re1e6": naca0015_sk1981, "naca0012_sk1981_re2e6": naca0012_sk1981,
           "flat_plate": flat_plate}
"""Built-in airfoil tables by name (the ``data`` key of an ``[airfoils.NAME]`` table)."""


def builtin(name: str) -> AirfoilTable:
    """The built-in table ``name`` (a key of :data:`BUILTIN`)."""
    return BUILTIN[name]()


__all__ = ["AirfoilTable", "BUILTIN", "builtin", "flat_plate", "naca0012_sk1981", "naca0015_sk1981"]
