"""Parameter sweeps: the modifiers of every parameter kind, execution on several executors,
outputs, and errors of bad sweep files."""
from __future__ import annotations

import csv
import json
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import flexbeam
from flexbeam import ConfigError, NodeRef, PointMass
from flexbeam.sweep import (PARAMETERS, SweepSpec, apply_moments, load_sweep, main, payload_weights, run_sweep,
                            scale_fuselage_length, scale_stiffness, scale_tail_area, set_airspeed, set_fuselage_mass,
                            spread_payload)

ROOT = Path(__file__).resolve().parents[1]
EX = ROOT / "examples"


@pytest.fixture(scope="module")
def wing():
    return flexbeam.load_aircraft(EX / "flying_wing.toml")


@pytest.fixture(scope="module")
def conventional():
    return flexbeam.load_aircraft(EX / "conventional.toml")


def total_mass(ac) -> float:
    s = flexbeam.System(ac)
    m = s.mesh
    return float(np.sum(m.mass[:, 0, 0] * m.dl) + np.sum(m.node_mass[:, 0, 0]))


def masses_by_node(ac, member="wing") -> dict:
    out: dict = {}
    for p in ac.point_masses:
        if p.at.member == member:
            out[p.at.node] = out.get(p.at.node, 0.0) + p.mass
    return out


# --------------------------------------------------------------------------- modifiers

def test_payload_weights_eq29():
    w = payload_weights(23, 12, 0.0)
    assert w.tolist() == [0.0] * 11 + [1.0] + [0.0] * 11
    assert np.array_equal(payload_weights(23, 12, 1.0), np.ones(23))
    for h in range(12):  # integer half-widths: the seed's M / (2h + 1) on nodes 12-h .. 12+h
        w = payload_weights(23, 12, h / 11)
        share = w / w.sum()
        expected = np.where(np.abs(np.arange(1, 24) - 12) <= h, 1.0 / (2 * h + 1), 0.0)
        assert np.allclose(share, expected, atol=1e-14)
    w = payload_weights(23, 12, 2.5 / 11)  # h = 2.5: five full nodes and two halves
    assert np.allclose(w[8:15], [0.5, 1, 1, 1, 1, 1, 0.5]) and w.sum() == pytest.approx(6.0)
    w = payload_weights(10, 3, 1.0)  # off-centre: shorter side (2 nodes) sets the width
    assert np.array_equal(np.flatnonzero(w), [0, 1, 2, 3, 4])


def test_payload_spread_conserves_mass_symmetrically(wing):
    extra = PointMass(at=NodeRef("wing", 3), mass=2.0, offset=np.zeros(3), inertia=np.zeros((3, 3)),
                      name="battery")
    ac = replace(wing, point_masses=wing.point_masses + (extra,))
    m0 = total_mass(ac)
    for v in (0.0, 0.1, 0.25, 3 / 11, 0.5, 0.77, 1.0):
        var = spread_payload(ac, v).validate()
        assert total_mass(var) == pytest.approx(m0, rel=1e-13)
        assert any(p.name == "battery" and p.mass == 2.0 for p in var.point_masses)
        pay = {p.at.node: p.mass for p in var.point_masses if p.name.startswith("payload")}
        assert sum(pay.values()) == pytest.approx(17.75, rel=1e-14)
        for n, m in pay.items():
            assert pay.get(24 - n) == pytest.approx(m, rel=1e-14)  # symmetric about node 12
    assert masses_by_node(spread_payload(wing, 0.0)) == {12: 17.75}
    even = masses_by_node(spread_payload(wing, 1.0))
    assert sorted(even) == list(range(1, 24)) and np.allclose(list(even.values()), 17.75 / 23)
    three = masses_by_node(spread_payload(wing, 1 / 11))  # h = 1
    assert sorted(three) == [11, 12, 13] and np.allclose(list(three.values()), 17.75 / 3)
    # a second application finds the new "payload<node>" masses again
    again = spread_payload(spread_payload(wing, 0.4), 0.0)
    assert masses_by_node(again) == {12: pytest.approx(17.75)}


