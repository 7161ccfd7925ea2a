"""The pure-C test of the stepper (tests/engine/march_dae_test.c): a damped oscillator with
algebraic unknowns against its analytic solution, second order in dt, a failing step, NaN
inputs, save/restore and a create/destroy loop -- compiled with -std=c99 -Wall -Wextra -Werror
and the address and undefined-behaviour sanitizers (leaks included), run as a program."""
from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from flexbeam.engine.build import ENGINE_DIR, CompilerNotFound, compiler

HERE = Path(__file__).resolve().parent
STRICT = ["-std=c99", "-O1", "-g", "-Wall", "-Wextra", "-Werror", "-pedantic"]
SANITIZE = ["-fsanitize=address,undefined", "-fno-omit-frame-pointer", "-fno-sanitize-recover=all"]


def _cc() -> list[str]:
    try:
        return compiler().split()
    except CompilerNotFound as exc:
        pytest.skip(f"no C compiler: {exc}")


def _sanitizers_work(cc, tmp_path) -> bool:
    src = tmp_path / "probe.c"
    src.write_text("int main(void) { return 0; }\n")
    proc = subprocess.run([*cc, *SANITIZE, str(src), "-o", str(tmp_path / "probe")], capture_output=True)
    return proc.returncode == 0


def test_c_stepper_program(tmp_path):
    cc = _cc()
    flags = STRICT + (SANITIZE if _sanitizers_work(cc, tmp_path) else [])
    exe = tmp_path / "march_dae_test"
    sources = [HERE / "march_dae_test.c", *(ENGINE_DIR / f for f in ("lu.c", "border.c", "march.c", "kinematics.c"))]
    build = subprocess.run([*cc, *flags, f"-I{ENGINE_DIR}", *map(str, sources), "-o", str(exe), "-lm"],
                           capture_output=True, text=True)
    assert build.returncode == 0, build.stderr
    run = subprocess.run([str(exe)], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "OK (0 failures)" in run.stdout


def test_stepper_sources_compile_pedantic(tmp_path):
    """lu.c, border.c, march.c and kinematics.c compile as strict C99 (-Werror -pedantic) on their own."""
    cc = _cc()
    for name in ("lu.c", "border.c", "march.c", "kinematics.c"):
        proc = subprocess.run([*cc, *STRICT, f"-I{ENGINE_DIR}", "-c", str(ENGINE_DIR / name), "-o",
                               str(tmp_path / (name + ".o"))], capture_output=True, text=True)
        assert proc.returncode == 0, proc.stderr
