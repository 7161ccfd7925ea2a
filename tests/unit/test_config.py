"""Tests of flexbeam.model.config: reading and strictly validating aircraft TOML files."""
from __future__ import annotations

import tomllib

import numpy as np
import pytest

from flexbeam.errors import ConfigError
from flexbeam.model import config
from flexbeam.model.aircraft import Aircraft, Arc, Boundary, Member, NodalLoad, PointMass, Polyline, Section
from flexbeam.model.config import _distribute, load_aircraft, parse_aircraft

CANTILEVER = """\
[aircraft]
name = "cantilever"

[sections.beam]
GJ_Nm2 = 10000
EI2_Nm2 = 2.0e4
EI3_Nm2 = 4.0e6
mass_per_length_kg_m = 0.75
EA_N = 1.0e9
GA2_N = 2.0e9
GA3_N = 3.0e9

[[members]]
name = "beam"
section = "beam"
points_m = [[0, 0, 0], [0, 16, 0]]
elements = 16

[boundary]
type = "clamped"
member = "beam"
node = 1
"""


def _matrix(diag) -> str:
    rows = [[float(d) if i == j else 0.0 for j in range(6)] for i, d in enumerate(diag)]
    return "[" + ", ".join(str(r) for r in rows) + "]"


FLYING_WING = f"""\
[aircraft]
name = "flying wing"
description = "two wings and a pod"
gravity_m_s2 = [0, 0, -9.80665]

[sections.wing]
GJ_Nm2 = 1.0e4
EI2_Nm2 = 2.0e4
EI3_Nm2 = 4.0e6
mass_per_length_kg_m = 0.75
i22_kg_m = 0.0375
i33_kg_m = 0.0625
cm_offset_m = [0.1, 0.0]

[sections."wing tip"]
stiffness_matrix = {_matrix([1e9, 1e9, 1e9, 1e4, 2e4, 4e6])}
mass_matrix = {_matrix([0.5, 0.5, 0.5, 0.1, 0.05, 0.05])}

[[members]]
name = "right"
section = ["wing", "wing tip"]
points_m = [[0, 0, 0], [0, 8, 0], [0, 16, 0]]
elements = [5, 3]
twist_rad = [0.0, 0.01, 0.02]

[[members]]
name = "left"
section = "wing"
normal = [0, 0, 1]
points_m = [[0, 0, 0], [0, -16, 0]]
elements = 8

[[members]]
name = "pod"
section = "wing"
start_m = [0, 0, 0]
tangent = [1, 0, 0]
length_m = 2.0
curvature_1_m = [0, 0, 0.1]
elements = 4

[[joints]]
name = "root"
nodes = [["right", 1], {{member = "left", node = 1}}, ["pod", 1]]

[[point_masses]]
name = "payload"
member = "right"
node = 1
mass_kg = 10
offset_m = [0.1, 0, 0]
inertia_kg_m2 = [1, 2, 3]

[[point_masses]]
member = "left"
node = 9
mass_kg = 1.5
inertia_kg_m2 = [[1, 0, 0], [0, 2, 0.5], [0, 0.5, 3]]

[[loads]]
name = "tip force"
member = "right"
node = 9
force_N = [0, 0, 5]
follower = true

[[loads]]
member = "left"
node = 9
moment_Nm = [1, 0, 0]

[boundary]
type = "free"
member = "right"
node = 1
"""


def _write(tmp_path, text: str):
    path = tmp_path / "aircraft.toml"
    path.write_text(text, encoding="utf-8")
    return path


def _variant(base: str, old: str, new: str) -> str:
    assert old in base, old
    return base.replace(old, new, 1)


def _error(tmp_path, text: str, key: str | None, hinted: bool = True) -> ConfigError:
    """Load ``text``; assert a ConfigError from the file at ``key``; return it.

    ``hinted``: the error must carry a hint (all errors raised by the reader do; those of
    Aircraft.validate not always).
    """
    path = _write(tmp_path, text)
    with pytest.raises(ConfigError) as info:
        load_aircraft(path)
    err = info.value
    assert err.source == str(path)
    assert err.key == key, str(err)
    assert err.hint or not hinted, str(err)
    return err


