"""No conversion of a floating value to an integer in fmu_src but fb_d2i's, range-checked first
(issue 26 Build 1; C99 6.3.1.4: out of range, or NaN, it is undefined behaviour).  Found by clang's
AST (every implicit or explicit <FloatingToIntegral> cast in every translation unit, with the
file it is written in); the sanitizer runs of tests/c add -fsanitize=float-cast-overflow.  On
main before the fix this listed engine.c:127, 128, 650, trim.c:161, fmi_common.c:489 and 852."""
from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2] / "fmu_src"
LOC = re.compile(r"(?:([\w./ -]+\.[ch]):(\d+):\d+|line:(\d+):\d+)")


def float_to_int_casts(path: Path) -> list[tuple[str, int]]:
    """(file, line) of every floating-to-integral conversion clang sees compiling ``path``."""
    cmd = ["clang", "-Xclang", "-ast-dump", "-fsyntax-only", "-fno-color-diagnostics", "-std=c99",
           f"-I{ROOT / 'include' / 'fmi2'}", f"-I{ROOT / 'include' / 'fmi3'}", str(path)]
    dump = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    # locations are printed relative to the one printed before (file and line only when they change)
    file, line, hits = str(path), 0, []
    for text in dump.splitlines():
        first = None
        for m in LOC.finditer(text):
            if m.group(1):
                file, line = m.group(1), int(m.group(2))
            else:
                line = int(m.group(3))
            first = first or (file, line)
        if "<FloatingToIntegral>" in text:
            hits.append(first or (file, line))
    return hits


@pytest.mark.skipif(shutil.which("clang") is None, reason="needs clang (apt-get install clang)")
def test_no_float_to_int_conversion_but_the_checked_one():
    sources = sorted((ROOT / "engine").glob("*.c")) + sorted((ROOT / "fmi").glob("*.c"))
    found = {(Path(f).name, n) for src in sources for f, n in float_to_int_casts(src)}
    base = (ROOT / "engine" / "fb_base.h").read_text().splitlines()
    d2i = next(k for k, t in enumerate(base, 1) if t.startswith("static inline int fb_d2i("))
    assert found == {("fb_base.h", d2i + 3)}, found  # `*out = (int)x;` after the range check
    assert base[d2i + 1].strip().startswith("if (!(x >= (double)lo && x <= (double)hi)) return 1;")
