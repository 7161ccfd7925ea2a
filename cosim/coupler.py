"""The per-macro-step coupling of the co-simulation: FMU inputs from its outputs and the world.

At each macro-step boundary ``t_k`` :class:`Coupler` takes the FMU's outputs there and returns
the inputs to hold over ``[t_k, t_k + H)``: the density and the wind from JSBSim at the FMU's
altitude (the scenario's discrete gust started at the first sample at or after its start
time), the controllers' commands (stepped on the outputs at ``t_k``), the command schedules
and the propulsion (a controller's commands override the scheduled ones; its throttle drives
the engines).  Names are the FMU's (:mod:`flexbeam.system.signals`).
"""
from __future__ import annotations

import numpy as np

from .atmosphere import JSBSimAtmosphere
from .checks import Ports
from .scenario import Scenario


class Coupler:
    """The inputs of each macro step, from the FMU's outputs at its start.

    Parameters
    ----------
    sc : Scenario
    ports : Ports
    atm : JSBSimAtmosphere
        The atmosphere, stepped by ``sc.macro_step_s``.
    trim : dict of str -> float
        Trim value of each control input.
    trim_thrust : float
        Total trim thrust, N.
    y0 : dict of str -> float
        The FMU's outputs after initialisation (controller set-points default to them).
    prop : JSBSimAtmosphere, optional
        JSBSim's engines (``propulsion = "jsbsim"``), spun up at ``trim_throttle``.
    trim_throttle : float, optional
    """

    def __init__(self, sc: Scenario, ports: Ports, atm: JSBSimAtmosphere, trim: dict, trim_thrust: float,
                 y0: dict, prop: JSBSimAtmosphere | None = None, trim_throttle: float | None = None):
        self.sc, self.ports, self.atm, self.prop = sc, ports, atm, prop
        self.trim, self.trim_thrust, self.trim_throttle = trim, trim_thrust, trim_throttle
        n_thrust = max(len(ports.thrust_inputs), 1)
        base = {**trim, **{n: trim_thrust / n_thrust for n in ports.thrust_inputs},
                "throttle": trim_throttle if prop is not None else
                (trim_thrust / sc.max_thrust_N if sc.max_thrust_N else 0.0)}
        self.setpoint_base = {}
        self.blocks = []
        for spec in sc.controllers:
            for j, n in enumerate(spec.inputs):
                self.setpoint_base[n] = spec.setpoint[j] if spec.setpoint is not None else float(y0[n])
            self.blocks.append(spec.build([base.get(n, 0.0) for n in spec.outputs]))
        self.setpoint_names = sorted(self.setpoint_base)
        self._gust_started = False
        self._sample = None
        self._last_ctrl: dict = {}
        if sc.gust is not None:
            atm.set_cosine_gust(-sc.gust.amplitude_m_s, sc.gust.length_m / sc.airspeed_m_s)

    def inputs(self, t: float, y: dict, final: bool = False):
        """The FMU inputs to hold from ``t``, given its outputs ``y`` at ``t``.

        Parameters
        ----------
        t : float
            Macro-step boundary, s.
        y : dict of str -> float
            The FMU outputs at ``t``.
        final : bool
            The last boundary (no step follows): the atmosphere, controllers and engines are
            not advanced; the values held over the last step are returned for the record.

        Returns
        -------
        u : dict of str -> float
            Every FMU input.
        throttle : float
            NaN when there is no throttle.
        thrust : float
            Total thrust, N.
        setpoints : dict of str -> float
            The controllers' set-points at ``t``.
        """
        sc, H, ports = self.sc, self.sc.macro_step_s, self.ports
        alt = y["altitude_m"]
        if sc.gust is not None and not self._gust_started and t >= sc.gust.start_s - 1e-9 * H:
            self.atm.start_gust()  # JSBSim's cosine gust: zero at this sample, then along its profile
            self._gust_started = True
        if not final or self._sample is None:
            if sc.turbulence is not None:
                self.atm.set_airspeed(y["airspeed_m_s"])
            self._sample = self.atm.sample(alt)
        a = self._sample
        rho = sc.density_kg_m3 if sc.density_kg_m3 is not None else a.density_kg_m3
        wind = [float(w) for w in a.wind_ned_m_s]
        # controllers first: they may command the throttle that the propulsion needs
        ctrl, sps = {}, {}
        if self.blocks:
            sps = {n: sc.setpoints[n](t, b) if n in sc.setpoints else b for n, b in self.setpoint_base.items()}
            for blk in self.blocks:
                if not final:
                    ctrl.update(blk.step(y, sps, H))
                else:  # the last row: the commands held over the last step
                    ctrl.update({n: self._last_ctrl[n] for n in blk.outputs})
            self._last_ctrl = ctrl
        throttle, thrust, engine_thrust = self._propulsion(t, y, alt, ctrl, final)
        u = {"density_kg_m3": rho, "wind_north_m_s": wind[0], "wind_east_m_s": wind[1], "wind_down_m_s": wind[2]}
        for i, n in enumerate(ports.thrust_inputs):
            u[n] = engine_thrust[i] if engine_thrust is not None else thrust / len(ports.thrust_inputs)
        for n in ports.controls:
            u[n] = sc.commands[n](t, self.trim.get(n, 0.0)) if n in sc.commands else self.trim.get(n, 0.0)
        u.update({n: v for n, v in ctrl.items() if n != "throttle"})
        if self.prop is None and any(n in ctrl for n in ports.thrust_inputs):
            thrust = float(sum(u[n] for n in ports.thrust_inputs))  # a controller commands it
        return u, throttle, thrust, sps

    def _propulsion(self, t, y, alt, ctrl, final):
        """(throttle, total thrust, per-engine thrust or None) for the step from ``t``."""
        sc = self.sc
        if self.prop is not None:
            throttle = ctrl["throttle"] if "throttle" in ctrl else (
                sc.commands["throttle"](t, self.trim_throttle) if "throttle" in sc.commands else self.trim_throttle)
            if not final:
                self.prop.set_airspeed(y["airspeed_m_s"])
                self.prop.set_throttle(throttle)
                self.prop.sample(alt)
            engine_thrust = self.prop.thrust_N()
            return throttle, float(np.sum(engine_thrust)), engine_thrust
        if "throttle" in ctrl or "throttle" in sc.commands:
            throttle = ctrl["throttle"] if "throttle" in ctrl else sc.commands["throttle"](t)
            return throttle, throttle * sc.max_thrust_N, None
        if "thrust_N" in sc.commands:
            return np.nan, sc.commands["thrust_N"](t, self.trim_thrust), None
        return np.nan, self.trim_thrust, None
