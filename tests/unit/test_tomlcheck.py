"""One strict-TOML module (flexbeam.io.tomlcheck) for every file flexbeam reads: the same
errors (file, dotted key, closest allowed key) for aircraft, sweeps and scenarios."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from flexbeam.errors import ConfigError
from flexbeam.io.tomlcheck import Table, read_toml, suggest

EX = Path(__file__).resolve().parents[2] / "examples"


def test_table_reads_typed_values_and_names_the_key():
    top = Table({"run": {"name": "a", "speed_m_s": 3, "cases": [{"value": 1.0}, {"valu": 2.0}]}}, "", "f.toml",
                ("run",))
    run = top.table("run", ("name", "speed_m_s", "cases"))
    assert run.string("name") == "a" and run.number("speed_m_s") == 3.0 and run.number("missing", 7.0) == 7.0
    with pytest.raises(ConfigError) as e:
        run.tables("cases", ("value",))
    assert e.value.key == "run.cases[1].valu" and e.value.source == "f.toml"
    assert "did you mean 'value'?" in str(e.value) and "2nd cases entry" in str(e.value)
    with pytest.raises(ConfigError) as e:
        run.string("speed_m_s")
    assert e.value.key == "run.speed_m_s" and "expected a string" in str(e.value)
    with pytest.raises(ConfigError, match="missing required key 'speed'"):
        run.number("speed")
    arr = Table({"v": [[1, 2], [3, 4]]}, "", "f", None).array("v", (2, 2))
    assert arr.shape == (2, 2) and not arr.flags.writeable
    assert suggest("severty", ("severity", "seed"), "x") == "did you mean 'severity'?"


def test_read_toml_errors(tmp_path):
    with pytest.raises(ConfigError, match="file not found"):
        read_toml(tmp_path / "none.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[a]\nb = = 1\n")
    with pytest.raises(ConfigError, match="invalid TOML.*line 2") as e:
        read_toml(bad)
    assert e.value.source == str(bad)
    bad.write_bytes(b"a = '\xff'\n")
    with pytest.raises(ConfigError, match="not UTF-8"):
        read_toml(bad)


@pytest.mark.parametrize("text, key, nearest", [
    ('[scenario]\naircraft = "{ac}"\nduration_s = 1.0\nmacro_stepp_s = 0.1\n', "scenario.macro_stepp_s",
     "macro_step_s"),
    ('[scenario]\naircraft = "{ac}"\nduration_s = 1.0\n[atmosphere.turbulence]\nseverty = 3\n',
     "atmosphere.turbulence.severty", "severity"),
    ('[scenario]\naircraft = "{ac}"\nduration_s = 1.0\npropulsion = "jsbsm"\n', "scenario.propulsion", "jsbsim"),
    ('[scenario]\naircraft = "{ac}"\nduration_s = 1.0\n[[controllers]]\ntype = "pid"\ninput = "pitch_rad"\n'
     'output = "flap_rad"\nkpp = 1.0\n', "controllers[0].kpp", "kp"),
    ('[scenario]\naircraft = "{ac}"\nduration_s = 1.0\n[commands.flap_rad]\ntime_s = [0.0]\ndelt = [0.0]\n',
     "commands.flap_rad.delt", "delta"),
    ('[scenaro]\naircraft = "{ac}"\n', "scenaro", "scenario"),
])
def test_scenario_typos_get_the_nearest_key(tmp_path, text, key, nearest):
    from cosim.scenario import load_scenario

    p = tmp_path / "s.toml"
    p.write_text(text.format(ac=EX / "flying_wing.toml"))
    with pytest.raises(ConfigError) as e:
        load_scenario(p)
    assert e.value.key == key and e.value.source == str(p)
    assert f"did you mean {nearest!r}?" in str(e.value)


def test_scenario_values_are_checked_as_aircraft_files_are(tmp_path):
    from cosim.scenario import load_scenario

    p = tmp_path / "s.toml"
    head = f'[scenario]\naircraft = "{EX / "flying_wing.toml"}"\n'
    for body, key, words in (("duration_s = -1.0\n", "scenario.duration_s", "must be positive"),
                             ('duration_s = "10"\n', "scenario.duration_s", "expected a number"),
                             ("duration_s = 1.0\nrollback = 1\n", "scenario.rollback", "expected a boolean"),
                             ("duration_s = 1.0\n[atmosphere]\nwind_ned_m_s = [1.0, 2.0]\n",
                              "atmosphere.wind_ned_m_s", "3 numbers")):
        p.write_text(head + body)
        with pytest.raises(ConfigError) as e:
            load_scenario(p)
        assert e.value.key == key and words in str(e.value), (key, str(e.value))
    p.write_text(head + "duration_s = 2.0\n[atmosphere]\nwind_ned_m_s = [1.0, 2.0, 0.0]\n"
                 '[commands."setpoint:pitch_rad"]\ntime_s = [0.0]\ndelta = [0.0]\n'
                 '[[controllers]]\ntype = "pid"\ninput = "pitch_rad"\noutput = "flap_rad"\nkp = -1.0\n')
    sc = load_scenario(p)
    assert sc.duration_s == 2.0 and sc.wind_ned_m_s == (1.0, 2.0, 0.0) and "pitch_rad" in sc.setpoints
    assert np.isclose(sc.controllers[0].params["kp"], -1.0)


def test_sweep_file_uses_the_same_checks(tmp_path):
    from flexbeam.sweep.spec import load_sweep

    p = tmp_path / "w.toml"
    p.write_text(f'[sweep]\nname = "x"\naircraft = "{EX / "flying_wing.toml"}"\nparameter = "airspeed"\n'
                 "values = [18.0]\nn_mode = 4\n")
    with pytest.raises(ConfigError) as e:
        load_sweep(p)
    assert e.value.key == "sweep.n_mode" and "did you mean 'n_modes'?" in str(e.value)
    p.write_text("[sweep\n")
    with pytest.raises(ConfigError, match="invalid TOML"):
        load_sweep(p)
