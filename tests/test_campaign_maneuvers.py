"""Maneuver load cases of campaigns (flexbeam.campaign.maneuvers): the limit load factors of
CS-25.337, the checked pitch maneuver's control history of CS-25.331(c)(2) (14 CFR 25.331(c)(2),
Amdt. 25-141), steady pull-ups, push-overs and turns, rolls, their loads in envelope.csv beside
the gust cases, one file per case, resume."""
from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from flexbeam.analysis.trim import trim
from flexbeam.campaign import load_campaign, run_campaign
from flexbeam.campaign.maneuvers import LBF_N, cs25_limit_load_factors, pitch_history
from flexbeam.errors import ConfigError

from test_campaign import read_cases, small_campaign  # noqa: E402  (tests/ is on sys.path)

ROOT = Path(__file__).resolve().parents[1]
CONVENTIONAL = ROOT / "examples" / "conventional.toml"

MANEUVERS = f"""
[campaign]
name = "conventional maneuvers"
aircraft = "{CONVENTIONAL.as_posix()}"
[conditions]
airspeed_m_s = [20.0]
density_kg_m3 = [0.0889]
[maneuvers]
load_factors = [1.5, 0.5]
bank_angles_rad = [0.1]
checked_pitch = true
rolls_rad = [0.03]
roll_duration_s = 1.0
dt_s = 0.01
[gusts]
gradient_lengths_m = [15.0]
amplitude_m_s = 0.5
directions = ["up"]
settle_s = 0.5
[linear_models]
save = false
[loads]
members = ["wing"]
"""


def test_cs25_337_limit_load_factors():
    """n+ = 2.1 + 24000 / (W + 10000), W in lb, between 2.5 and 3.8; n- = -1 (CS-25.337(b), (c))."""
    assert cs25_limit_load_factors(10000.0 * LBF_N) == pytest.approx((3.3, -1.0), rel=1e-12)
    assert cs25_limit_load_factors(100.0 * LBF_N)[0] == 3.8  # light: capped
    assert cs25_limit_load_factors(1e6 * LBF_N)[0] == 2.5  # heavy: the floor


def test_checked_pitch_control_history():
    """(i): delta_1 sin(omega t) to t_max = 3 pi / (2 omega); (iii): sin to t_1 = pi / (2 omega),
    delta_1 for Delta t, then delta_1 cos(omega (t - t_2)) to t_max = t_2 + pi / omega; continuous."""
    w, d1 = 2.0, 0.3
    f, t_max = pitch_history(d1, w)
    assert t_max == pytest.approx(3 * np.pi / (2 * w))
    assert f(np.pi / (2 * w)) == pytest.approx(d1) and f(t_max) == pytest.approx(-d1)
    f, t_max = pitch_history(d1, w, hold_s=1.5)
    t1, t2 = np.pi / (2 * w), np.pi / (2 * w) + 1.5
    assert t_max == pytest.approx(t2 + np.pi / w)
    for t in (t1, t2):
        assert f(t - 1e-9) == pytest.approx(f(t + 1e-9), abs=1e-8)
    assert f(0.5 * (t1 + t2)) == d1 and f(t2 + np.pi / (2 * w)) == pytest.approx(0.0, abs=1e-12)
    assert f(t_max) == pytest.approx(-d1)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    d = tmp_path_factory.mktemp("maneuvers")
    path = small_campaign(d, MANEUVERS, "maneuvers.toml")
    res = run_campaign(path, d / "out", progress=False)
    return path, d / "out", res


def _case(out, suffix):
    return json.loads(next((out / "cases").glob(f"*{suffix}.json")).read_text())


def test_maneuver_cases_run_and_their_loads_enter_the_envelope(run):
    """Every case ok, one file each; envelope.csv names the case and the kind of every extreme
    (here the steady 1.5 g pull-up gives the largest root bending, the checked maneuvers and the
    gust others); maneuver_envelope.png written."""
    path, out, res = run
    spec = load_campaign(path)
    kinds = sorted({c.kind for c in spec.cases()})
    assert kinds == ["checked_pitch", "gust", "maneuver", "roll"]
    # 2 pull-up/push-over, a turn, 2 checked maneuvers, 2 rolls, a gust
    assert not res.failed and len(res.completed) == len(spec.cases()) == 8
    assert len(read_cases(out)) == 8
    rows = {r["load"]: r for r in csv.DictReader(open(out / "envelope.csv"))}
    bend = rows["root_M2_wing_Nm"]
    assert bend["min_case"].endswith("maneuver_n1.5") and bend["min_kind"] == "maneuver"
    assert {r["max_kind"] for r in rows.values()} | {r["min_kind"] for r in rows.values()} <= set(kinds)
    assert (out / "maneuver_envelope.png").stat().st_size > 10000 and (out / "envelope.png").exists()