def test_payload_spread_options_and_errors(wing):
    var = spread_payload(wing, 0.25, {"names": ["payload"], "member": "wing", "centre": 5})  # h = 1
    assert masses_by_node(var) == {4: pytest.approx(17.75 / 3), 5: pytest.approx(17.75 / 3),
                                   6: pytest.approx(17.75 / 3)}
    with pytest.raises(ConfigError) as e:
        spread_payload(wing, 0.5, {"names": ["cargo"]})
    assert e.value.key == "sweep.options.names"
    with pytest.raises(ConfigError) as e:
        spread_payload(wing, 1.5)
    assert e.value.key == "sweep.values"


def test_applied_moments_opposite_follower(wing):
    var = apply_moments(wing, 1280.0, {"axis": [2.0, 0.0, 0.0]})
    new = var.loads[len(wing.loads):]
    assert [(ld.at.member, ld.at.node) for ld in new] == [("wing", 7), ("wing", 17)]
    assert all(ld.follower for ld in new)
    assert np.allclose(new[0].moment, [1280.0, 0, 0]) and np.allclose(new[1].moment, [-1280.0, 0, 0])
    assert np.allclose(new[0].force, 0.0) and np.allclose(new[1].force, 0.0)
    assert len(apply_moments(wing, 0.0).loads) == len(wing.loads) + 2  # same layout at zero
    with pytest.raises(ConfigError) as e:
        apply_moments(wing, 1.0, {"nodes": [7, 40]})
    assert e.value.key == "sweep.options.nodes"


def test_applied_moment_sign_deepens_the_u(wing):
    """Positive moments (about +x at node 7, -x at node 17) bend the outer wings up."""
    spec = SweepSpec("m", "applied_moment", (-640.0, 0.0, 640.0), wing, n_modes=2).check()
    tips = [p.tip_deflection_m for p in run_sweep(spec, progress=False).points]
    assert tips[0] < tips[1] < tips[2]


def test_stiffness_scale(conventional):
    var = scale_stiffness(conventional, 2.0, {"members": ["wing", "horizontal_tail"]})
    for m0, m1 in zip(conventional.members, var.members):
        for s0, s1 in zip(m0.sections, m1.sections):
            factor = 1.0 if m0.name == "fuselage" else 0.5
            assert np.allclose(s1.compliance, factor * np.asarray(s0.compliance), rtol=1e-15)
            assert np.array_equal(s1.mass_matrix, s0.mass_matrix)
    every = scale_stiffness(conventional, 4.0)
    assert all(np.allclose(s1.compliance, np.asarray(s0.compliance) / 4.0)
               for m0, m1 in zip(conventional.members, every.members) for s0, s1 in zip(m0.sections, m1.sections))
    with pytest.raises(ConfigError):
        scale_stiffness(conventional, -1.0)


def test_tail_area_scales_chord(conventional):
    var = scale_tail_area(conventional, 1.5)
    chords = {s.member: s.chord for s in var.aero.surfaces}
    assert chords == {"wing": 1.0, "horizontal_tail": pytest.approx(1.5)}
    with pytest.raises(ConfigError) as e:
        scale_tail_area(conventional, 1.5, {"member": "fuselage"})
    assert e.value.key == "sweep.options.member"


SEED_FUSELAGE = [[4, 4, 4, 4, 4], [1, 1, 16, 1, 1], [8.5, 1, 1, 1, 8.5]]


