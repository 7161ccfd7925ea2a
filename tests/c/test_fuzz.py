"""The FMU fuzzer (tests/c/fuzz_fmu.c; issue 26 Build 5): mutated FMU state images, model data
images and FMI call sequences, FMI 2.0 and 3.0, from the committed corpus (tests/c/corpus, written
by tests/c/make_corpus.py).

Default run (a few seconds): the corpus replayed under AddressSanitizer, UBSan and
float-cast-overflow (the instrumented flying-wing binaries of tests/conftest.py), and replayed
against the shipped binaries with jemalloc preloaded, its junk filling on (freed memory poisoned
otherwise than glibc does: no check may depend on glibc's allocator).
Slow set: a fixed budget of mutated inputs under the sanitizers (libFuzzer when clang is there,
else the harness's seeded mutation loop), under valgrind's memcheck and under jemalloc, on a
small flying wing (4 elements) so each input runs in milliseconds.
"""
from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
CORPUS = HERE / "corpus"
JEMALLOC = next((p for p in ("/usr/lib/x86_64-linux-gnu/libjemalloc.so.2", "/usr/lib/aarch64-linux-gnu/libjemalloc.so.2",
                             "/usr/lib64/libjemalloc.so.2", "/usr/lib/libjemalloc.so.2") if Path(p).exists()), None)
BUDGET = 3000  # mutated inputs of the slow runs (libFuzzer: -runs)

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None or not os.uname().sysname == "Linux",
                                reason="needs Linux and gcc")


def _harness(out: Path, flags=(), cc="gcc", extra_sources=(), defines=()) -> Path:
    from flexbeam.fmu.build import fmi_headers

    cmd = [cc, "-std=c99", "-Wall", "-Wextra", "-Werror", "-g", *flags, *defines, f"-I{fmi_headers(2)}",
           f"-I{fmi_headers(3)}", str(HERE / "fuzz_fmu.c"), *map(str, extra_sources), "-o", str(out), "-ldl", "-lm"]
    subprocess.run(cmd, check=True)
    return out


def _run(cmd, env: dict, timeout=1800):
    out = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=timeout)
    assert out.returncode == 0, (out.stdout[-2000:], out.stderr[-4000:])
    assert "runtime error" not in out.stderr and "Sanitizer" not in out.stderr, out.stderr[-4000:]
    return out


def _env(base: dict, fmu2: Path, fmu3: Path, **extra) -> dict:
    env = dict(base)
    env.update(FUZZ_FMU2=str(fmu2), FUZZ_FMU3=str(fmu3), **extra)
    return env


