"""docs/signals.md lists the one signal vocabulary: every input and output name the bundled free
aircraft produce (simulate's history, the named inputs of the FMU and the linear models) must match
a name of its table (``<member>``, ``<control>``, ``<engine>``, ``<surface>`` standing for a name
from the aircraft file)."""
from __future__ import annotations

import re
from pathlib import Path

import pytest

import flexbeam as fb
from flexbeam.system.signals import identifier, input_signals, surface_names

ROOT = Path(__file__).resolve().parents[2]


def _documented(ac) -> list[re.Pattern]:
    """The table's names, each placeholder standing for the names of that kind in ``ac``."""
    table = [line for line in (ROOT / "docs" / "signals.md").read_text().splitlines() if line.startswith("| ")]
    names = [n for line in table for n in re.findall(r"`([A-Za-z0-9_<>]+)`", line)]
    kinds = {"member": [m.name for m in ac.members], "control": [c.name for c in ac.controls],
             "engine": [e.name for e in ac.engines], "surface": surface_names(ac), "name": []}
    alternatives = {k: "(" + "|".join(re.escape(identifier(v)) for v in vs) + ")" if vs else "(?!)"
                    for k, vs in kinds.items()}
    return [re.compile("^" + re.sub(r"<([a-z]+)>", lambda m: alternatives[m.group(1)], n) + "$") for n in names]


@pytest.mark.parametrize("example", ["flying_wing.toml", "conventional.toml"])
def test_every_signal_of_the_bundled_aircraft_is_documented(example):
    ac = fb.load_aircraft(ROOT / "examples" / example)
    tr = fb.trim(ac)
    history = fb.simulate(ac, initial=tr, t_end=0.02, dt=0.01)
    names = ["time_s", *history.outputs, *(s["name"] for s in input_signals(fb.System(ac), fb.System(ac).default_inputs()))]
    patterns = _documented(ac)
    missing = [n for n in names if not any(p.match(n) for p in patterns)]
    assert not missing, f"not in docs/signals.md: {missing}"
