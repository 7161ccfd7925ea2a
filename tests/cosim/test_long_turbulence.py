"""docs/scripts/long_turbulence.py (issue 16's 30-minute turbulence runs with stall data) on a
60 s version: the script runs, writes its figure and key figures, and those agree with the
recording's validity report (slow: about a minute of co-simulation with an FMU build)."""
from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("jsbsim")
pytest.importorskip("fmpy")

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.slow
def test_long_turbulence_script_60_s(tmp_path):
    spec = importlib.util.spec_from_file_location("long_turbulence", ROOT / "docs" / "scripts" / "long_turbulence.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert mod.main(["open", "--duration", "60", "--out", str(tmp_path), "--csv-dir", str(tmp_path)]) == 0
    fig = json.loads((tmp_path / "long_turbulence_open_60s.json").read_text())
    assert (tmp_path / "long_turbulence_open_60s.png").stat().st_size > 10000
    assert fig["status"] == "ok" and fig["t_end_s"] == pytest.approx(60.0)
    w = fig["surfaces"]["wing"]
    # the NACA 0015 table covers every angle: the data's range is never left (low/high unbounded)
    v = fig["validity"]["surfaces"]["wing"]
    assert v["low_rad"] is None and v["high_rad"] is None and v["first_outside_s"] is None
    assert w["max_abs_alpha_rad"] == pytest.approx(v["max_abs_alpha_rad"], rel=1e-12)
    # the table's static stall (Sheldahl & Klimas: Cl max near 12 deg from zero lift)
    assert np.degrees(w["table_stall_rad"]) == pytest.approx(12.0, abs=1.0)
    assert fig["max_abs_sideslip_rad"] == pytest.approx(fig["validity"]["max_abs_sideslip_rad"], rel=1e-12)
    assert fig["rss_mb"]["samples"] >= 2
