"""Results of a sweep: :class:`SweepPoint`, :class:`SweepResult`, CSV/JSON and the root locus."""
from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from ..io.csvio import write_rows


def _damping_ratio(lam: complex) -> float | None:
    """Damping ratio ``-Re / |lambda|`` of a root (None at the origin)."""
    return float(-lam.real / abs(lam)) if abs(lam) > 0 else None


@dataclass(frozen=True, eq=False)
class SweepPoint:
    """One case of a sweep.

    Attributes
    ----------
    value : float
        Parameter value.
    converged : bool
        Trim and stability succeeded.
    message : str
        Why the case failed ("" if it did not).
    angle_of_attack_rad, thrust_N : float
        Trim (NaN if failed); radians, as every angle of flexbeam's outputs
        (:attr:`angle_of_attack_deg` for a reader).
    controls_rad : dict of str -> float
    tip_deflection_m : float
        Largest vertical deflection of a tip of member "wing" (else the first member)
        relative to its reference node (the aircraft's reference node if on that member,
        else its middle node), m.
    eigenvalues : ndarray of complex
        The ``n_modes`` roots nearest the origin, Im >= 0 of each pair, by |lambda|, 1/s.
    labels : tuple of str
        Mode labels of the eigenvalues.
    seconds : float
        Wall time of the case (trim and stability), s.
    """

    value: float
    converged: bool
    message: str = ""
    angle_of_attack_rad: float = float("nan")
    thrust_N: float = float("nan")
    controls_rad: dict = field(default_factory=dict)
    tip_deflection_m: float = float("nan")
    eigenvalues: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))
    labels: tuple = ()
    seconds: float = 0.0

    @property
    def angle_of_attack_deg(self) -> float:
        """The trim angle of attack in degrees (for a reader; the data are radians)."""
        return float(np.degrees(self.angle_of_attack_rad))

    def to_json(self) -> dict:
        """This case as JSON-ready data (NaN as null; angles in radians)."""
        def num(x):
            return None if x is None or not np.isfinite(x) else float(x)

        return {"value": float(self.value), "converged": bool(self.converged), "message": self.message,
                "angle_of_attack_rad": num(self.angle_of_attack_rad), "thrust_N": num(self.thrust_N),
                "controls_rad": {k: num(v) for k, v in self.controls_rad.items()},
                "tip_deflection_m": num(self.tip_deflection_m), "seconds": float(self.seconds),
                "eigenvalues": [{"real": float(lam.real), "imag": float(lam.imag),
                                 "frequency_rad_s": float(abs(lam)),
                                 "damping_ratio": _damping_ratio(lam),
                                 "label": lab} for lam, lab in zip(self.eigenvalues, self.labels)]}