def test_corpus_is_the_generated_one():
    import importlib.util

    spec = importlib.util.spec_from_file_location("make_corpus", HERE / "make_corpus.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert {p.name: p.read_bytes() for p in CORPUS.iterdir()} == mod.SEEDS


def test_corpus_replays_clean_under_sanitizers(sanitized, tmp_path):
    exe = _harness(tmp_path / "fuzz_fmu", sanitized.flags)
    fmu2, fmu3 = (sanitized.copy("flying_wing", v)[0] for v in (2, 3))
    out = _run([str(exe), "-runs", "0", str(CORPUS)], _env(sanitized.env(), fmu2, fmu3))
    assert "clean" in out.stdout
    assert " 0 mutated" in out.stdout and "states accepted 0" not in out.stdout  # the valid seeds got through


@pytest.mark.skipif(JEMALLOC is None, reason="needs jemalloc (apt-get install libjemalloc2)")
def test_corpus_replays_clean_under_jemalloc(built, tmp_path):
    """The shipped (-O2, no sanitizer) binaries, with jemalloc and junk filling: a state freed
    twice, stale pointers and freed instances are caught by the FMU's own registry, not by
    what glibc's allocator happens to leave in freed memory."""
    exe = _harness(tmp_path / "fuzz_fmu", ("-O1",))
    fmu2, fmu3 = (built.unzipped("flying_wing", v) for v in (2, 3))
    env = _env(os.environ, fmu2, fmu3, LD_PRELOAD=JEMALLOC, MALLOC_CONF="junk:true,abort_conf:true")
    out = _run([str(exe), "-runs", "0", str(CORPUS)], env)
    assert "clean" in out.stdout


# ----------------------------------------------------------------------------- slow: budgets
@pytest.fixture(scope="module")
def small_wing(tmp_path_factory):
    """The flying wing with 4 elements and 2 inflow states, FMI 2.0 and 3.0, extracted: inputs
    of the fuzzer run in milliseconds on it."""
    import zipfile

    from flexbeam.fmu import build_fmu

    root = tmp_path_factory.mktemp("small wing")
    text = (ROOT / "examples" / "flying_wing.toml").read_text()
    text = text.replace("elements = 22", "elements = 4").replace("node = 12", "node = 3")
    text = text.replace("inflow_states = 6", "inflow_states = 2")
    toml = root / "small_wing.toml"
    toml.write_text(text)
    out = {}
    for v in (2, 3):
        d = root / f"v{v}"
        with zipfile.ZipFile(build_fmu(toml, root / f"small_wing{v}.fmu", fmi_version=v)) as z:
            z.extractall(d)
        out[v] = d
    return out


@pytest.mark.slow
def test_fuzz_budget_under_sanitizers(small_wing, sanitized, tmp_path):
    corpus = tmp_path / "corpus"
    shutil.copytree(CORPUS, corpus)  # (libFuzzer adds what it finds to its first corpus folder)
    if shutil.which("clang"):  # libFuzzer, the FMU sources linked in for its coverage
        src = ROOT / "fmu_src"
        sources = [*sorted((src / "engine").glob("*.c")), *sorted((src / "fmi").glob("*.c"))]
        exe = _harness(tmp_path / "fuzz_fmu", ("-O1", "-fsanitize=fuzzer,address,undefined,float-cast-overflow",
                                              "-fno-sanitize-recover=all"), "clang", sources,
                       ("-DFUZZ_LINKED", "-DFUZZ_LIBFUZZER", "-DFMI2_OVERRIDE_FUNCTION_PREFIX",
                        "-DFMI3_OVERRIDE_FUNCTION_PREFIX"))
        cmd = [str(exe), f"-runs={BUDGET}", "-seed=1", "-timeout=60", "-rss_limit_mb=4096", str(corpus)]
        _run(cmd, _env(sanitized.env(), small_wing[2], small_wing[3]))
        return
    # gcc only: the seeded mutation loop over the instrumented binaries (copied under the small
    # wing's name: the sources differ only in the model identifier of fb_prefix.h)
    dirs = {}
    for v in (2, 3):
        d = tmp_path / f"v{v}"
        shutil.copytree(small_wing[v], d)
        binary = next(p for p in (d / "binaries").rglob("*.so"))
        shutil.copyfile(next(p for p in (sanitized.copy("flying_wing", v)[0] / "binaries").rglob("*.so")), binary)
        dirs[v] = d
    exe = _harness(tmp_path / "fuzz_fmu", sanitized.flags)
    out = _run([str(exe), "-runs", str(BUDGET), "-seed", "1", str(corpus)], _env(sanitized.env(), dirs[2], dirs[3]))
    assert f"{BUDGET} mutated runs: clean" in out.stdout


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("valgrind") is None, reason="needs valgrind")
def test_fuzz_under_valgrind(small_wing, tmp_path):
    """memcheck on the shipped binaries: no invalid read or write, no use of uninitialised
    memory, no definite leak."""
    exe = _harness(tmp_path / "fuzz_fmu", ("-O1",))
    cmd = ["valgrind", "--quiet", "--error-exitcode=99", "--leak-check=full", "--errors-for-leak-kinds=definite",
           str(exe), "-runs", "300", "-seed", "3", str(CORPUS)]
    out = _run(cmd, _env(os.environ, small_wing[2], small_wing[3]), timeout=3600)
    assert "300 mutated runs: clean" in out.stdout


@pytest.mark.slow
@pytest.mark.skipif(JEMALLOC is None, reason="needs jemalloc (apt-get install libjemalloc2)")
def test_fuzz_under_jemalloc(small_wing, tmp_path):
    exe = _harness(tmp_path / "fuzz_fmu", ("-O1",))
    env = _env(os.environ, small_wing[2], small_wing[3], LD_PRELOAD=JEMALLOC, MALLOC_CONF="junk:true,abort_conf:true")
    out = _run([str(exe), "-runs", str(BUDGET), "-seed", "4", str(CORPUS)], env)
    assert f"{BUDGET} mutated runs: clean" in out.stdout
