"""Exit codes and messages of the commands: a missing optional dependency (a package of an
extra, or the C compiler) exits with its own code 4 and says what to install, without a
traceback; bad input stays 2; cosim errors start with the program name.  The human-readable
outputs of ``stability`` and ``linearize`` explain themselves."""
from __future__ import annotations

import sys
from pathlib import Path

import pytest

from flexbeam.cli import main
from flexbeam.errors import (EXIT_BAD_INPUT, EXIT_MISSING_DEPENDENCY, ConfigError, MissingDependency,
                             require)

EX = Path(__file__).resolve().parents[2] / "examples"


def test_require_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "control", None)  # makes `import control` fail
    with pytest.raises(MissingDependency) as e:
        require("control", "model reduction")
    assert isinstance(e.value, ImportError) and e.value.name == "control"
    assert "pip install 'flexbeam[control]'" in str(e.value) and "model reduction" in str(e.value)
    assert require("numpy", "anything").__name__ == "numpy"


def test_missing_dependency_exits_4_not_2(monkeypatch, tmp_path, capsys):
    monkeypatch.setitem(sys.modules, "fmpy", None)
    rc = main(["fmu", "build", str(EX / "flying_wing.toml"), "-o", str(tmp_path / "x.fmu")])
    err = capsys.readouterr().err
    assert rc == EXIT_MISSING_DEPENDENCY == 4
    assert err.startswith("flexbeam: error:") and "pip install 'flexbeam[fmu]'" in err and "Traceback" not in err
    assert not (tmp_path / "x.fmu").exists()


def test_missing_compiler_named_by_cc_exits_4(monkeypatch, tmp_path, capsys):
    pytest.importorskip("fmpy")
    monkeypatch.setenv("CC", "no-such-compiler-xyz")
    rc = main(["fmu", "build", str(EX / "flying_wing.toml"), "-o", str(tmp_path / "x.fmu")])
    err = capsys.readouterr().err
    assert rc == 4 and "no-such-compiler-xyz" in err and "unset CC" in err


def test_reduce_without_python_control_exits_4(monkeypatch, tmp_path, capsys):
    monkeypatch.setitem(sys.modules, "control", None)
    rc = main(["linearize", str(EX / "flying_wing.toml"), "--reduce", "balanced:20", "-o", str(tmp_path / "m.npz")])
    err = capsys.readouterr().err
    assert rc == 4 and "pip install 'flexbeam[control]'" in err


def test_bad_input_is_still_2(tmp_path, capsys):
    rc = main(["modes", str(tmp_path / "missing.toml")])
    assert rc == EXIT_BAD_INPUT == 2 and "not found" in capsys.readouterr().err


def test_help_documents_the_exit_codes(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    out = capsys.readouterr().out
    for code, words in ((2, "bad input"), (3, "did not converge"), (4, "optional dependency is missing")):
        assert f"  {code}  " in out and words in out


def test_array_entries_say_how_they_are_counted():
    text = str(ConfigError("node 40 is beyond the last node, 17", source="a.toml", key="point_masses[0].node"))
    assert "point_masses[0] is the 1st point_masses entry" in text and "count from 0" in text
    assert "is the 12th joints entry" in str(ConfigError("x", source="a.toml", key="joints[11].nodes[1]"))
    assert "count from 0" not in str(ConfigError("x", source="a.toml", key="sections.wing.GJ_Nm2"))


def test_stability_output_groups_real_roots(capsys):
    assert main(["stability", str(EX / "flying_wing.toml")]) == 0
    out = capsys.readouterr().out
    assert "rigid-body longitudinal real root x5" in out
    assert "elastic: 1st flatwise bending (wing)" in out and "elastic real root: flatwise bending (wing)" in out
    assert "inflow roots, all stable" in out


def test_linearize_output_explains_the_error(tmp_path, capsys):
    """The reduction error is reported over the band a user sets (--band LO:HI, rad/s), overall,
    for the worst channel and per channel (relative to the channel's largest gain in the band;
    '-' for a channel at round-off, here the lateral outputs of the symmetric wing), then over
    all frequencies with the a priori bound; the JSON carries the same."""
    pytest.importorskip("control")
    args = ["linearize", str(EX / "flying_wing.toml"), "--reduce", "balanced:30", "--band", "0.1:30",
            "-o", str(tmp_path / "m.npz")]
    assert main(["-q"] + args) == 0
    out = capsys.readouterr().out
    assert "error over the band 0.1 .. 30 rad/s:" in out and "(a decade above" not in out
    assert "worst channel: " in out and "of the channel's largest gain in the band" in out
    header = [ln for ln in out.splitlines() if "flap_rad" in ln and "thrust_motor_N" in ln and "inputs" not in ln]
    assert len(header) == 1
    rows = {ln.split()[0]: ln.split()[1:] for ln in out.splitlines() if ln.strip().split()[:1] in
            (["beta_rad"], ["pitch_rad"])}
    assert rows["beta_rad"] == ["-", "-"] and rows["pitch_rad"][0].endswith("") and "%" in rows["pitch_rad"]
    assert "||G_full - G_reduced||_inf" in out and "absolute" in out
    assert "a priori bound 2 sum(discarded Hankel singular values)" in out
    assert main(["-q"] + args + ["--json"]) == 0
    import json

    band = json.loads(capsys.readouterr().out)["reduced"]["band"]
    assert band["band_rad_s"] == [0.1, 30.0] and band["worst_channel"]["relative_error"] > 0
    assert band["channel_relative_error"]["beta_rad"]["flap_rad"] is None
    assert main(["linearize", str(EX / "flying_wing.toml"), "--band", "30", "-o", str(tmp_path / "x.npz")]) == 2
    assert "needs --reduce" in capsys.readouterr().err


def test_cosim_errors_start_with_the_program_name(tmp_path, capsys):
    pytest.importorskip("jsbsim")
    from cosim.__main__ import main as cosim_main

    p = tmp_path / "bad.toml"
    p.write_text(f'[scenario]\naircraft = "{EX / "flying_wing.toml"}"\nduraton_s = 1.0\n')
    assert cosim_main(["run", str(p), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("cosim: error:") and "scenario.duraton_s" in err and "did you mean 'duration_s'?" in err


def test_cosim_missing_jsbsim_exits_4(monkeypatch, tmp_path, capsys):
    import cosim.master as master
    from cosim.__main__ import main as cosim_main

    monkeypatch.setattr(master, "fmu_for", lambda aircraft, cache_dir=None: tmp_path / "unused.fmu")  # no build
    monkeypatch.setitem(sys.modules, "jsbsim", None)
    rc = cosim_main(["run", str(EX / "scenarios" / "flying_wing_calm.toml"), "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 4 and err.startswith("cosim: error:") and "pip install 'flexbeam[cosim]'" in err