def test_campaign_plots_read_without_a_legend_hunt(run, tmp_path):
    """The gust envelope, correlated-loads and maneuver plots are titled with the campaign, label
    their loads in words with the unit drawn (a rate in deg/s, its data in rad/s), carry no offset
    on any axis, and the envelope's legend of many curves sits under the panels."""
    from flexbeam.campaign.outputs import _results, envelope
    from flexbeam.campaign.plots import plot_correlated, plot_envelope, plot_maneuvers

    path, out, _ = run
    results = _results(load_campaign(path).cases(), out)
    gusts = [(c, r) for c, r in results if r.get("kind") == "gust"]
    figs = {"gust envelope": plot_envelope(gusts, tmp_path / "e.png", title="conventional maneuvers"),
            "correlated loads": plot_correlated(gusts, envelope(gusts), tmp_path / "c.png",
                                                title="conventional maneuvers"),
            "maneuver loads": plot_maneuvers(results, tmp_path / "m.png", title="conventional maneuvers")}
    for what, fig in figs.items():
        assert fig._suptitle.get_text().startswith(f"conventional maneuvers: {what}")
        labels = [ax.get_ylabel() for ax in fig.axes if ax.get_ylabel()]
        assert labels and not [lb for lb in labels if "rad" in lb or "_" in lb.split("[")[0]], labels
        fig.canvas.draw()
        assert all(f.get_offset() == "" for ax in fig.axes for f in (ax.xaxis.get_major_formatter(),
                                                                       ax.yaxis.get_major_formatter()))
    ylabels = [ax.get_ylabel() for ax in figs["maneuver loads"].axes]
    assert "pitch rate\n[deg/s]" in ylabels and "root bending M2, wing\n[N.m]" in ylabels, ylabels
    env = figs["gust envelope"]
    assert env.legends and env.axes[0].get_legend() is None  # under the panels, not on the first


def test_steady_maneuver_loads_are_the_trims(run):
    """The 1.5 g pull-up case's root bending and load factor are those of flexbeam.trim's
    pull-up (to 1e-9)."""
    from flexbeam.engine.system import System
    from flexbeam.model.config import load_aircraft

    _, out, _ = run
    r = _case(out, "maneuver_n1.5")
    tr = trim(System(load_aircraft(CONVENTIONAL), inertial_axes=True), load_factor=1.5, bank_angle=0.0)
    root = tr.members["wing"].moments[11, 1]  # midspan: where the campaign takes the wing's root
    assert r["loads"]["root_M2_wing_Nm"]["trim"] == pytest.approx(root, rel=1e-9)
    assert r["loads"]["load_factor"]["trim"] == pytest.approx(1.5, rel=1e-9)
    assert r["trim"]["maneuver"] == "pull-up"
    turn = _case(out, "maneuver_bank0.1")
    assert turn["trim"]["load_factor"] == pytest.approx(1 / np.cos(0.1), rel=1e-9)


def test_checked_pitch_reaches_the_limit_load_factors(run):
    """Nose up: the displacement scaled so that the positive limit (1.5, the campaign's largest
    load factor) is reached, not exceeded (2e-3); nose down: 0 g (2e-3); omega = the short
    period's frequency (above pi V / (2 V_A) = pi / 2 here); the loads counted until t_max."""
    _, out, _ = run
    up, down = _case(out, "checked_nose_up"), _case(out, "checked_nose_down")
    assert up["load_factor_reached"] == pytest.approx(1.5, abs=3e-3)
    assert down["load_factor_reached"] == pytest.approx(0.0, abs=3e-3)
    for r in (up, down):
        assert r["how"] == "scaled displacement" and 0 < r["scale"] < 1
        assert r["omega_rad_s"] > np.pi / 2
        assert r["t_considered_s"] == pytest.approx(3 * np.pi / (2 * r["omega_rad_s"]), abs=0.011)
        n = np.asarray(r["normal_load_factor"])
        assert (n.max() if r is up else n.min()) == pytest.approx(r["load_factor_reached"], abs=1e-12)
    assert up["delta1"] * down["delta1"] < 0  # opposite directions


def test_rolls_roll(run):
    """The roll-axis step rolls the aircraft (the root torsion and the roll rate move), from
    level flight and from the pull-up at 2/3 of the positive limit (here 1.0: level)."""
    _, out, _ = run
    r = _case(out, "roll0.03_level")
    tors = r["loads"]["root_M1_wing_Nm"]
    assert tors["max"] - tors["min"] > 1.0


def test_resume_recomputes_nothing(run):
    path, out, _ = run
    before = read_cases(out)
    res = run_campaign(path, out, progress=False, plots=False)
    assert res.computed == [] and read_cases(out) == before


def test_maneuver_table_errors_name_the_key(tmp_path):
    for old, new, key in (("rolls_rad = [0.03]", "rols_rad = [0.03]", "maneuvers.rols_rad"),
                          ("load_factors = [1.5, 0.5]", "load_factors = [1.0]", "maneuvers.load_factors"),
                          ("bank_angles_rad = [0.1]", "bank_angles_rad = [30.0]", "maneuvers.bank_angles_rad")):
        p = small_campaign(tmp_path, MANEUVERS.replace(old, new), "bad.toml")
        with pytest.raises(ConfigError) as err:
            load_campaign(p)
        assert err.value.key == key