def test_fuselage_mass_per_element(conventional):
    s0 = flexbeam.System(conventional)
    fus0 = s0.mesh.member_elements["fuselage"]
    for i, dist in enumerate(SEED_FUSELAGE):
        var = set_fuselage_mass(conventional, float(i), {"distributions": SEED_FUSELAGE})
        s = flexbeam.System(var)
        fus = s.mesh.member_elements["fuselage"]
        assert np.allclose(s.mesh.mass[fus, 0, 0] * s.mesh.dl[fus], dist)
        # whole mass matrix scaled: inertia per length in proportion
        assert np.allclose(s.mesh.mass[fus, 3, 3] / s.mesh.mass[fus, 0, 0], 1.0 / 4.0)
        assert np.allclose(s.mesh.node_pos, s0.mesh.node_pos)  # same geometry and numbering
        assert np.allclose(s.mesh.dl[fus], s0.mesh.dl[fus0])
    with pytest.raises(ConfigError) as e:
        set_fuselage_mass(conventional, 3.0, {"distributions": SEED_FUSELAGE})
    assert e.value.key == "sweep.values"
    with pytest.raises(ConfigError) as e:
        set_fuselage_mass(conventional, 0.0, {"distributions": [[1, 2, 3]]})
    assert e.value.key == "sweep.options.distributions"


def test_fuselage_length_keeps_mass_and_moves_the_tail(conventional):
    m0 = total_mass(conventional)
    s0 = flexbeam.System(conventional)
    for dl in (0.4, 1.0, 1.5):
        var = scale_fuselage_length(conventional, dl)
        s = flexbeam.System(var)  # builds only if the tail joint still coincides
        fus = s.mesh.member_elements["fuselage"]
        assert np.allclose(s.mesh.dl[fus], dl)
        assert float(np.sum(s.mesh.mass[fus, 0, 0] * s.mesh.dl[fus])) == pytest.approx(20.0, rel=1e-12)
        assert total_mass(var) == pytest.approx(m0, rel=1e-12)
        fn = s.mesh.member_nodes["fuselage"]
        assert np.allclose(s.mesh.node_pos[fn][:, 0], [3 * dl, 2 * dl, dl, 0.0, -dl, -2 * dl])
        assert np.allclose(s.mesh.node_pos[s.mesh.member_nodes["wing"]],
                           s0.mesh.node_pos[s0.mesh.member_nodes["wing"]])
        tail = s.mesh.node_pos[s.mesh.member_nodes["horizontal_tail"]]
        assert np.allclose(tail[:, 0], -2 * dl) and np.allclose(tail[:, 1], [2, 1, 0, -1, -2])


def test_airspeed_and_registry(wing):
    assert set_airspeed(wing, 25.0).flight.airspeed == 25.0
    assert set(PARAMETERS) == {"airspeed", "payload_spread", "applied_moment", "stiffness_scale", "tail_area",
                               "fuselage_mass", "fuselage_length"}
    assert PARAMETERS["airspeed"].same_system and not PARAMETERS["payload_spread"].same_system


# --------------------------------------------------------------------------- execution

@pytest.fixture(scope="module")
def payload_runs(wing):
    spec = SweepSpec("payload", "payload_spread", (0.0, 1 / 3, 2 / 3, 1.0), wing, n_modes=4).check()
    serial = run_sweep(spec, progress=False)
    procs = run_sweep(spec, jobs=2, progress=False)
    with ThreadPoolExecutor(max_workers=2) as ex:
        threads = run_sweep(spec, executor=ex, jobs=2, progress=False)
    return spec, serial, procs, threads


def test_sweep_identical_on_every_executor(payload_runs):
    spec, serial, procs, threads = payload_runs
    assert serial.jobs == 1 and procs.jobs == 2 and threads.jobs == 2
    for res in (serial, procs, threads):
        assert [p.value for p in res.points] == list(spec.values)
        assert all(p.converged for p in res.points), [p.message for p in res.points]
        assert all(len(p.eigenvalues) == 4 for p in res.points)
    for a, b, c in zip(serial.points, procs.points, threads.points):
        assert np.allclose(a.eigenvalues, b.eigenvalues, rtol=0, atol=1e-8)
        assert np.allclose(a.eigenvalues, c.eigenvalues, rtol=0, atol=1e-8)
        assert a.labels == b.labels == c.labels
        assert a.angle_of_attack_deg == pytest.approx(b.angle_of_attack_deg, abs=1e-10)


