"""The compiled outputs and shape recovery of a system (``fmu_src/engine/outputs.c``).

:class:`NativeOutputs` writes the "out.*" arrays of a system
(:func:`flexbeam.engine.output_data.output_arrays`) into a model data image, reads it with the
engine and evaluates there the output signals (the names and NED scales of
:func:`flexbeam.system.signals.output_signals`) at a state, and the deformed shape of a state.
:class:`flexbeam.System` recovers shapes with it, :func:`flexbeam.linearize` differentiates the
outputs with it; the engine's march evaluates the same C functions every step.
"""
from __future__ import annotations

import ctypes as ct

import numpy as np

from . import binding
from .binding import EngineError, f64, vec
from .output_data import output_arrays


class NativeOutputs:
    """The compiled output evaluator and shape recovery of a system.

    Parameters
    ----------
    system : flexbeam.system.setup.SystemSetup
    outputs, constants, initial_altitude_m
        As :func:`flexbeam.engine.output_data.output_arrays` (default: the signals of
        :func:`flexbeam.system.signals.output_signals`).

    Attributes
    ----------
    names : list of str
        Output names, in the order of the C output vector.

    Raises
    ------
    EngineError
        The engine rejected the data (the reason in the message).
    """

    def __init__(self, system, outputs=None, constants=None, initial_altitude_m: float = 0.0):
        from ..system.signals import output_signals

        self._lib = L = binding.lib()
        arrays = output_arrays(system, outputs=outputs, constants=constants, initial_altitude_m=initial_altitude_m)
        self.arrays = arrays
        self.names = [o["name"] for o in (output_signals(system) if outputs is None else outputs)]
        self.n_out = len(self.names)
        self._o = ct.create_string_buffer(L.fb_outputs_sizeof())
        self._live = False
        table = binding.Table(arrays)  # (the outputs copy what they read)
        msg = ct.create_string_buffer(binding.MSG_LEN)
        binding.check(L.fb_outputs_init(self._o, ct.byref(table.data), msg), lambda: msg.value.decode())
        self._live = True
        lay, m = system.layout, system.mesh
        self._n_x, self._n_u, self._N, self._E = lay.n_x, lay.n_u, m.n_nodes, m.n_elements
        self._n_q = int(arrays["out.n_quantities"])
        self._y = np.empty(self.n_out)
        # the arguments of fb_outputs_eval live in buffers of their own with their pointers made
        # once: a pointer per call cost more than the C evaluation (linearize calls it ~600 times)
        self._args = {k: np.empty(n) for k, n in (("x", self._n_x), ("xdot", self._n_x), ("position", 3),
                                                    ("quaternion", 4), ("u", self._n_u), ("gust_wind", 3))}
        self._ptr = {k: f64(a) for k, a in self._args.items()}
        self._ptr_y = f64(self._y)

    def __del__(self):
        if getattr(self, "_live", False):
            self._live = False
            self._lib.fb_outputs_free(self._o)

    def c_names(self) -> list[str]:
        """The output names as the C side holds them (``fb_outputs_name``)."""
        return [self._lib.fb_outputs_name(self._o, i).decode() for i in range(self.n_out)]

    def c_index(self, name: str) -> int:
        """Index of an output name on the C side (``fb_outputs_index``), -1 if absent."""
        return int(self._lib.fb_outputs_index(self._o, name.encode()))

    def set_altitude(self, initial_altitude_m: float) -> None:
        """Set the initial altitude parameter (offsets ``altitude_m``)."""
        self._lib.fb_outputs_set_altitude(self._o, float(initial_altitude_m))

    def values(self, x, xdot, position, quaternion, u, gust_wind=None) -> np.ndarray:
        """The output vector (order of :attr:`names`, a fresh array).

        Parameters
        ----------
        x, xdot : ndarray (n,)
            Unknowns and their rates.
        position : ndarray (3,)
            Reference node, inertial file frame, m.
        quaternion : ndarray (4,)
            Its attitude [w, x, y, z], node frame -> inertial.
        u : ndarray (nu,)
            Inputs (the outputs read the uniform wind).
        gust_wind : ndarray (3,), optional
            A gust's wind at the reference node, inertial, m/s (added to the uniform wind).

        Raises
        ------
        EngineError
            FB_ERR_NONFINITE: an output is not finite.
        """
        ptr = self._ptr
        given = (("x", x), ("xdot", xdot), ("position", position), ("quaternion", quaternion), ("u", u))
        for name, a in given + ((("gust_wind", gust_wind),) if gust_wind is not None else ()):
            buf, a = self._args[name], np.asarray(a)
            if a.size != buf.size:
                raise ValueError(f"{name} has {a.size} values; expected {buf.size}")
            buf[:] = a if a.ndim == 1 else a.ravel()
        rc = self._lib.fb_outputs_eval(self._o, ptr["x"], ptr["xdot"], ptr["position"], ptr["quaternion"], ptr["u"],
                                       None if gust_wind is None else ptr["gust_wind"], self._ptr_y)
        if rc:
            raise EngineError(rc, "an output is not finite (fb_outputs_eval)")
        return self._y.copy()

    def quantities(self) -> np.ndarray:
        """The C quantity vector of the last evaluation (see ``outputs.h``)."""
        p = self._lib.fb_outputs_quantities(self._o)
        return np.ctypeslib.as_array(p, shape=(self._n_q,)).copy()

    def shape(self, x) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Deformed shape of state ``x``: node positions (N, 3), node frames (N, 3, 3), element
        start and end frames (E, 3, 3), file frame (:func:`flexbeam.analysis.shape.recover_shape`)."""
        x = vec(x, self._n_x, "x")
        pos, frame = np.empty((self._N, 3)), np.empty((self._N, 3, 3))
        es, ee = np.empty((self._E, 3, 3)), np.empty((self._E, 3, 3))
        rc = self._lib.fb_shape_recover(self._o, f64(x), f64(pos), f64(frame), f64(es), f64(ee))
        if rc:
            raise EngineError(rc, "the shape could not be recovered (fb_shape_recover)")
        return pos, frame, es, ee
