"""docs/benchmarks.md is generated from docs/benchmarks.json by docs/scripts/make_benchmarks.py:
the committed page must be that rendering (a hand edit, or a JSON refreshed without re-rendering,
fails), and every stored measurement says when, where and at what load it was taken."""
from __future__ import annotations

import importlib.util
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _generator():
    spec = importlib.util.spec_from_file_location("make_benchmarks", ROOT / "docs" / "scripts" / "make_benchmarks.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_committed_page_is_the_rendering_of_the_stored_json():
    gen = _generator()
    data = json.loads(gen.JSON_PATH.read_text())
    assert data, "docs/benchmarks.json holds no measurement"
    assert gen.PAGE_PATH.read_text() == gen.render(data), (
        "docs/benchmarks.md differs from its rendering: run `python docs/scripts/make_benchmarks.py`")


def test_every_measurement_states_its_date_commit_machine_and_load():
    gen = _generator()
    data = json.loads(gen.JSON_PATH.read_text())
    page = gen.PAGE_PATH.read_text()
    for part, m in data.items():
        assert part in gen.PARTS
        for key in ("date_utc", "commit", "machine", "load_average_1min"):
            assert m[key], f"{part}: no {key}"
        assert f"Measured {m['date_utc']} UTC on commit `{m['commit']}`" in page
        assert len(m["load_average_1min"]) == 2 and all(x >= 0 for x in m["load_average_1min"])
        assert m["figures"], f"{part}: no figures"


def test_rendering_shows_each_figure_and_its_target():
    gen = _generator()
    data = {"targets": {"figures": {"trim_ms": 2.5, "targets": {"trim_ms": "<= 10"}, "load_average_1min": [1.0, 1.5]},
                        "date_utc": "2026-01-01 00:00", "commit": "abc1234", "machine": "m",
                        "load_average_1min": [1.0, 2.0], "openblas_num_threads": "1"}}
    page = gen.render(data)
    assert "| `trim(aircraft)`, the same aircraft object again, ms (`trim_ms`) | 2.5 | <= 10 |" in page
    assert "load average (1 min) 1 / 2 before / after (1 / 1.5 inside the run)" in page
