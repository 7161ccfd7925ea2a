"""JSBSim as the atmosphere and wind model of the co-simulation.

A minimal JSBSim aircraft of our own (``cosim/jsbsim/aircraft/flexbeam_probe``: metrics, mass
balance, an empty ``<ground_reactions/>``, no aerodynamics, no engines) is loaded into an
``FGFDMExec`` whose equations of motion are frozen (``simulation/models/FGPropagate/enabled =
0``).  Each call of :meth:`JSBSimAtmosphere.sample` writes the geometric altitude
(``position/h-sl-ft``), advances JSBSim one step (so its atmosphere and winds update) and reads
density, temperature, speed of sound and the total wind in north-east-down axes, converted to SI.

``run_ic()`` is called once, at construction: calling it every step would reset turbulence.

Turbulence (:class:`Turbulence`): JSBSim's MIL-F-8785C models, ``atmosphere/turb-type`` 3
(Milspec, Dryden forms of MIL-STD-1797A) or 4 (Tustin), with
``atmosphere/turbulence/milspec/severity`` (probability-of-exceedance index 1..7, used above
2000 ft), ``atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps`` (used below 2000 ft) and
``simulation/randomseed``.  These models need a non-zero airspeed: the airspeed is imposed as a
steady head wind on the vehicle at rest (:meth:`JSBSimAtmosphere.set_airspeed`), and that head
wind is subtracted again from the wind that :meth:`JSBSimAtmosphere.sample` returns.

Propulsion (``engines > 0``): a probe aircraft with that many electric motors
(``cosim/jsbsim/engine/flexbeam_motor.xml``) driving fixed-pitch propellers
(``flexbeam_prop.xml``) is written to a temporary directory; throttles are set through
``fcs/throttle-cmd-norm[i]`` and the thrust read from ``propulsion/engine[i]/thrust-lbs``.
"""
from __future__ import annotations

import math
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

FT = 0.3048                      # m per ft
SLUG_FT3 = 515.3788184           # kg/m^3 per slug/ft^3
RANKINE = 1.0 / 1.8              # K per degree Rankine

JSBSIM_ROOT = Path(__file__).resolve().parent / "jsbsim"
PROBE_AIRCRAFT = "flexbeam_probe"
LBF = 4.4482216152605           # N per lbf
TURB_TYPES = {"milspec": 3, "tustin": 4}

# MIL-F-8785C Fig. 7 as tabulated in JSBSim's FGWinds: RMS turbulence intensity (ft/s) vs
# altitude (ft), one row per probability-of-exceedance index 1..7.
_POE_ALT_FT = np.array([500.0, 1750.0, 3750.0, 7500.0, 15000.0, 25000.0, 35000.0, 45000.0, 55000.0,
                        65000.0, 75000.0, 80000.0])
