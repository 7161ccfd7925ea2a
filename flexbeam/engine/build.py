"""Compile the C engine (``fmu_src/engine/*.c``) into a shared library, cached per source hash.

An installed wheel carries the library, compiled when the wheel was built (setup.py's build step,
with :func:`compile_library` and the same flags) and named after the hash of the sources and
flags (:func:`source_hash`); :func:`library` uses it when that hash is the installed sources',
so no C compiler is needed.  Otherwise (an editable install, edited sources, a wheel built without
a compiler) the library is built on first use with the C compiler in ``$CC`` (default ``cc``,
then ``gcc``, ``clang``) into ``$FLEXBEAM_CACHE`` (default ``~/.cache/flexbeam``), named after
the same hash with the compiler, so an edited source is rebuilt and concurrent processes never
load a half-written file.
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
#: FMI wrappers in ``fmi/``, the public contract and the FMI headers in ``include/``).
SOURCE_DIR = Path(fmu_src.__file__).resolve().parent
ENGINE_DIR = SOURCE_DIR / "engine"
#: The public contract header and the namespace header the sources include (fmu_src/include).
INCLUDE_DIR = SOURCE_DIR / "include"
#: Where a wheel carries the engine library compiled when it was built (absent in the sources).
BUNDLED_DIR = Path(__file__).resolve().parent / "lib"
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


def _hash(extra: tuple[str, ...], cc: str) -> str:
    h = hashlib.sha256()
    for src in sources() + sorted(ENGINE_DIR.glob("*.h")) + sorted(INCLUDE_DIR.glob("*.h")):
        h.update(src.name.encode())
        h.update(src.read_bytes())
    h.update(" ".join((*DEFAULT_FLAGS, *extra, cc)).encode())
    return h.hexdigest()[:16]


def source_hash() -> str:
    """Hash of the engine's sources, headers and :data:`DEFAULT_FLAGS` (16 hex digits): the name
    of the library a wheel carries."""
    return _hash((), "")


def library_name(key: str) -> str:
    """File name of the engine library with hash ``key`` on this platform."""
    ext = ".dylib" if sys.platform == "darwin" else ".dll" if sys.platform == "win32" else ".so"
    return f"flexbeam_engine-{key}{ext}"


def bundled() -> Path | None:
    """The library the installed wheel carries, if it was compiled from these sources (else None)."""
    path = BUNDLED_DIR / library_name(source_hash())
    return path if path.is_file() else None


def library(extra: tuple[str, ...] = ()) -> Path:
    """The engine library for the current sources: the wheel's (:func:`bundled`), else the
    cached build (compiled when missing).

    Parameters
    ----------
    extra : sequence of str
        Further compiler flags (part of the cache key); with any, the library is this
        machine's build, never the wheel's.

    Returns
    -------
    Path

    Raises
    ------
    CompilerNotFound
        The library has to be compiled and no C compiler was found.
    """
    if not extra:
        path = bundled()
        if path is not None:
            return path
    d = cache_dir()
    d.mkdir(parents=True, exist_ok=True)
    path = d / library_name(_hash(tuple(extra), os.environ.get("CC", "")))
    if not path.exists():
        fd, tmp = tempfile.mkstemp(dir=d, suffix=path.suffix)
        os.close(fd)
        try:
            compile_library(Path(tmp), extra=extra)
            os.replace(tmp, path)  # atomic: other processes see a whole library or none
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
    return path
