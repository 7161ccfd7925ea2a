"""[boundary] root_angle_rad: a clamped tunnel model pitched about its clamp.

References
----------
- The rotation itself is checked against the same file with every coordinate of the model
  rotated by hand (exact to round-off): key points about the clamped node, normals,
  point-mass offsets and inertia tensors, follower loads, engine directions, the surfaces'
  forward direction; gravity, dead loads and the wind stay.
- Strip theory (Theodorsen's steady limit [T35]): a stiff, untwisted wing at a small angle of
  attack alpha in a uniform flow q lifts q c L Cl_alpha alpha (no tip loss in strip theory),
  so the clamp takes that force downward; tolerance 1 % (sin alpha against alpha at 2 deg,
  and the stiff wing's small elastic twist).
"""
from __future__ import annotations

import copy
import tomllib
from pathlib import Path

import numpy as np
import pytest

import flexbeam as fb
from flexbeam.model.root_angle import pitch_matrix

HALE = Path(__file__).resolve().parents[2] / "examples" / "hale_wing.toml"
ANGLE = np.radians(3.0)


def _model() -> dict:
    """The HALE wing with the parts a root angle must turn: gravity, a tip store with an offset
    and a full inertia tensor, a follower and a dead load, an engine, an explicit surface
    forward direction."""
    doc = tomllib.loads(HALE.read_text())
    doc["aircraft"]["gravity_m_s2"] = [0.0, 0.0, -9.80665]
    doc["point_masses"] = [{"name": "store", "member": "wing", "node": 17, "mass_kg": 2.0,
                            "offset_m": [0.3, 0.0, -0.1],
                            "inertia_kg_m2": [[0.2, 0.01, 0.02], [0.01, 0.1, 0.0], [0.02, 0.0, 0.3]]}]
    doc["loads"] = [{"name": "follow", "member": "wing", "node": 13, "force_N": [0.5, 0.0, 3.0],
                     "moment_Nm": [0.0, 0.4, 0.0], "follower": True},
                    {"name": "dead", "member": "wing", "node": 9, "force_N": [0.0, 0.0, 2.0]}]
    doc["engines"] = [{"name": "prop", "member": "wing", "node": 9, "direction": [1.0, 0.0, 0.1]}]
    doc["surfaces"][0]["forward"] = [1.0, 0.0, 0.0]
    doc["flight"]["airspeed_m_s"] = 15.0
    return doc


def _by_hand(doc: dict, angle: float) -> dict:
    """Every coordinate of the model rotated by the nose-up pitch about y through the clamp
    (the root node is at the origin): written out, not through flexbeam.model.root_angle."""
    c, s = np.cos(angle), np.sin(angle)

    def turn(v):
        x, y, z = v
        return [c * x - s * z, y, s * x + c * z]

    out = copy.deepcopy(doc)
    m = out["members"][0]
    m["points_m"] = [turn(p) for p in m["points_m"]]
    m["normal"] = turn(m["normal"])
    pm = out["point_masses"][0]
    pm["offset_m"] = turn(pm["offset_m"])
    I = np.array(pm["inertia_kg_m2"])
    R = np.array([turn(e) for e in np.eye(3)]).T  # columns: the turned axes
    pm["inertia_kg_m2"] = (R @ I @ R.T).tolist()
    f = out["loads"][0]
    f["force_N"], f["moment_Nm"] = turn(f["force_N"]), turn(f["moment_Nm"])  # follower: turns
    out["engines"][0]["direction"] = turn(out["engines"][0]["direction"])
    out["surfaces"][0]["forward"] = turn(out["surfaces"][0]["forward"])
    return out


def test_pitch_matrix_is_nose_up():
    R = pitch_matrix(ANGLE)
    assert np.allclose(R @ [1, 0, 0], [np.cos(ANGLE), 0, np.sin(ANGLE)])  # leading edge up
    assert np.allclose(R @ R.T, np.eye(3)) and np.isclose(np.linalg.det(R), 1.0)


def test_root_angle_equals_rotating_every_coordinate_by_hand():
    """The model with root_angle_rad and the hand-rotated file: the same mesh, point-mass
    matrices, engine and load directions, and the same static aeroelastic equilibrium under
    gravity, loads and the tunnel flow (the intrinsic unknowns are in local frames: equal to
    1e-9)."""
    base = _model()
    pitched = copy.deepcopy(base)
    pitched["boundary"]["root_angle_rad"] = ANGLE
    a = fb.System(fb.parse_aircraft(pitched, "pitched"))
    b = fb.System(fb.parse_aircraft(_by_hand(base, ANGLE), "by hand"))
    ma, mb = a.mesh, b.mesh
    for name in ("node_pos", "node_frame", "node_mass", "C_start", "T"):
        assert np.allclose(getattr(ma, name), getattr(mb, name), rtol=0, atol=1e-12), name
    assert np.allclose(a._engine_dir, b._engine_dir, atol=1e-12)
    sa, sb = fb.solve_static(a), fb.solve_static(b)
    assert sa.converged and sb.converged
    scale = np.abs(sb.x).max()
    assert np.abs(sa.x - sb.x).max() <= 1e-9 * scale
    assert np.allclose(sa.members["wing"].positions, sb.members["wing"].positions, atol=1e-9)
    # and it is not the unpitched model: the angle of attack lifts the wing
    s0 = fb.solve_static(fb.System(fb.parse_aircraft(base, "level")))
    assert sa.members["wing"].positions[-1, 2] > s0.members["wing"].positions[-1, 2] + 0.1


def test_a_positive_root_angle_lifts_like_strip_theory():
    """A stiff wing (stiffness x 1e4, no gravity) at 2 deg in the 15 m/s tunnel flow: the root
    takes the strip-theory lift q c L Cl_alpha alpha, downward (1 %)."""
    doc = tomllib.loads(HALE.read_text())
    for k in ("GJ_Nm2", "EI2_Nm2", "EI3_Nm2"):
        doc["sections"]["wing"][k] *= 1e4
    doc["flight"]["airspeed_m_s"] = 15.0
    alpha = np.radians(2.0)
    doc["boundary"]["root_angle_rad"] = alpha
    res = fb.solve_static(fb.parse_aircraft(doc, "stiff"))
    q = 0.5 * 0.0889 * 15.0 ** 2
    lift = q * 1.0 * 16.0 * 2 * np.pi * alpha
    frame = res.system.mesh.node_frame[res.system.root]
    F = frame @ res.reaction[:3]
    assert abs(-F[2] / lift - 1) < 0.01, (F, lift)


def test_root_angle_is_for_clamped_models_only():
    doc = tomllib.loads((HALE.parent / "flying_wing.toml").read_text())
    doc["boundary"]["root_angle_rad"] = 0.1
    with pytest.raises(fb.ConfigError, match="clamped") as err:
        fb.parse_aircraft(doc, "free")
    assert err.value.key == "boundary.root_angle_rad"
