"""The conventions of the command line (issue 24): radians everywhere, `--version` and `--quiet`
on both commands, progress on stderr (a line per stage in a log), help texts that say what each
positional is, and the glide angle said when the trim solves it."""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import pytest

from flexbeam.cli import _parser, main

ROOT = Path(__file__).resolve().parents[1]
EX = ROOT / "examples"
FW = str(EX / "flying_wing.toml")


def _keys(obj, prefix=""):
    """Every key of a JSON document, nested ones included."""
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield k
            yield from _keys(v)
    elif isinstance(obj, list):
        for v in obj:
            yield from _keys(v)


def test_version_on_both_commands():
    for module, prog in (("flexbeam.cli", "flexbeam"), ("cosim", "cosim")):
        out = subprocess.run([sys.executable, "-m", module, "--version"], capture_output=True, text=True,
                             cwd=ROOT, timeout=120)
        assert out.returncode == 0, out.stderr
        assert out.stdout.startswith(f"{prog} 0.") and "Python" in out.stdout


def test_progress_goes_to_stderr_and_quiet_silences_it(capsys):
    """trim's stages are progress: on stderr, not mixed into the result on stdout; --quiet (before
    or after the command) leaves stderr empty and stdout unchanged."""
    assert main(["trim", FW]) == 0
    out, err = capsys.readouterr()
    assert "flexbeam trim: loading" in err and "flexbeam trim: trimming" in err and "done in" in err
    assert "flexbeam trim" not in out and out.startswith("Seed flying wing")
    for argv in (["--quiet", "trim", FW], ["trim", FW, "-q"]):
        assert main(argv) == 0
        quiet_out, quiet_err = capsys.readouterr()
        assert quiet_err == "" and quiet_out.splitlines()[1:] == out.splitlines()[1:]  # (line 0: the time)


def test_cosim_quiet_and_its_old_spelling(monkeypatch, capsys):
    """cosim takes --quiet (-q, also before `run`) and keeps --no-progress as its alias."""
    import cosim.master
    from flexbeam.errors import ConfigError

    seen = []

    def fake_run(scenario, out=None, plot=None, progress=True):
        seen.append(progress)
        raise ConfigError("stop here", source=str(scenario))

    monkeypatch.setattr(cosim.master, "run", fake_run)
    from cosim.__main__ import main as cosim_main

    for argv in (["run", "x.toml"], ["run", "x.toml", "--quiet"], ["-q", "run", "x.toml"],
                 ["run", "x.toml", "--no-progress"]):
        assert cosim_main(argv) == 2
    assert seen == [True, False, False, False]
    with pytest.raises(SystemExit):
        cosim_main(["run", "--help"])
    text = capsys.readouterr().out
    assert "SCENARIO" in text and "the scenario file (TOML)" in text and "--no-progress" in text


def test_angles_are_radians_on_the_command_line_and_in_json(capsys):
    """`--gamma` took degrees (`--gamma 0.05` trimmed at 0.05 deg): it is refused, naming
    --gamma-rad and the value in radians; --gamma-rad is radians like the file's
    flight_path_angle_rad, and trim's JSON keys are radians (no key in degrees)."""
    assert main(["trim", FW, "--gamma", "3"]) == 2
    err = capsys.readouterr().err
    assert "--gamma-rad" in err and "0.0523599" in err and "Traceback" not in err
    assert main(["-q", "trim", FW, "--gamma-rad", "0.05", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["flight_path_angle_rad"] == 0.05 and data["flight_path_angle_solved"] is False
    assert data["pitch_angle_rad"] - data["angle_of_attack_rad"] == pytest.approx(0.05, abs=1e-12)
    assert "flap" in data["controls_rad"]
    keys = set(_keys(data))
    assert not [k for k in keys if k.endswith("_deg")], keys
    # every angle option of every command says its unit in its name: radians
    for name, sub in _subparsers().items():
        for action in sub._actions:
            for opt in action.option_strings:
                if "gamma" in opt and action.help != argparse.SUPPRESS:
                    assert opt == "--gamma-rad" and "rad" in action.help, (name, opt)


def test_printed_angles_are_radians_with_degrees_in_parentheses(capsys):
    """The text for a person gives every angle in radians, degrees only in parentheses after it:
    trim of wings-level flight and of a coordinated turn (its maneuver's phrase included)."""
    import re

    conventional = str(EX / "conventional.toml")
    for argv in (["-q", "trim", FW], ["-q", "trim", conventional, "--bank-angle-rad", "0.1"]):
        assert main(argv) == 0
        out = capsys.readouterr().out
        degrees = re.findall(r"\bdeg\b", out)
        paired = re.findall(r"-?[\d.]+(?:e[+-]?\d+)? rad \(-?[\d.]+(?:e[+-]?\d+)? deg\)", out)
        assert degrees and len(paired) == len(degrees), (argv, out)
    assert "coordinated turn (bank 0.1 rad (5.73 deg))" in out and "bank 0.1 rad (5.7296 deg)" in out


def _subparsers() -> dict:
    """Every (sub-)command's parser of `flexbeam`, by name."""
    out = {}

    def walk(p, prefix):
        for action in p._actions:
            if isinstance(action, argparse._SubParsersAction):
                for name, sub in action.choices.items():
                    out[f"{prefix}{name}"] = sub
                    walk(sub, f"{prefix}{name} ")

    walk(_parser(), "")
    return out


def test_help_texts_say_what_each_positional_is(capsys):
    """Every positional has a metavar and a help text; `fmu build` says a clamped file makes a
    wind-tunnel FMU (no longer "free, with trim data" for every file)."""
    subs = _subparsers()
    for name, sub in subs.items():
        if name in ("sweep", "campaign"):
            continue  # delegated whole: their own parsers (checked below)
        for action in sub._actions:
            if not action.option_strings and not isinstance(action, argparse._SubParsersAction):
                assert action.help and action.metavar and action.metavar.isupper(), (name, action.dest)
    assert "clamped" in subs["fmu build"].format_help()
    for text in (sub.format_help() for sub in subs.values()):
        assert "free, with trim data" not in text
    for cmd in ("sweep", "campaign"):
        with pytest.raises(SystemExit):
            main([cmd, "--help"])
        assert f"{cmd.upper()}_FILE" in capsys.readouterr().out


def test_benchmarks_help_names_no_issue():
    out = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "run.py"), "--help"], capture_output=True,
                         text=True, cwd=ROOT, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "issue" not in out.stdout.lower()