# --------------------------------------------------------------------------- valid files

def test_minimal_cantilever(tmp_path):
    path = _write(tmp_path, CANTILEVER)
    ac = load_aircraft(path)
    assert isinstance(ac, Aircraft)
    assert ac.name == "cantilever" and ac.description == "" and ac.source == str(path)
    assert ac.gravity.dtype == float and np.array_equal(ac.gravity, np.zeros(3))
    assert not ac.has_gravity
    assert ac.joints == () and ac.point_masses == () and ac.loads == ()
    (m,) = ac.members
    assert isinstance(m, Member) and m.name == "beam" and m.n_nodes == 17
    assert isinstance(m.geometry, Polyline)
    assert m.geometry.points.dtype == float
    np.testing.assert_array_equal(m.geometry.points, [[0, 0, 0], [0, 16, 0]])
    assert m.geometry.elements == (16,)
    np.testing.assert_array_equal(m.geometry.twist, [0.0, 0.0])
    np.testing.assert_array_equal(m.normal, [0, 0, 1])
    (sec,) = m.sections
    assert isinstance(sec, Section) and sec.name == "beam"
    np.testing.assert_allclose(np.diag(sec.compliance), 1 / np.array([1e9, 2e9, 3e9, 1e4, 2e4, 4e6]))
    assert sec.mass_per_length == 0.75
    assert isinstance(ac.boundary, Boundary) and ac.boundary.kind == "clamped"
    assert ac.boundary.at.member == "beam" and ac.boundary.at.node == 1


def test_path_as_string_and_parse_aircraft_dict(tmp_path):
    path = _write(tmp_path, CANTILEVER)
    assert load_aircraft(str(path)).source == str(path)
    ac = parse_aircraft(tomllib.loads(CANTILEVER))
    assert ac.source == "<python>"
    with pytest.raises(ConfigError) as info:
        parse_aircraft({"aircraft": {"name": "x"}})
    assert info.value.source == "<python>" and info.value.key == "sections"


def test_element_distribution_and_twist_broadcast(tmp_path):
    text = _variant(CANTILEVER, "points_m = [[0, 0, 0], [0, 16, 0]]\nelements = 16",
                    "points_m = [[0, 0, 0], [0, 1, 0], [0, 3, 0]]\nelements = 10\ntwist_rad = 0.1")
    m = load_aircraft(_write(tmp_path, text)).members[0]
    assert m.geometry.elements == (3, 7) and m.n_nodes == 11
    np.testing.assert_array_equal(m.geometry.twist, [0.1, 0.1, 0.1])
    assert m.sections == (m.sections[0],) * 2


def test_distribute():
    assert _distribute(10, np.array([1.0, 2.0])) == (3, 7)
    assert _distribute(16, np.array([16.0])) == (16,)
    assert _distribute(4, np.array([0.01, 1.0, 1.0])) == (1, 2, 1)  # minimum of one
    assert _distribute(3, np.array([0.01, 0.01, 10.0])) == (1, 1, 1)
    for total in range(3, 30):
        counts = _distribute(total, np.array([0.3, 2.0, 5.0]))
        assert sum(counts) == total and min(counts) >= 1


def test_arc_member(tmp_path):
    text = _variant(CANTILEVER, "points_m = [[0, 0, 0], [0, 16, 0]]\nelements = 16",
                    "start_m = [1, 2, 3]\ntangent = [1, 0, 0]\nlength_m = 10\n"
                    "curvature_1_m = [0, 0, 0.1]\nelements = 20\ntwist_rad = 0.05")
    m = load_aircraft(_write(tmp_path, text)).members[0]
    g = m.geometry
    assert isinstance(g, Arc)
    np.testing.assert_array_equal(g.start, [1, 2, 3])
    np.testing.assert_array_equal(g.tangent, [1, 0, 0])
    np.testing.assert_array_equal(g.curvature, [0, 0, 0.1])
    assert g.length == 10.0 and isinstance(g.length, float)
    assert g.elements == 20 and g.twist == 0.05 and m.n_nodes == 21


