"""Compile the C engine (``fmu_src/engine/*.c``) into a shared library, cached per source hash.

The library is built on first use with the C compiler in ``$CC`` (default ``cc``, then ``gcc``)
into ``$FLEXBEAM_CACHE`` (default ``~/.cache/flexbeam``), named after a hash of the sources and
flags, so an edited source is rebuilt and concurrent processes never load a half-written file.
"""
from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import fmu_src

#: The C sources: the directory of the installed ``fmu_src`` package (engine in ``engine/``,
#: FMI wrappers in ``fmi/``).
SOURCE_DIR = Path(fmu_src.__file__).resolve().parent
ENGINE_DIR = SOURCE_DIR / "engine"
#: Flags of the cached library (optimised, warnings on; tests add -Werror and sanitizers).
DEFAULT_FLAGS = ("-std=c99", "-O2", "-fPIC", "-Wall", "-Wextra")


class CompilerNotFound(RuntimeError):
    """No working C compiler: the compiled engine is unavailable."""


def sources() -> list[Path]:
    """The engine's C sources, sorted."""
    return sorted(ENGINE_DIR.glob("*.c"))


def compiler() -> str:
    """The C compiler to use: ``$CC`` if set (it must exist), else ``cc`` or ``gcc``.

    Raises
    ------
    CompilerNotFound
    """
    cc = os.environ.get("CC")
    if cc:
        exe = cc.split()[0]
        if shutil.which(exe) is None:
            raise CompilerNotFound(f"the C compiler named by CC={cc!r} was not found; install it, or unset CC "
                                   "to use the system's cc")
        return cc
    for name in ("cc", "gcc", "clang"):
        if shutil.which(name):
            return name
    raise CompilerNotFound("no C compiler (cc, gcc or clang) was found on PATH; install one (e.g. "
                           "'apt-get install gcc') or set CC")


def cache_dir() -> Path:
    """Where compiled libraries are kept."""
    return Path(os.environ.get("FLEXBEAM_CACHE", Path.home() / ".cache" / "flexbeam"))


def compile_library(out: Path, flags=DEFAULT_FLAGS, extra: tuple[str, ...] = ()) -> Path:
    """Compile every engine source into the shared library ``out``.

    Parameters
    ----------
    out : Path
        Library path to write.
    flags : sequence of str
        Compiler flags (default :data:`DEFAULT_FLAGS`).
    extra : sequence of str
        Further flags (e.g. ``-Werror``, ``-fsanitize=address,undefined``).

    Returns
    -------
    Path

    Raises
    ------
    CompilerNotFound
    RuntimeError
        The compiler failed (its messages are included).
    """
    cc = compiler()
    cmd = [*cc.split(), "-shared", *flags, *extra, f"-I{ENGINE_DIR}", *map(str, sources()), "-o", str(out), "-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"compiling the flexbeam engine failed ({' '.join(cmd)}):\n{proc.stderr}")
    return out


def library(extra: tuple[str, ...] = ()) -> Path:
    """The cached shared library for the current sources (compiled when missing).

    Parameters
    ----------
    extra : sequence of str
        Further compiler flags; part of the cache key.

    Returns
    -------
    Path
    """
    h = hashlib.sha256()
    for src in sources() + sorted(ENGINE_DIR.glob("*.h")):
        h.update(src.name.encode())
        h.update(src.read_bytes())
    h.update(" ".join((*DEFAULT_FLAGS, *extra, os.environ.get("CC", ""))).encode())
    d = cache_dir()
    d.mkdir(parents=True, exist_ok=True)
    ext = ".dylib" if sys.platform == "darwin" else ".dll" if sys.platform == "win32" else ".so"
    path = d / f"flexbeam_engine-{h.hexdigest()[:16]}{ext}"
    if not path.exists():
        fd, tmp = tempfile.mkstemp(dir=d, suffix=ext)
        os.close(fd)
        try:
            compile_library(Path(tmp), extra=extra)
            os.replace(tmp, path)  # atomic: other processes see a whole library or none
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
    return path