def test_payload_sweep_end_points_match_the_two_seed_cases(payload_runs):
    from flexbeam.analysis.stability import stability
    from flexbeam.analysis.trim import trim

    _, serial, _, _ = payload_runs
    for point, name in ((serial.points[0], "flying_wing"), (serial.points[-1], "flying_wing_case1")):
        s = flexbeam.System(flexbeam.load_aircraft(EX / f"{name}.toml"))
        tr = trim(s)
        lam = stability(s, tr, method="sparse", n=40).eigenvalues[:4]
        assert point.angle_of_attack_deg == pytest.approx(tr.angle_of_attack_deg, abs=1e-8)
        assert np.allclose(point.eigenvalues, lam, atol=1e-7)
    # signed (up positive), seed Fig. 2: case 2 bends into a U with tips more than 1 m up, case 1
    # into a slightly inverted U (tips a little below midspan)
    assert serial.points[0].tip_deflection_m > 1.0
    assert -0.3 < serial.points[-1].tip_deflection_m < 0.0


def test_airspeed_sweep_restarts_and_records_failures(wing):
    from flexbeam.analysis.trim import trim

    spec = SweepSpec("U", "airspeed", (8.0, 20.0, 22.0, 24.0), wing, n_modes=3).check()
    res = run_sweep(spec, progress=False)
    first = res.points[0]
    assert not first.converged and "flap" in first.message and len(first.eigenvalues) == 0
    assert all(p.converged for p in res.points[1:])
    s = flexbeam.System(wing)
    for p in res.points[1:]:
        assert p.angle_of_attack_deg == pytest.approx(trim(s, airspeed=p.value).angle_of_attack_deg, abs=1e-6)


def test_outputs(payload_runs, tmp_path):
    _, serial, _, _ = payload_runs
    path = tmp_path / "sweep.csv"
    serial.to_csv(path)
    rows = list(csv.DictReader(path.open()))
    assert len(rows) == 4 * 4
    assert {"value", "mode", "real_1_s", "imag_rad_s", "frequency_rad_s", "damping_ratio", "label",
            "angle_of_attack_rad", "thrust_N", "flap_rad", "tip_deflection_m"} <= set(rows[0])  # radians
    assert float(rows[0]["real_1_s"]) == pytest.approx(serial.points[0].eigenvalues[0].real)
    data = json.loads(json.dumps(serial.to_json()))
    assert data["parameter"] == "payload_spread" and len(data["points"]) == 4
    point = data["points"][1]
    assert point["angle_of_attack_rad"] == pytest.approx(serial.points[1].angle_of_attack_rad)
    assert "flap" in point["controls_rad"] and not [k for k in point if k.endswith("_deg")]  # radians everywhere
    assert len(data["points"][2]["eigenvalues"]) == 4
    png = tmp_path / "locus.png"
    fig = serial.plot_root_locus(png)
    assert png.stat().st_size > 10_000
    # the figure shows every root of every case, coloured by its case's parameter value (viridis)
    import matplotlib
    from matplotlib import colors

    dots = [c for c in fig.axes[0].collections if c.get_facecolors().shape[0] == 1 and c.get_facecolors()[0, 3] > 0]
    assert len(dots) == len(serial.points)
    vals = [p.value for p in serial.points]
    norm, cmap = colors.Normalize(min(vals), max(vals)), matplotlib.colormaps["viridis"]
    for p, c in zip(serial.points, dots):
        np.testing.assert_allclose(c.get_offsets(), np.c_[p.eigenvalues.real, p.eigenvalues.imag])
        np.testing.assert_allclose(c.get_facecolors()[0], cmap(norm(p.value)))
    assert len({tuple(c.get_facecolors()[0]) for c in dots}) == len(set(vals))  # distinct per value
    failed = replace(serial, points=serial.points[:1] + [replace(serial.points[1], converged=False,
                                                                 message="no", eigenvalues=np.zeros(0, complex),
                                                                 labels=())])
    failed.to_csv(tmp_path / "f.csv")
    rows = list(csv.DictReader((tmp_path / "f.csv").open()))
    assert len(rows) == 5 and rows[-1]["message"] == "no" and rows[-1]["mode"] == ""
    assert json.loads(json.dumps(failed.to_json()))["points"][1]["converged"] is False