def test_multi_member_file(tmp_path):
    ac = load_aircraft(_write(tmp_path, FLYING_WING))
    assert ac.description == "two wings and a pod"
    np.testing.assert_array_equal(ac.gravity, [0, 0, -9.80665])
    right, left, pod = ac.members
    assert [s.name for s in right.sections] == ["wing", "wing tip"]
    assert right.geometry.elements == (5, 3) and right.n_nodes == 9
    np.testing.assert_array_equal(right.geometry.twist, [0.0, 0.01, 0.02])
    assert isinstance(pod.geometry, Arc)
    tip = right.sections[1]
    np.testing.assert_allclose(np.diag(tip.compliance), 1 / np.array([1e9, 1e9, 1e9, 1e4, 2e4, 4e6]))
    wing = left.sections[0]
    assert wing is right.sections[0]
    np.testing.assert_allclose(wing.mass_matrix[3:, 3:].diagonal(), [0.1 + 0.75 * 0.01, 0.0375, 0.0625 + 0.75 * 0.01])  # parallel axes

    (joint,) = ac.joints
    assert joint.name == "root"
    assert [str(r) for r in joint.nodes] == ["right:1", "left:1", "pod:1"]

    pm, pm2 = ac.point_masses
    assert isinstance(pm, PointMass) and pm.name == "payload" and str(pm.at) == "right:1"
    assert pm.mass == 10.0 and isinstance(pm.mass, float)
    np.testing.assert_array_equal(pm.offset, [0.1, 0, 0])
    np.testing.assert_array_equal(pm.inertia, np.diag([1.0, 2.0, 3.0]))
    assert pm2.name == "" and pm2.inertia.shape == (3, 3) and pm2.inertia[1, 2] == 0.5
    np.testing.assert_array_equal(pm2.offset, np.zeros(3))

    load, load2 = ac.loads
    assert isinstance(load, NodalLoad) and load.follower is True and load.name == "tip force"
    np.testing.assert_array_equal(load.force, [0, 0, 5])
    np.testing.assert_array_equal(load.moment, np.zeros(3))
    assert load2.follower is False
    np.testing.assert_array_equal(load2.moment, [1, 0, 0])
    assert ac.boundary.kind == "free" and str(ac.boundary.at) == "right:1"


def test_default_joint_name(tmp_path):
    text = _variant(FLYING_WING, 'name = "root"\n', "")
    assert load_aircraft(_write(tmp_path, text)).joints[0].name == "joint1"


# --------------------------------------------------------------------------- file errors

def test_file_not_found(tmp_path):
    path = tmp_path / "missing.toml"
    with pytest.raises(ConfigError) as info:
        load_aircraft(path)
    assert info.value.source == str(path) and info.value.key is None
    assert "not found" in info.value.message and info.value.hint


def test_invalid_toml(tmp_path):
    err = _error(tmp_path, CANTILEVER.replace('name = "cantilever"', "name = cantilever"), None)
    assert "invalid TOML" in err.message and "line 2" in err.message and "column" in err.message


# --------------------------------------------------------------------------- schema errors

