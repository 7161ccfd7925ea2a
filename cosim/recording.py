"""What a co-simulation run records: :class:`Recording`, one row per macro-step boundary.

Signal names are the FMU's (:mod:`flexbeam.system.signals`: SI units in the names, NED axes); the
time is ``time_s`` (exact decimals k H).  CSV through :mod:`flexbeam.io.csvio`, the one writer of
the project: the outputs, then every input the run set (an input it never set, such as the
throttle of a run without JSBSim propulsion, has no column).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from flexbeam.io import write_columns

#: The main signals, recorded first and plotted.
RECORDED = ("altitude_m", "airspeed_m_s", "alpha_rad", "pitch_rad", "tip_dz_wing_m", "thrust_N", "density_kg_m3")


@dataclass
class Recording:
    """What a co-simulation run recorded, one row per macro-step boundary.

    Attributes
    ----------
    time_s : ndarray
        s.
    altitude_m, airspeed_m_s, alpha_rad, pitch_rad, tip_dz_wing_m, thrust_N, density_kg_m3 : ndarray
        The main signals (thrust and density: the inputs held over the step that starts there).
    outputs : dict of str to ndarray
        Every FMU output.
    inputs : dict of str to ndarray
        Every FMU input as set at that time, ``throttle`` and the controllers' set-points
        ``setpoint:<output>``.
    status : str
        ``"ok"`` or ``"stopped"``.
    message : str
        Why the run stopped (empty when it completed).
    retries : list of (float, int)
        Macro steps the FMU refused and that were redone from its saved state: (start time, s;
        number of sub-steps that succeeded).
    record : tuple of str or None
        The signals the scenario asked to record beyond the main ones (None: all).
    stepping_wall_time_s : float
        Wall time of the macro-step loop, from just before the first ``doStep`` to the end of
        the last macro step (set-up excluded), s.
    stepping_cpu_time_s : float
        CPU time of this thread over the same loop (what a loaded machine does not inflate), s.
    validity : flexbeam.timedomain.validity.ValidityReport or None
        Where the run left the range of the FMU's aerodynamic model, from the recorded
        ``max_alpha_<surface>_rad`` and ``beta_rad`` at the macro-step boundaries and the ranges
        in the FMU's model data (None: an FMU without the monitoring).
    validity_log : list of str
        The FMU's own validity warnings (each event once, seen at its internal steps' outputs
        at the end of every communication step).
    title : str
        The aircraft and the case (scenario, condition, gust or turbulence), for plots and the
        summary.
    """

    time_s: np.ndarray
    altitude_m: np.ndarray
    airspeed_m_s: np.ndarray
    alpha_rad: np.ndarray
    pitch_rad: np.ndarray
    tip_dz_wing_m: np.ndarray
    thrust_N: np.ndarray
    density_kg_m3: np.ndarray
    outputs: dict = field(default_factory=dict)
    inputs: dict = field(default_factory=dict)
    status: str = "ok"
    message: str = ""
    retries: list = field(default_factory=list)
    record: tuple | None = None
    stepping_wall_time_s: float = 0.0
    stepping_cpu_time_s: float = 0.0
    validity: object = None
    validity_log: list = field(default_factory=list)
    title: str = ""

    def summary(self) -> str:
        """A few lines: the case, the run and the main signals' ranges (also the ``repr``; the
        arrays stay in the attributes).

        Returns
        -------
        str
        """
        t = np.asarray(self.time_s)
        head = f"Recording ({self.title or 'co-simulation'}): {len(t)} samples"
        if len(t):
            head += f", {t[0]:g} .. {t[-1]:g} s"
        head += f", {self.status}" + (f" ({self.message[:160]})" if self.message else "")
        lines = [head]
        if len(t):
            lines.append("  " + ", ".join(f"{k} {np.nanmin(getattr(self, k)):.5g} .. {np.nanmax(getattr(self, k)):.5g}"
                                          for k in ("altitude_m", "airspeed_m_s", "alpha_rad", "pitch_rad",
                                                    "tip_dz_wing_m") if np.any(np.isfinite(getattr(self, k)))))
        lines.append(f"  {len(self.outputs)} outputs, {len(self.inputs)} inputs recorded"
                     + (f"; {len(self.retries)} macro step(s) redone" if self.retries else "")
                     + ("; outside the aerodynamic model's range" if self.validity is not None and not self.validity.ok
                        else ""))
        lines.append("  arrays in .time_s, .outputs[name], .inputs[name]; .plot(), .to_csv()")
        return "\n".join(lines)

    __repr__ = summary

    @property
    def time(self):
        """Renamed: the recorded times are :attr:`time_s`."""
        raise AttributeError("Recording.time is now Recording.time_s (the recorded times, s)")

    def columns(self) -> dict:
        """The signals as named columns: time and the main ones first, then the FMU outputs and
        inputs (all of them, or those of the scenario's ``record`` list).

        Returns
        -------
        dict of str to ndarray
        """
        cols = {"time_s": self.time_s}
        for k in RECORDED:
            cols[k] = getattr(self, k)
        for d in (self.outputs, self.inputs):
            for k, v in d.items():
                if d is self.inputs and not np.any(np.isfinite(np.asarray(v, float))):
                    continue  # an input the run never set (the throttle without JSBSim's motors)
                if self.record is None or k in self.record or k.startswith("max_alpha_"):
                    cols.setdefault(k, v)  # (the validity outputs always)
        return cols

    def to_csv(self, path) -> Path:
        """Write the recording as CSV (:mod:`flexbeam.io.csvio`; :meth:`columns`: an input the run
        never set has no column, a missing value elsewhere is an empty cell).

        Parameters
        ----------
        path : path-like

        Returns
        -------
        Path
        """
        return write_columns(path, self.columns())

    def plot(self, path=None, title: str | None = None):
        """Plot the run: the inputs that vary (JSBSim's wind as updraft and horizontal
        components, thrust or throttle, controls, density), then altitude, airspeed, angle of
        attack, pitch, tip deflection and each surface's largest angle of attack (with the
        model's range), angles in degrees, no offset on any axis; a signal that stays constant
        gets no panel but its value under the plot.

        Drawn on a stand-alone matplotlib figure: the pyplot backend (a notebook's) is left alone.

        Parameters
        ----------
        path : path-like, optional
            Image file (PNG) to write.
        title : str, optional
            Default :attr:`title` (the aircraft and the case).

        Returns
        -------
        matplotlib.figure.Figure
        """
        from matplotlib.figure import Figure

        from flexbeam.io.plot import time_history_figure
        from flexbeam.timedomain.simulate import plotted_inputs

        outputs = [(k, getattr(self, k)) for k in ("altitude_m", "airspeed_m_s", "alpha_rad", "pitch_rad",
                                                   "tip_dz_wing_m")]
        alphas = [k for k in self.outputs if k.startswith("max_alpha_")]
        outputs += [(k, self.outputs[k]) for k in alphas]
        inputs = plotted_inputs({k: v for k, v in self.inputs.items() if not k.startswith("setpoint:")})
        fig = Figure()
        axes = time_history_figure(fig, self.time_s, inputs, outputs, title or self.title or "co-simulation")
        lims = self.validity.surfaces if self.validity is not None else {}
        for k in alphas:  # the validity monitoring: the range of the surface's model
            v = lims.get(k[len("max_alpha_"):-len("_rad")])
            ax = axes.get(k)
            if v is not None and ax is not None:
                for b in (v.low_rad, v.high_rad):
                    if np.isfinite(b):
                        ax.axhline(np.degrees(b), color="r", lw=0.6, ls="--")
        first = next(iter(axes.values()))
        if self.status != "ok":
            first.set_title(f"stopped: {self.message}", fontsize=8, loc="right", color="r")
        elif self.validity is not None and not self.validity.ok:
            first.set_title("outside the aerodynamic model's range: " + "; ".join(
                m.split(" (max")[0] for m in self.validity.messages()), fontsize=6, loc="right", color="r")
        if path is not None:
            path = Path(path)
            path.parent.mkdir(parents=True, exist_ok=True)
            fig.savefig(path, dpi=100, bbox_inches="tight")
        return fig


class Recorder:
    """Rows of a run as they come, written into arrays allocated once and assembled into a
    :class:`Recording` at the end.

    Parameters
    ----------
    outputs, inputs : list of str
        The FMU's output and input names.
    setpoints : list of str
        Controller inputs whose set-points are recorded.
    rows : int
        Rows expected (the arrays grow when more come).
    """

    def __init__(self, outputs, inputs, setpoints, rows: int = 64):
        self.out_names, self.in_names, self.sp_names = list(outputs), list(inputs), list(setpoints)
        rows = max(int(rows), 1)
        self.n = 0
        self.times = np.empty(rows)
        self.Y = np.empty((rows, len(self.out_names)))
        # the inputs, then throttle and thrust
        self.U = np.empty((rows, len(self.in_names) + 2))
        self.S = np.empty((rows, len(self.sp_names)))

    def _grow(self):
        for k in ("times", "Y", "U", "S"):
            a = getattr(self, k)
            setattr(self, k, np.concatenate([a, np.empty_like(a)]))

    def add(self, t: float, y, u: dict, throttle: float, thrust: float, setpoints: dict | None) -> None:
        """Record one macro-step boundary.

        Parameters
        ----------
        t : float
            s.
        y : array_like
            The FMU outputs there (copied).
        u : dict
            The inputs set for the step that starts there.
        throttle, thrust : float
            The throttle (NaN without one) and the total thrust, N.
        setpoints : dict or None
            The controllers' set-points.
        """
        if self.n == len(self.times):
            self._grow()
        i = self.n
        self.times[i] = t
        self.Y[i] = y
        row = self.U[i]
        for j, name in enumerate(self.in_names):
            row[j] = u.get(name, np.nan)
        row[-2], row[-1] = throttle, thrust
        for j, name in enumerate(self.sp_names):
            self.S[i, j] = setpoints[name]
        self.n = i + 1

    def recording(self, status: str, message: str, retries: list, record, stepping_wall_time_s: float,
                  stepping_cpu_time_s: float = 0.0) -> Recording:
        """The :class:`Recording` of the rows so far.

        Parameters
        ----------
        status, message : str
        retries : list
        record : tuple or None
        stepping_wall_time_s, stepping_cpu_time_s : float

        Returns
        -------
        Recording
        """
        n = self.n
        Y, U, S = self.Y[:n].copy(), self.U[:n].copy(), self.S[:n].copy()
        outputs = {name: Y[:, j] for j, name in enumerate(self.out_names)}
        inputs = {name: U[:, j] for j, name in enumerate(self.in_names)}
        inputs["throttle"] = U[:, -2]  # (NaN without one: Recording.columns leaves it out)
        for j, name in enumerate(self.sp_names):
            inputs[f"setpoint:{name}"] = S[:, j]
        missing = np.full(n, np.nan)
        return Recording(time_s=self.times[:n].copy(), altitude_m=outputs["altitude_m"],
                         airspeed_m_s=outputs["airspeed_m_s"], alpha_rad=outputs["alpha_rad"],
                         pitch_rad=outputs["pitch_rad"], tip_dz_wing_m=outputs.get("tip_dz_wing_m", missing),
                         thrust_N=U[:, -1], density_kg_m3=inputs["density_kg_m3"], outputs=outputs, inputs=inputs,
                         status=status, message=message, retries=retries, record=record,
                         stepping_wall_time_s=stepping_wall_time_s, stepping_cpu_time_s=stepping_cpu_time_s)
