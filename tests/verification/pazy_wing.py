"""The Pazy wing (Technion): a clamped, very flexible wind-tunnel wing of semispan 0.55 m and
chord 0.1 m (aspect ratio 11 with its wall image), NACA 0018, built from the equivalent beam of
Riso & Cesnik (tests/data/pazy_technion_beam.csv, [RC23]).

Modelled: 15 beam elements on the published nodes, stiffness K11 (axial), K22 (torsion), K33
(out-of-plane), K44 (in-plane) and the axial/in-plane coupling K14 per element (the published
frame taken as flexbeam's: b1 root to tip, b3 up; the other couplings, below 2 %, left out), shear
stiff (the strain-based beam has none: 1e4 times the largest bending stiffness per m^2, as
Section.from_properties); the published lumped masses
as point masses at the nodes (centre-of-mass offsets and principal inertias; products of inertia
left out), a negligible distributed mass; the beam (reference axis) at 44 % of the chord, the
aerodynamic centre at 25 %; a thin-airfoil section (lift slope 2 pi, no camber, no moment about
the quarter chord, no drag); the root angle of attack as a uniform built-in twist (the whole wing
pitched nose up about its reference axis, the tunnel flow along -x: so a section rolled by the
bending sees the angle of attack reduced as the pitched wing does, which an incidence of the strips
alone would not; 16 % more tip deflection at 7 deg and 50 m/s); no gravity (the published
static and flutter results are without weight); sea-level density.

Frames: file frame x forward (upstream), y to port, z up; the wing runs along -y from the root at
the origin (the Nastran frame of the data, x aft and y along the span, turned by 180 deg about z).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from flexbeam.aero.data import Aerodynamics, Airfoil, Flight, LiftingSurface
from flexbeam.model.aircraft import Aircraft, Boundary, Member, NodeRef, PointMass, Polyline, Section

DATA = Path(__file__).resolve().parents[1] / "data" / "pazy_technion_beam.csv"
CHORD = 0.1  #: m
REFERENCE_AXIS = 0.44  #: fraction of the chord from the leading edge
DENSITY = 1.225  #: kg/m^3


def beam_data() -> dict[str, np.ndarray]:
    """The columns of tests/data/pazy_technion_beam.csv (SI; element columns NaN at the last node)."""
    lines = [ln for ln in DATA.read_text().splitlines() if ln and not ln.startswith("#")]
    names = lines[0].split(",")
    rows = [[float(v) if v else np.nan for v in ln.split(",")] for ln in lines[1:]]
    return dict(zip(names, np.array(rows).T))


SEMISPAN = float(beam_data()["y_m"][-1])  #: m


def _section(d, k: int) -> Section:
    """Element k's section: [F; M] = K [gamma; kappa] with K11, K44, K14 coupled."""
    shear = 1e4 * max(d["K22_N_m2"][k], d["K33_N_m2"][k], d["K44_N_m2"][k])
    K = np.diag([d["K11_N"][k], shear, shear, d["K22_N_m2"][k], d["K33_N_m2"][k], d["K44_N_m2"][k]])
    K[0, 5] = K[5, 0] = d["K14_N_m"][k]
    light = Section.from_properties("light", GJ=1.0, EI2=1.0, EI3=1.0, mass_per_length=1e-6)
    return Section.from_matrices(f"e{k + 1}", stiffness=K, mass_matrix=light.mass_matrix)


def pazy_wing(alpha_rad: float = np.radians(5.0), speed: float = 30.0, induced: str = "lifting-line",
              inflow_states: int = 6, density: float = DENSITY) -> Aircraft:
    """The clamped Pazy wing at root angle of attack ``alpha_rad`` in a tunnel flow of ``speed``
    (m/s) and ``density`` (kg/m^3), with ``induced`` ("none": two-dimensional strips, or
    "lifting-line") and ``inflow_states`` Peters states per strip."""
    d = beam_data()
    n_nodes = len(d["y_m"])
    pts = np.stack([np.zeros(n_nodes), -d["y_m"], np.zeros(n_nodes)], axis=1)
    sections = tuple(_section(d, k) for k in range(n_nodes - 1))
    wing = Member("wing", Polyline(pts, (1,) * (n_nodes - 1), np.full(n_nodes, float(alpha_rad))), sections)
    turn = np.diag([-1.0, -1.0, 1.0])  # Nastran frame -> file frame (180 deg about z)
    masses = tuple(PointMass(NodeRef("wing", k + 1), d["mass_kg"][k],
                             turn @ np.array([d["cgx_m"][k], d["cgy_m"][k], d["cgz_m"][k]]),
                             np.diag([d["Ixx_kg_m2"][k], d["Iyy_kg_m2"][k], d["Izz_kg_m2"][k]]))
                   for k in range(1, n_nodes))
    airfoil = Airfoil("thin", Cl_alpha=2 * np.pi, Cl0=0.0, Cd0=0.0, Cm0=0.0, Cm_alpha=0.0)
    surface = LiftingSurface("wing", airfoil, CHORD, elastic_axis=REFERENCE_AXIS, aerodynamic_center=0.25)
    return Aircraft("Pazy wing", (wing,), Boundary("clamped", NodeRef("wing", 1)), point_masses=masses,
                    gravity=np.zeros(3),
                    aero=Aerodynamics(surfaces=(surface,), inflow_states=inflow_states, induced_flow=induced),
                    flight=Flight(airspeed=float(speed), density=float(density)))


def tip_deflection_percent(shape) -> float:
    """Vertical (z) displacement of the tip node, % of the semispan."""
    return 100.0 * float(shape.node_pos[-1, 2]) / SEMISPAN