@pytest.mark.parametrize("old, new, key, suggestion", [
    ("[boundary]", "[boundary]\nnod = 1", "boundary.nod", "node"),
    ("[aircraft]", "[aircrafts]\nname = 'x'\n[aircraft]", "aircrafts", "aircraft"),
    ("GJ_Nm2 = 10000", "GJ_Nm = 10000", "sections.beam.GJ_Nm", "GJ_Nm2"),
    ("elements = 16", "elements = 16\nelemnts = 3", "members[0].elemnts", "elements"),
    ('name = "cantilever"', 'name = "cantilever"\nzzz = 1', "aircraft.zzz", None),
])
def test_unknown_keys(tmp_path, old, new, key, suggestion):
    err = _error(tmp_path, _variant(CANTILEVER, old, new), key)
    assert "unknown key" in err.message and "allowed keys are" in err.message
    if suggestion:
        assert repr(suggestion) in err.hint
    else:
        assert "did you mean" not in err.hint


def test_unknown_key_in_joint_node_table(tmp_path):
    text = _variant(FLYING_WING, '{member = "left", node = 1}', '{member = "left", nod = 1}')
    err = _error(tmp_path, text, "joints[0].nodes[1].nod")
    assert "'node'" in err.hint


@pytest.mark.parametrize("old, new, key", [
    ('name = "cantilever"\n', "", "aircraft.name"),
    ('[aircraft]\nname = "cantilever"\n', "", "aircraft"),
    ('type = "clamped"\n', "", "boundary.type"),
    ("member = \"beam\"\nnode = 1\n", "member = \"beam\"\n", "boundary.node"),
    ("elements = 16\n", "", "members[0].elements"),
    ('section = "beam"\n', "", "members[0].section"),
    ("EI3_Nm2 = 4.0e6\n", "", "sections.beam.EI3_Nm2"),
])
def test_missing_required_keys(tmp_path, old, new, key):
    err = _error(tmp_path, _variant(CANTILEVER, old, new), key)
    assert "missing required key" in err.message
    assert repr(key.rsplit(".", 1)[-1]) in err.message


def test_missing_tables(tmp_path):
    assert "missing" in _error(tmp_path, CANTILEVER.split("[boundary]")[0], "boundary").message
    no_members = CANTILEVER.split("[[members]]")[0] + CANTILEVER.split("elements = 16\n")[1]
    _error(tmp_path, no_members, "members")
    err = _error(tmp_path, _variant(CANTILEVER, "[sections.beam]", "[sections]\n[beam]"), "beam")
    assert "unknown key" in err.message
    data = tomllib.loads(CANTILEVER)
    data["sections"] = {}
    with pytest.raises(ConfigError) as info:
        parse_aircraft(data, "given.toml")
    assert info.value.key == "sections" and info.value.source == "given.toml"
    assert "no sections" in info.value.message


def test_members_must_be_array_of_tables(tmp_path):
    no_members = CANTILEVER.split("[[members]]")[0] + CANTILEVER.split("elements = 16\n")[1]
    text = "members = 3\n" + no_members
    err = _error(tmp_path, text, "members")
    assert "array of tables" in err.message and "3" in err.message


def test_missing_point_mass_and_arc_keys(tmp_path):
    _error(tmp_path, _variant(FLYING_WING, "mass_kg = 10\n", ""), "point_masses[0].mass_kg")
    _error(tmp_path, _variant(FLYING_WING, "tangent = [1, 0, 0]\n", ""), "members[2].tangent")