_POE_SIGMA_FPS = np.array([
    [3.2, 2.2, 1.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [4.2, 3.6, 3.3, 1.6, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [6.6, 6.9, 7.4, 6.7, 4.6, 2.7, 0.4, 0.0, 0.0, 0.0, 0.0, 0.0],
    [8.6, 9.6, 10.6, 10.1, 8.0, 6.6, 5.0, 4.2, 2.7, 0.0, 0.0, 0.0],
    [11.8, 13.0, 16.0, 15.1, 11.6, 9.7, 8.1, 8.2, 7.9, 4.9, 3.2, 2.1],
    [15.6, 17.6, 23.0, 23.6, 22.1, 20.0, 16.0, 15.1, 12.1, 7.9, 6.2, 5.1],
    [18.7, 21.5, 28.4, 30.2, 30.7, 31.0, 25.2, 23.1, 17.5, 10.7, 8.4, 7.2]])


@dataclass(frozen=True)
class Turbulence:
    """JSBSim MIL-F-8785C turbulence settings.

    Parameters
    ----------
    type : {"milspec", "tustin"}
        JSBSim's ``atmosphere/turb-type`` 3 or 4.
    severity : int
        Probability-of-exceedance index, 0 (off) to 7 (3: moderate, 5: severe); sets the
        intensity above 2000 ft.
    wind_at_20ft_m_s : float
        Wind speed at 20 ft, m/s; sets the intensity below 1000 ft.
    seed : int
        JSBSim's ``simulation/randomseed``.
    """

    type: str = "milspec"
    severity: int = 0
    wind_at_20ft_m_s: float = 0.0
    seed: int = 0

    def nominal_sigma_m_s(self, altitude_m: float) -> float:
        """The vertical RMS intensity the model is built for at ``altitude_m`` (MIL-F-8785C), m/s.

        Parameters
        ----------
        altitude_m : float
            Altitude, m (above ground: JSBSim uses the altitude above sea level here).

        Returns
        -------
        float
        """
        h = max(altitude_m / FT, 10.0)
        low = 0.1 * self.wind_at_20ft_m_s / FT
        if self.severity <= 0:
            high = 0.0
        else:
            high = float(np.interp(h, _POE_ALT_FT, _POE_SIGMA_FPS[min(self.severity, 7) - 1]))
        if h <= 1000.0:
            sig = low
        elif h <= 2000.0:
            sig = low + (h - 1000.0) / 1000.0 * (high - low)
        else:
            sig = high
        return sig * FT


def _probe_with_engines(n: int) -> Path:
    """Write a probe aircraft with ``n`` motor + propeller pairs; return its aircraft directory."""
    base = Path(tempfile.gettempdir()) / "flexbeam-cosim-jsbsim" / "aircraft"
    name = f"flexbeam_probe_{n}e"
    d = base / name
    d.mkdir(parents=True, exist_ok=True)
    src = (JSBSIM_ROOT / "aircraft" / PROBE_AIRCRAFT / f"{PROBE_AIRCRAFT}.xml").read_text(encoding="utf-8")
    engines = "".join(f"""
    <engine file="flexbeam_motor">
      <feed>0</feed>
      <thruster file="flexbeam_prop">
        <location unit="M"> <x> 0 </x> <y> {2.0 * i} </y> <z> 0 </z> </location>
        <orient unit="DEG"> <roll> 0 </roll> <pitch> 0 </pitch> <yaw> 0 </yaw> </orient>
      </thruster>
    </engine>""" for i in range(n))
    tank = """
    <tank type="FUEL"> <location unit="M"> <x> 0 </x> <y> 0 </y> <z> 0 </z> </location>
      <capacity unit="KG"> 1 </capacity> <contents unit="KG"> 1 </contents> </tank>"""
    text = src.replace('name="flexbeam_probe"', f'name="{name}"').replace(
        "<propulsion/>", f"<propulsion>{engines}{tank}\n  </propulsion>")
    f = d / f"{name}.xml"
    if not f.is_file() or f.read_text(encoding="utf-8") != text:
        f.write_text(text, encoding="utf-8")
    return base


@dataclass(frozen=True)
class AtmosphereSample:
    """The atmosphere at one point and time.

    Attributes
    ----------
    density_kg_m3 : float
    temperature_K : float
    speed_of_sound_m_s : float
    wind_ned_m_s : ndarray, shape (3,)
        Total wind (steady plus turbulence) in north-east-down axes, m/s.
    """

    density_kg_m3: float
    temperature_K: float
    speed_of_sound_m_s: float
    wind_ned_m_s: np.ndarray


class JSBSimAtmosphere:
    """A JSBSim instance used as an atmosphere and wind source only.

    Parameters
    ----------
    altitude_m : float
        Initial geometric altitude above sea level, m.
    dt : float
        JSBSim's time step, s (one :meth:`sample` advances JSBSim by this much).
    wind_ned_m_s : sequence of 3 float
        Steady wind, north-east-down, m/s.
    aircraft : str
        Name of the JSBSim aircraft under ``root/aircraft``.
    root : path-like, optional
        JSBSim root directory (default: ``cosim/jsbsim``).
    turbulence : Turbulence, optional
        Turbulence settings (default: none).
    airspeed_m_s : float
        Airspeed imposed as a head wind (see :meth:`set_airspeed`); turbulence needs it non-zero.
    engines : int
        Number of electric motor + propeller pairs (0: the probe without engines).
    substeps : int
        JSBSim steps per :meth:`sample` (each of ``dt``).
    """

    def __init__(self, altitude_m: float = 20000.0, dt: float = 0.01, wind_ned_m_s=(0.0, 0.0, 0.0),
                 aircraft: str = PROBE_AIRCRAFT, root: str | os.PathLike | None = None,
                 turbulence: Turbulence | None = None, airspeed_m_s: float = 0.0, engines: int = 0,
                 substeps: int = 1):
        os.environ.setdefault("JSBSIM_DEBUG", "0")  # no start-up banner
        import jsbsim

        root = Path(root) if root is not None else JSBSIM_ROOT
        self.fdm = jsbsim.FGFDMExec(str(root), None)
        self.fdm.set_debug_level(0)
        self.engines = int(engines)
        self.substeps = max(int(substeps), 1)
        if self.engines > 0:
            self.fdm.set_aircraft_path(str(_probe_with_engines(self.engines)))
            self.fdm.set_engine_path(str(JSBSIM_ROOT / "engine"))
            aircraft = f"flexbeam_probe_{self.engines}e"
        if not self.fdm.load_model(aircraft):
            raise RuntimeError(f"JSBSim could not load aircraft {aircraft!r} from {root / 'aircraft'}")
        self.dt = float(dt)
        self.fdm.set_dt(self.dt)
        self.fdm["ic/h-sl-ft"] = altitude_m / FT
        self.fdm["ic/u-fps"] = 0.0
        self.fdm.run_ic()
        self.fdm["simulation/models/FGPropagate/enabled"] = 0
        self.airspeed_m_s = 0.0
        self.steady_wind_ned_m_s = np.zeros(3)
        self.set_steady_wind(wind_ned_m_s)
        self.set_airspeed(airspeed_m_s)
        self.altitude_m = float(altitude_m)
        self.turbulence = turbulence
        if turbulence is not None:
            if turbulence.type not in TURB_TYPES:
                raise ValueError(f"turbulence type {turbulence.type!r}: expected one of {sorted(TURB_TYPES)}")
            self.fdm["simulation/randomseed"] = int(turbulence.seed)
            self.fdm["atmosphere/turb-type"] = TURB_TYPES[turbulence.type]
            self.fdm["atmosphere/turbulence/milspec/severity"] = int(turbulence.severity)
            self.fdm["atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps"] = turbulence.wind_at_20ft_m_s / FT
        for i in range(self.engines):
            self.fdm[f"propulsion/engine[{i}]/set-running"] = 1

    def set_steady_wind(self, wind_ned_m_s) -> None:
        """Set JSBSim's steady wind.

        Parameters
        ----------
        wind_ned_m_s : sequence of 3 float
            North, east, down components, m/s.
        """
        self.steady_wind_ned_m_s = np.array([float(c) for c in wind_ned_m_s])
        self._write_wind()

    def set_airspeed(self, airspeed_m_s: float) -> None:
        """Impose an airspeed on JSBSim's vehicle (at rest, heading north) as a head wind.

        The head wind (``-airspeed`` north) is added to the steady wind in JSBSim and subtracted
        from the wind :meth:`sample` returns.  Turbulence time scales and the propellers'
        advance ratio use this airspeed.

        Parameters
        ----------
        airspeed_m_s : float
        """
        self.airspeed_m_s = float(airspeed_m_s)
        self._write_wind()

    def _write_wind(self) -> None:
        n, e, d = self.steady_wind_ned_m_s
        self.fdm["atmosphere/wind-north-fps"] = (n - self.airspeed_m_s) / FT
        self.fdm["atmosphere/wind-east-fps"] = e / FT
        self.fdm["atmosphere/wind-down-fps"] = d / FT

    def set_cosine_gust(self, down_m_s: float, duration_s: float) -> None:
        """Arm JSBSim's 1-cos gust (FGWinds "cosine gust", north-east-down frame): a vertical
        wind rising as (1 - cos) to ``down_m_s`` (negative: upward) in half of ``duration_s`` and
        back to zero in the other half.  :meth:`start_gust` starts it.

        Parameters
        ----------
        down_m_s : float
            Peak down component, m/s.
        duration_s : float
            s (a gust of length L met at airspeed U lasts L / U).
        """
        if not duration_s > 0:
            raise ValueError(f"the gust duration must be positive, got {duration_s!r} s")
        f = self.fdm
        f["atmosphere/cosine-gust/startup-duration-sec"] = 0.5 * duration_s
        f["atmosphere/cosine-gust/steady-duration-sec"] = 0.0
        f["atmosphere/cosine-gust/end-duration-sec"] = 0.5 * duration_s
        f["atmosphere/cosine-gust/magnitude-ft_sec"] = abs(down_m_s) / FT
        f["atmosphere/cosine-gust/frame"] = 3  # local (north-east-down)
        f["atmosphere/cosine-gust/X-velocity-ft_sec"] = 0.0
        f["atmosphere/cosine-gust/Y-velocity-ft_sec"] = 0.0
        f["atmosphere/cosine-gust/Z-velocity-ft_sec"] = 1.0 if down_m_s >= 0 else -1.0

    def start_gust(self) -> None:
        """Start the gust armed by :meth:`set_cosine_gust`: the next :meth:`sample` is its
        first point (zero), each later one a step of ``dt`` further along it."""
        self.fdm["atmosphere/cosine-gust/start"] = 1

    def set_throttle(self, throttle) -> None:
        """Set every engine's throttle command (``fcs/throttle-cmd-norm[i]``).

        Parameters
        ----------
        throttle : float or sequence of float
            0..1, one for all engines or one per engine.
        """
        th = np.broadcast_to(np.asarray(throttle, dtype=float), (self.engines,))
        for i, v in enumerate(th):
            self.fdm[f"fcs/throttle-cmd-norm[{i}]"] = float(np.clip(v, 0.0, 1.0))

    def thrust_N(self) -> np.ndarray:
        """Each engine's thrust (``propulsion/engine[i]/thrust-lbs``), N.

        Returns
        -------
        ndarray, shape (engines,)
        """
        return np.array([self.fdm[f"propulsion/engine[{i}]/thrust-lbs"] for i in range(self.engines)]) * LBF

    def advance(self, seconds: float) -> None:
        """Run JSBSim alone for ``seconds`` (e.g. to spin the propellers up).

        Parameters
        ----------
        seconds : float
        """
        for _ in range(int(round(seconds / self.dt))):
            if not self.fdm.run():
                raise RuntimeError("JSBSim stopped (FGFDMExec.run returned false)")

    def spin_up(self, tol: float = 1e-4, max_s: float = 60.0, chunk_s: float = 0.5) -> np.ndarray:
        """Run JSBSim alone until every engine's thrust settles.

        Parameters
        ----------
        tol : float
            Relative change of the thrust over ``chunk_s`` below which it has settled.
        max_s : float
            Give up (``RuntimeError``) after this long.
        chunk_s : float

        Returns
        -------
        ndarray
            The settled thrusts, N.
        """
        last = self.thrust_N()
        t = 0.0
        while t < max_s:
            self.advance(chunk_s)
            t += chunk_s
            now = self.thrust_N()
            if np.all(np.abs(now - last) <= tol * np.maximum(np.abs(now), 1e-3)):
                return now
            last = now
        raise RuntimeError(f"the propeller thrust did not settle within {max_s} s")

    def sample(self, altitude_m: float, advance: bool = True) -> AtmosphereSample:
        """The atmosphere at ``altitude_m``, after advancing JSBSim one step.

        Parameters
        ----------
        altitude_m : float
            Geometric altitude above sea level, m.
        advance : bool
            Run JSBSim one step (``False``: read the properties as they are).

        Returns
        -------
        AtmosphereSample
        """
        if not math.isfinite(altitude_m):
            raise ValueError(f"altitude {altitude_m!r} m is not finite")
        f = self.fdm
        f["position/h-sl-ft"] = altitude_m / FT
        self.altitude_m = float(altitude_m)
        if advance:
            for _ in range(self.substeps):
                if not f.run():
                    raise RuntimeError("JSBSim stopped (FGFDMExec.run returned false)")
        # (plain floats, one array: this runs at every macro step)
        wind = np.array((f["atmosphere/total-wind-north-fps"] * FT + self.airspeed_m_s,
                         f["atmosphere/total-wind-east-fps"] * FT, f["atmosphere/total-wind-down-fps"] * FT))
        return AtmosphereSample(density_kg_m3=f["atmosphere/rho-slugs_ft3"] * SLUG_FT3,
                                temperature_K=f["atmosphere/T-R"] * RANKINE,
                                speed_of_sound_m_s=f["atmosphere/a-fps"] * FT,
                                wind_ned_m_s=wind)

    def density(self, altitude_m: float) -> float:
        """Density at ``altitude_m`` (m, geometric), kg/m^3, without advancing JSBSim's clock.

        Parameters
        ----------
        altitude_m : float

        Returns
        -------
        float
        """
        self.fdm.suspend_integration()
        try:
            return self.sample(altitude_m, advance=True).density_kg_m3
        finally:
            self.fdm.resume_integration()