@pytest.fixture(scope="module")
def glider(tmp_path_factory):
    """The flying wing without its engine, with a flight-path angle in its file."""
    text = Path(FW).read_text()
    start = text.index("[[engines]]")
    text = text[:start] + text[text.index("[aerodynamics]"):]
    text = text.replace("flight_path_angle_rad = 0.0 ", "flight_path_angle_rad = 0.05")
    assert "flight_path_angle_rad = 0.05" in text and "[[engines]]" not in text
    path = tmp_path_factory.mktemp("glider") / "glider.toml"
    path.write_text(text)
    return str(path)


def test_glide_angle_is_said_when_solved(glider, capsys):
    """Without engines the trim solves the flight-path angle (a glide): the text says so and that
    the file's flight_path_angle_rad is not used, the JSON marks it solved, and a --gamma-rad is
    refused (it cannot be given)."""
    assert main(["-q", "trim", glider]) == 0
    out = capsys.readouterr().out
    assert "glide: no engines, so the flight-path angle is solved:" in out
    assert "the file's flight_path_angle_rad = 0.05 is not used" in out
    assert main(["-q", "trim", glider, "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["flight_path_angle_solved"] is True and -0.1 < data["flight_path_angle_rad"] < 0
    assert data["thrust_N"] == 0.0
    assert main(["-q", "stability", glider]) == 0
    assert "glide: no engines" in capsys.readouterr().out
    assert main(["-q", "trim", glider, "--gamma-rad", "0.01"]) == 2
    assert "no engines" in capsys.readouterr().err


def test_fmu_build_says_its_stages(monkeypatch, tmp_path, capsys):
    """`fmu build` (16-18 s) says each stage on stderr as it starts; the compiler is replaced here
    by a stub (the compiled FMU is tested in tests/fmu) and validation is off."""
    import flexbeam.fmu.build as build

    def fake_compile(src, fmi_version, out, target=None):
        Path(out).write_bytes(b"\0")
        return Path(out)

    monkeypatch.setattr(build, "compile_binary", fake_compile)
    monkeypatch.setattr("flexbeam.engine.build.compiler", lambda: "cc")
    pytest.importorskip("fmpy")
    assert main(["fmu", "build", FW, "-o", str(tmp_path / "fw.fmu"), "--no-validate"]) == 0
    out, err = capsys.readouterr()
    stages = [ln.split(" (")[0] for ln in err.splitlines() if ln.startswith("flexbeam fmu build: ")]
    assert stages[:4] == [f"flexbeam fmu build: loading {FW}", "flexbeam fmu build: trimming",
                          "flexbeam fmu build: compiling the linux64 binary",
                          f"flexbeam fmu build: writing {tmp_path / 'fw.fmu'}"]
    assert stages[-1].startswith("flexbeam fmu build: done in") and out.startswith("FMU written to")
    assert main(["fmu", "build", FW, "-o", str(tmp_path / "fw.fmu"), "--no-validate", "--quiet"]) == 0
    assert capsys.readouterr().err == ""