@pytest.mark.parametrize("old, new, key, shown", [
    ("mass_per_length_kg_m = 0.75", "mass_per_length_kg_m = true", "sections.beam.mass_per_length_kg_m", "True"),
    ("EI2_Nm2 = 2.0e4", 'EI2_Nm2 = "2.0e4"', "sections.beam.EI2_Nm2", "'2.0e4'"),
    ("EI2_Nm2 = 2.0e4", "EI2_Nm2 = inf", "sections.beam.EI2_Nm2", "inf"),
    ('name = "cantilever"', "name = 5", "aircraft.name", "5"),
    ('section = "beam"', "section = 1", "members[0].section", "1"),
    ('section = "beam"', 'section = ["beam", 2]', "members[0].section[1]", "2"),
    ("node = 1", "node = 1.0", "boundary.node", "1.0"),
    ("node = 1", "node = true", "boundary.node", "True"),
    ("elements = 16", "elements = 16.0", "members[0].elements", "16.0"),
    ("elements = 16", "elements = [16.0]", "members[0].elements[0]", "16.0"),
    ("elements = 16", "elements = [8, 8]", "members[0].elements", "2 counts"),
    ("elements = 16", "elements = 0", "members[0].elements", "0"),
    ("elements = 16", "elements = 16\ntwist_rad = [0, 0, 0]", "members[0].twist_rad", "[0, 0, 0]"),
    ("elements = 16", "elements = 16\ntwist_rad = 'x'", "members[0].twist_rad", "'x'"),
    ("points_m = [[0, 0, 0], [0, 16, 0]]", "points_m = [[0, 0], [0, 16]]", "members[0].points_m", "[0, 16]"),
    ("points_m = [[0, 0, 0], [0, 16, 0]]", "points_m = [[0, 0, 0]]", "members[0].points_m", "got 1"),
    ("points_m = [[0, 0, 0], [0, 16, 0]]", "points_m = [[0, 0, 0], [0, 16, true]]", "members[0].points_m",
     "True"),
    ("elements = 16", "elements = 16\nnormal = [0, 1]", "members[0].normal", "[0, 1]"),
    ('name = "cantilever"', 'name = "c"\ngravity_m_s2 = [0, -9.8]', "aircraft.gravity_m_s2", "[0, -9.8]"),
    ('name = "cantilever"', 'name = "c"\ndescription = 1', "aircraft.description", "1"),
    ("GA3_N = 3.0e9", "GA3_N = 3.0e9\ncm_offset_m = [0, 0, 0]", "sections.beam.cm_offset_m", "[0, 0, 0]"),
    ("[sections.beam]", "[sections]\nbeam = 3\n[sections.other]", "sections.beam", "3"),
])
def test_wrong_types_and_shapes(tmp_path, old, new, key, shown):
    err = _error(tmp_path, _variant(CANTILEVER, old, new), key)
    assert shown in err.message


@pytest.mark.parametrize("old, new, key, shown", [
    ("mass_kg = 10", "mass_kg = false", "point_masses[0].mass_kg", "False"),
    ("inertia_kg_m2 = [1, 2, 3]", "inertia_kg_m2 = [1, 2]", "point_masses[0].inertia_kg_m2", "[1, 2]"),
    ("offset_m = [0.1, 0, 0]", "offset_m = 0.1", "point_masses[0].offset_m", "0.1"),
    ("follower = true", 'follower = "yes"', "loads[0].follower", "'yes'"),
    ("force_N = [0, 0, 5]", "force_N = [0, 0, 5, 0]", "loads[0].force_N", "[0, 0, 5, 0]"),
    ('["pod", 1]', '["pod", 1.0]', "joints[0].nodes[2][1]", "1.0"),
    ('["pod", 1]', '["pod"]', "joints[0].nodes[2]", "['pod']"),
    ('["pod", 1]', '[1, 1]', "joints[0].nodes[2][0]", "1"),
    ('nodes = [["right", 1]', 'nodes = "right"\nx = [["right", 1]', "joints[0].nodes", "'right'"),
    ("stiffness_matrix = [", "stiffness_matrix = [[1.0], ", 'sections."wing tip".stiffness_matrix',
     "[1.0]"),
])
def test_wrong_types_multi_member(tmp_path, old, new, key, shown):
    if key == "joints[0].nodes":
        text = FLYING_WING.replace(
            'nodes = [["right", 1], {member = "left", node = 1}, ["pod", 1]]', 'nodes = "right"')
    else:
        text = _variant(FLYING_WING, old, new)
    err = _error(tmp_path, text, key)
    assert shown in err.message