# --------------------------------------------------------------------------- files and CLI

def write_sweep(tmp_path, body: str, name="s.toml") -> Path:
    p = tmp_path / name
    p.write_text(body.replace("AIRCRAFT", str(EX / "flying_wing.toml").replace("\\", "/")))
    return p


GOOD = """
[sweep]
name = "test"
aircraft = "AIRCRAFT"
parameter = "payload_spread"
values = [0.0, 1.0]
n_modes = 3
"""


@pytest.mark.parametrize("edit, key", [
    (lambda s: s.replace("n_modes", "n_mode"), "sweep.n_mode"),
    (lambda s: s.replace('"payload_spread"', '"payload_sprad"'), "sweep.parameter"),
    (lambda s: s.replace("AIRCRAFT", "missing.toml"), "sweep.aircraft"),
    (lambda s: s + "[sweep.options]\ncenter = 12\n", "sweep.options.center"),
    (lambda s: s.replace("[0.0, 1.0]", "[0.0, 1.5]"), "sweep.values"),
    (lambda s: s.replace("values = [0.0, 1.0]", "values = [0.0]\nstart = 0.0"), "sweep.start"),
    (lambda s: s.replace("values = [0.0, 1.0]", "start = 0.0\nstop = 1.0"), "sweep.count"),
    (lambda s: s + "[other]\n", "other"),
])
def test_bad_sweep_files(tmp_path, edit, key):
    path = write_sweep(tmp_path, edit(GOOD))
    with pytest.raises(ConfigError) as e:
        load_sweep(path)
    assert e.value.key == key and e.value.source == str(path)
    assert key in str(e.value)


def test_sweep_file_relative_aircraft_and_overrides(tmp_path):
    (tmp_path / "ac").mkdir()
    (tmp_path / "ac" / "fw.toml").write_text((EX / "flying_wing.toml").read_text())
    path = write_sweep(tmp_path, GOOD.replace("AIRCRAFT", "ac/fw.toml").replace(
        "values = [0.0, 1.0]", "start = 0.0\nstop = 1.0\ncount = 5\nairspeed_m_s = 22.0"))
    spec = load_sweep(path)
    assert spec.values == (0.0, 0.25, 0.5, 0.75, 1.0)
    assert spec.aircraft.flight.airspeed == 22.0 and spec.n_modes == 3


@pytest.mark.parametrize("name", ["payload_spread", "applied_moment", "tail_area", "fuselage_mass",
                                  "fuselage_length", "airspeed"])
def test_example_sweep_files_load(name):
    spec = load_sweep(EX / "sweeps" / f"{name}.toml")
    assert spec.parameter == name and len(spec.values) >= 3


def test_cli(tmp_path, capsys):
    path = write_sweep(tmp_path, GOOD)
    out_json, png = tmp_path / "r.json", tmp_path / "r.png"
    assert main([str(path), "--out", str(out_json), "--plot", str(png), "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["points"][1]["converged"] and json.loads(out_json.read_text())["values"] == [0.0, 1.0]
    assert png.stat().st_size > 10_000
    assert main([str(path), "--quiet", "--out", str(tmp_path / "r.csv")]) == 0
    assert "payload_spread" in capsys.readouterr().out and (tmp_path / "r.csv").exists()
    bad = write_sweep(tmp_path, GOOD.replace("n_modes", "modes"), "bad.toml")
    assert main([str(bad)]) == 2
    err = capsys.readouterr().err
    assert "sweep.modes" in err and "Traceback" not in err
    assert main([str(path), "--out", str(tmp_path / "r.txt")]) == 2
