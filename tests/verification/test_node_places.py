"""Point masses, engines and the reference node placed by fraction: refinement keeps them.

References
----------
- The seed's flying wing [CHP08] (examples/flying_wing.toml) carries its payload, its engine
  and its reference node at midspan, given as ``fraction = 0.5``.  Refined from 22 to 44
  elements they stay at midspan and the aircraft trims to the same angle of attack and flap:
  the discretisation's convergence (second order in the element length: 22 elements are
  within 0.005 deg of 44), and a symmetric trim (lateral imbalance at round-off).  Given as
  ``node = 12`` the payload of the 44-element wing sits 1.5 m off the centre line: the trim
  is lopsided (a roll imbalance of kN m).
"""
from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np

import flexbeam as fb

FW = Path(__file__).resolve().parents[2] / "examples" / "flying_wing.toml"


def test_the_flying_wing_refined_to_44_elements_trims_like_22():
    doc = tomllib.loads(FW.read_text())
    assert doc["point_masses"][0]["fraction"] == doc["engines"][0]["fraction"] == doc["boundary"]["fraction"] == 0.5
    coarse = fb.load_aircraft(FW)
    doc["members"][0]["elements"] = 44
    fine = fb.parse_aircraft(doc, "44 elements")
    assert coarse.point_masses[0].at.node == 12 and fine.point_masses[0].at.node == 23
    assert fine.engines[0].at.node == 23 and fine.boundary.at.node == 23
    sys_fine = fb.System(fine)
    assert np.allclose(sys_fine.mesh.node_pos[sys_fine.mesh.node(fine.point_masses[0].at)], 0.0, atol=1e-12)
    a, b = fb.trim(coarse), fb.trim(fine)
    assert abs(np.degrees(a.angle_of_attack_rad - b.angle_of_attack_rad)) < 5e-3
    assert abs(np.degrees(a.controls_rad["flap"] - b.controls_rad["flap"])) < 5e-3
    assert np.abs(b.lateral_residual).max() < 1e-6
    # the node number does not move with the refinement: node 12 of 45 is 1.5 m off centre
    doc["point_masses"][0] = {k: v for k, v in doc["point_masses"][0].items() if k != "fraction"} | {"node": 12}
    lopsided = fb.trim(fb.parse_aircraft(doc, "node 12 of 45"))
    assert np.abs(lopsided.lateral_residual).max() > 1e3