def test_unknown_section(tmp_path):
    err = _error(tmp_path, _variant(CANTILEVER, 'section = "beam"', 'section = "bean"'),
                 "members[0].section")
    assert "'bean'" in err.message and "known sections are 'beam'" in err.message
    assert "did you mean 'beam'" in err.hint
    err = _error(tmp_path, _variant(FLYING_WING, '["wing", "wing tip"]', '["wing", "tip"]'),
                 "members[0].section[1]")
    assert "'tip'" in err.message and "'wing', 'wing tip'" in err.message


def test_section_count_per_segment(tmp_path):
    err = _error(tmp_path, _variant(FLYING_WING, '["wing", "wing tip"]', '["wing"]'),
                 "members[0].section", hinted=False)
    assert "per segment" in err.message


@pytest.mark.parametrize("old, new, key", [
    ("GJ_Nm2 = 10000", "GJ_Nm2 = -1", "sections.beam.GJ_Nm2"),
    ("EI3_Nm2 = 4.0e6", "EI3_Nm2 = 0", "sections.beam.EI3_Nm2"),
    ("EA_N = 1.0e9", "EA_N = 0.0", "sections.beam.EA_N"),
    ("GA2_N = 2.0e9", "GA2_N = -2.0e9", "sections.beam.GA2_N"),
    ("mass_per_length_kg_m = 0.75", "mass_per_length_kg_m = -0.5", "sections.beam.mass_per_length_kg_m"),
    ("GA3_N = 3.0e9", "GA3_N = 3.0e9\ni22_kg_m = -1", "sections.beam.i22_kg_m"),
])
def test_non_positive_section_properties(tmp_path, old, new, key):
    err = _error(tmp_path, _variant(CANTILEVER, old, new), key)
    assert repr(float(new.split("= ")[-1])) in err.message


def test_section_matrix_errors(tmp_path):
    tip = 'sections."wing tip"'
    err = _error(tmp_path, _variant(FLYING_WING, "stiffness_matrix =", "GJ_Nm2 = 1.0\nstiffness_matrix ="),
                 tip)
    assert "mixes" in err.message and "GJ_Nm2" in err.message
    both = _variant(FLYING_WING, "stiffness_matrix =",
                    f"compliance_matrix = {_matrix([1] * 6)}\nstiffness_matrix =")
    assert "exactly one" in _error(tmp_path, both, tip).message
    neither = FLYING_WING.replace(
        "stiffness_matrix = " + _matrix([1e9, 1e9, 1e9, 1e4, 2e4, 4e6]) + "\n", "")
    _error(tmp_path, neither, tip)
    no_mass = FLYING_WING.replace(
        "mass_matrix = " + _matrix([0.5, 0.5, 0.5, 0.1, 0.05, 0.05]) + "\n", "")
    _error(tmp_path, no_mass, tip + ".mass_matrix")
    negative = _variant(FLYING_WING, "stiffness_matrix = [[1000000000.0", "stiffness_matrix = [[-1.0")
    assert "positive definite" in _error(tmp_path, negative, tip + ".stiffness_matrix").message


def test_member_geometry_forms(tmp_path):
    mixed = _variant(CANTILEVER, "elements = 16", "elements = 16\nlength_m = 3")
    err = _error(tmp_path, mixed, "members[0]")
    assert "'beam'" in err.message and "length_m" in err.message
    neither = _variant(CANTILEVER, "points_m = [[0, 0, 0], [0, 16, 0]]\n", "")
    err = _error(tmp_path, neither, "members[0]")
    assert "'beam'" in err.message and "no geometry" in err.message
    arc_list = _variant(FLYING_WING, "curvature_1_m = [0, 0, 0.1]\nelements = 4",
                        "curvature_1_m = [0, 0, 0.1]\nelements = [4]")
    _error(tmp_path, arc_list, "members[2].elements")
    arc_twist = _variant(FLYING_WING, "elements = 4", "elements = 4\ntwist_rad = [0.1]")
    _error(tmp_path, arc_twist, "members[2].twist_rad")