@dataclass(frozen=True, eq=False)
class SweepResult:
    """Outcome of :func:`run_sweep`.

    Attributes
    ----------
    name, parameter : str
    values : tuple of float
    points : list of SweepPoint
        One per value, in the order of ``values``.
    unit : str
        Unit of the values.
    wall_time_s : float
    jobs : int
        Number of chunks the values were split into.
    """

    name: str
    parameter: str
    values: tuple
    points: list
    unit: str = ""
    wall_time_s: float = 0.0
    jobs: int = 1

    def _controls(self) -> list[str]:
        names: list[str] = []
        for p in self.points:
            for k in p.controls_rad:
                if k not in names:
                    names.append(k)
        return names

    def to_csv(self, path: str | os.PathLike) -> None:
        """Write one row per case and root (a failed case: one row without a root).

        Columns: value, mode (1-based), real_1_s, imag_rad_s, frequency_rad_s,
        damping_ratio, label, converged, angle_of_attack_rad, thrust_N, one
        ``<control>_rad`` per control, tip_deflection_m, message (:mod:`flexbeam.io.csvio`: a
        missing value is an empty cell).

        Parameters
        ----------
        path : str or path-like
        """
        controls = self._controls()
        head = ["value", "mode", "real_1_s", "imag_rad_s", "frequency_rad_s", "damping_ratio", "label",
                "converged", "angle_of_attack_rad", "thrust_N", *[f"{c}_rad" for c in controls],
                "tip_deflection_m", "message"]

        def rows():
            for p in self.points:
                trim_cols = [bool(p.converged), p.angle_of_attack_rad, p.thrust_N,
                             *[p.controls_rad.get(c) for c in controls], p.tip_deflection_m, p.message]
                roots = list(zip(p.eigenvalues, p.labels)) or [(None, "")]
                for i, (lam, lab) in enumerate(roots, 1):
                    if lam is None:
                        yield [p.value, "", "", "", "", "", "", *trim_cols]
                    else:
                        yield [p.value, i, lam.real, lam.imag, abs(lam), _damping_ratio(lam), lab, *trim_cols]

        write_rows(path, head, rows())

    def to_json(self) -> dict:
        """The JSON contract of ``flexbeam sweep --json``."""
        return {"name": self.name, "parameter": self.parameter, "unit": self.unit,
                "values": [float(v) for v in self.values], "wall_time_s": float(self.wall_time_s),
                "jobs": int(self.jobs), "points": [p.to_json() for p in self.points]}

    def plot_root_locus(self, path: str | os.PathLike | None = None, title: str | None = None):
        """Root locus of the kept roots, coloured by the parameter value.

        Left: every kept root; right: a zoom on the two lowest oscillatory roots of every
        case (phugoid, Dutch roll ... as in the seed's Fig. 3).  The first case is marked
        with squares, the last with triangles; failed cases are left out.

        Parameters
        ----------
        path : str or path-like, optional
            Write the figure here (PNG, PDF ...).
        title : str, optional
            Default: the sweep's name.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from ..io.plot import _pyplot

        plt = _pyplot()
        from matplotlib import colors, ticker

        ok = [p for p in self.points if p.converged and len(p.eigenvalues)]
        fig, axes = plt.subplots(1, 2, figsize=(12, 5.2), constrained_layout=True)
        vals = [p.value for p in ok] or [0.0]
        lo, hi = min(vals), max(vals)
        if hi <= lo:
            lo, hi = lo - 0.5, hi + 0.5
        norm = colors.Normalize(lo, hi)
        cmap = plt.get_cmap("viridis")
        zoom = []
        for p in ok:
            osc = [lam for lam in p.eigenvalues if lam.imag > 1e-6 * max(abs(lam), 1e-12)]
            zoom += sorted(osc, key=abs)[:2]
        for ax in axes:
            for p in ok:
                lam = p.eigenvalues
                ax.scatter(lam.real, lam.imag, s=18, color=cmap(norm(p.value)), zorder=3)
            if ok:
                for p, marker, lab in ((ok[0], "s", f"first ({ok[0].value:g})"),
                                       (ok[-1], "^", f"last ({ok[-1].value:g})")):
                    ax.scatter(p.eigenvalues.real, p.eigenvalues.imag, s=80, facecolors="none",
                               edgecolors="k", marker=marker, label=lab, zorder=4)
            ax.axvline(0.0, color="0.5", lw=0.8)
            ax.axhline(0.0, color="0.8", lw=0.6)
            ax.set_xlabel("Re $\\lambda$ [1/s]")
            ax.set_ylabel("Im $\\lambda$ [rad/s]")
            ax.grid(True, alpha=0.3)
            ax.xaxis.set_major_locator(ticker.MaxNLocator(6))
        axes[0].set_title("kept roots")
        axes[1].set_title("zoom: lowest oscillatory roots")
        if zoom:
            z = np.array(zoom)
            x0, x1 = min(z.real.min(), 0.0), max(z.real.max(), 0.0)
            y0, y1 = 0.0, z.imag.max()
            dx, dy = max(x1 - x0, 1e-3), max(y1 - y0, 1e-3)
            axes[1].set_xlim(x0 - 0.15 * dx, x1 + 0.15 * dx)
            axes[1].set_ylim(max(0.0, z.imag.min() - 0.25 * dy) - 0.05 * dy, y1 + 0.15 * dy)
        if ok:
            axes[0].legend(loc="best", fontsize=8)
        sm = plt.cm.ScalarMappable(norm=norm, cmap=cmap)
        unit = f" [{self.unit}]" if self.unit and self.unit != "-" else ""
        fig.colorbar(sm, ax=axes, label=f"{self.parameter}{unit}")
        fig.suptitle(title or self.name)
        if path is not None:
            fig.savefig(path, dpi=120)
            plt.close(fig)
        return fig

    def summary(self) -> str:
        """A human-readable table of the cases."""
        lines = [f"{self.name}: {len(self.points)} cases of {self.parameter}"
                 f"{' [' + self.unit + ']' if self.unit else ''} in {self.wall_time_s:.2f} s "
                 f"({self.jobs} job{'s' if self.jobs > 1 else ''})",
                 f"  {'value':>10} {'alpha[deg]':>10} {'thrust[N]':>10} {'tip[m]':>8}  lowest oscillatory root"]
        for p in self.points:
            if not p.converged:
                lines.append(f"  {p.value:>10.4g}  FAILED: {p.message}")
                continue
            osc = [(lam, lab) for lam, lab in zip(p.eigenvalues, p.labels) if lam.imag > 1e-9]
            unstable = sum(1 for lam in p.eigenvalues if lam.real > 0)
            root = (f"{osc[0][0].real:+.4f} {osc[0][0].imag:+.4f}j ({osc[0][1]})" if osc else "none")
            lines.append(f"  {p.value:>10.4g} {p.angle_of_attack_deg:>10.3f} {p.thrust_N:>10.3f} "
                         f"{p.tip_deflection_m:>8.3f}  {root}{f'  [{unstable} unstable]' if unstable else ''}")
        return "\n".join(lines)

    def __repr__(self) -> str:
        """The head of :meth:`summary` (at most 8 cases): a short text, the arrays stay in .points."""
        lines = self.summary().splitlines()
        more = len(lines) - 10
        lines = lines[:10] + ([f"  ... and {more} more cases"] if more > 0 else [])
        return "\n".join(lines + ["  cases in .points; .to_csv(), .to_json(), .plot_root_locus()"])