def test_boundary_and_load_errors(tmp_path):
    err = _error(tmp_path, _variant(CANTILEVER, 'type = "clamped"', 'type = "clamp"'), "boundary.type")
    assert "'clamp'" in err.message and "'clamped'" in err.hint
    no_force = _variant(FLYING_WING, "moment_Nm = [1, 0, 0]\n", "")
    assert "force_N" in _error(tmp_path, no_force, "loads[1]").message


# --------------------------------------------------------------------------- model errors

def test_validate_errors_come_from_the_file(tmp_path):
    err = _error(tmp_path, _variant(CANTILEVER, "node = 1", "node = 99"), "boundary.node", False)
    assert "99" in err.message
    err = _error(tmp_path, _variant(FLYING_WING, "mass_kg = 10", "mass_kg = -10"),
                 "point_masses[0].mass_kg", False)
    assert "-10" in err.message
    # Aircraft.validate blames the first of the two members with the name
    _error(tmp_path, _variant(FLYING_WING, 'name = "left"', 'name = "right"'), "members[0].name", False)
    err = _error(tmp_path, _variant(FLYING_WING, '["right", 1]', '["rite", 1]'),
                 "joints[0].nodes[0].member", False)
    assert "'rite'" in err.message
    _error(tmp_path, _variant(FLYING_WING, "inertia_kg_m2 = [1, 2, 3]", "inertia_kg_m2 = [1, -2, 3]"),
           "point_masses[0].inertia_kg_m2", False)


def test_member_touching_no_joint(tmp_path):
    text = _variant(FLYING_WING, ', ["pod", 1]]', "]")
    err = _error(tmp_path, text, "members[2]")
    assert "'pod'" in err.message and "touches no joint" in err.message


def test_errors_without_source_get_the_file(tmp_path, monkeypatch):
    def validate(self):
        raise ConfigError("something is wrong", key="members")

    monkeypatch.setattr(config.Aircraft, "validate", validate)
    _error(tmp_path, CANTILEVER, "members", hinted=False)


def test_nodes_placed_by_fraction_or_position(tmp_path):
    """A point mass, a load and the boundary node may name their node by its fraction of the
    member's length or by its undeformed position: the same NodeRef as the node number, and
    the same place when the member is refined (16 -> 32 elements: node 9 -> node 17)."""
    text = _variant(CANTILEVER, "node = 1\n", "position_m = [0, 0, 0]\n")
    text += ('[[point_masses]]\nmember = "beam"\nfraction = 0.5\nmass_kg = 2.0\n'
             '[[loads]]\nmember = "beam"\nposition_m = [0, 16, 0]\nforce_N = [0, 0, 1]\n')
    ac = load_aircraft(_write(tmp_path, text))
    assert (ac.boundary.at.node, ac.point_masses[0].at.node, ac.loads[0].at.node) == (1, 9, 17)
    fine = load_aircraft(_write(tmp_path, _variant(text, "elements = 16", "elements = 32")))
    assert (fine.boundary.at.node, fine.point_masses[0].at.node, fine.loads[0].at.node) == (1, 17, 33)


@pytest.mark.parametrize("place, key, words", [
    ("fraction = 0.3", "point_masses[0].fraction", ("fraction 0.3 of member 'beam'", "node 5", "node 6")),
    ("position_m = [0.0, 8.2, 0.0]", "point_masses[0].position_m", ("not a node", "node 9")),
    ("fraction = 1.5", "point_masses[0].fraction", ("between 0 and 1",)),
    ("node = 9\nfraction = 0.5", "point_masses[0]", ("exactly one of node, fraction and position_m, got node, fraction",)),
    ("", "point_masses[0].node", ("missing required key 'node' (or 'fraction' or 'position_m')",)),
])
def test_node_place_errors(tmp_path, place, key, words):
    text = CANTILEVER + f'[[point_masses]]\nmember = "beam"\n{place}\nmass_kg = 2.0\n'
    err = _error(tmp_path, text, key)
    for w in words:
        assert w in err.message
