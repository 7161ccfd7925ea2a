"""The platforms an FMU's binary is compiled for: this machine's, and Windows x86-64 (``win64``)
cross-compiled with MinGW-w64.

FMI names the folder of each platform's binary: ``binaries/linux64``, ``win64``, ``darwin64`` in
FMI 2.0, ``binaries/<arch>-<os>`` (``x86_64-linux``, ``x86_64-windows``, ``aarch64-darwin``) in
FMI 3.0.  Either spelling names a target here, whatever the FMU's version.

The win64 binary is built by ``x86_64-w64-mingw32-gcc`` (Debian/Ubuntu: ``apt-get install
mingw-w64``) with libgcc linked statically, so it imports only Windows' own DLLs (KERNEL32 and
the C runtime msvcrt), and exports only the FMI functions (the ones the FMI headers declare
``__declspec(dllexport)``; MinGW's export of every other global is switched off).
"""
from __future__ import annotations

import platform
import shutil
import sys
from dataclasses import dataclass

from ..engine.build import CompilerNotFound

#: MinGW-w64's C compiler for Windows x86-64 (the Debian/Ubuntu/Fedora/Homebrew name).
MINGW_CC = "x86_64-w64-mingw32-gcc"


@dataclass(frozen=True)
class Target:
    """A platform the FMU's binary is built for.

    Attributes
    ----------
    fmi2, fmi3 : str
        Its folder under ``binaries/`` in FMI 2.0 and in FMI 3.0.
    suffix : str
        Shared library suffix (``.so``, ``.dylib``, ``.dll``).
    cross : str or None
        The cross compiler's executable; None: this machine's C compiler
        (:func:`flexbeam.engine.build.compiler`, ``$CC`` or ``cc``).
    """

    fmi2: str
    fmi3: str
    suffix: str
    cross: str | None = None

    def folder(self, fmi_version: int) -> str:
        """The binaries/ folder of this platform in FMI ``fmi_version`` (2 or 3)."""
        return self.fmi2 if fmi_version == 2 else self.fmi3

    def compiler(self) -> str:
        """The compiler command (checked to exist).

        Raises
        ------
        flexbeam.engine.build.CompilerNotFound
            The cross compiler (or this machine's C compiler) is not installed.
        """
        if self.cross is None:
            from ..engine.build import compiler

            return compiler()
        if shutil.which(self.cross) is None:
            raise CompilerNotFound(
                f"the {self.fmi2} binary is cross-compiled with MinGW-w64, but {self.cross} was not found on PATH; "
                "install MinGW-w64 (Debian/Ubuntu: 'apt-get install mingw-w64', Fedora: 'dnf install mingw64-gcc', "
                f"macOS: 'brew install mingw-w64') or build without {self.fmi2}")
        return self.cross

    def flags(self) -> tuple[str, ...]:
        """Compiler flags before the sources (C99, optimised, warnings on)."""
        if self.cross == MINGW_CC:
            # libgcc static: no libgcc_s DLL to ship; --exclude-all-symbols: only the dllexport
            # FMI functions are exported (without it MinGW exports every global once none is marked)
            return ("-shared", "-std=c99", "-O2", "-Wall", "-Wextra", "-static-libgcc", "-Wl,--exclude-all-symbols")
        # hidden visibility: only the FMI functions are exported, so FMUs in one process stay apart
        return ("-shared", "-std=c99", "-O2", "-fPIC", "-fvisibility=hidden", "-Wall", "-Wextra")


#: Windows x86-64, cross-compiled with MinGW-w64.
WIN64 = Target("win64", "x86_64-windows", ".dll", cross=MINGW_CC)


def native() -> Target | None:
    """This machine's platform (compiled with its own C compiler), None if the builder does not
    compile natively here (only Linux and macOS, x86-64 and arm64)."""
    machine = platform.machine().lower()
    arch = {"x86_64": "x86_64", "amd64": "x86_64", "aarch64": "aarch64", "arm64": "aarch64"}.get(machine)
    if sys.platform.startswith("linux") and arch:
        return Target("linux64", f"{arch}-linux", ".so")
    if sys.platform == "darwin" and arch:
        return Target("darwin64", f"{arch}-darwin", ".dylib")
    return None


def targets(platforms=None) -> list[Target]:
    """The targets named by ``platforms``.

    Parameters
    ----------
    platforms : str or sequence of str, optional
        Platform names, a list or one comma-separated string (``"linux64,win64"``): this
        machine's (``linux64`` / ``x86_64-linux`` on Linux x86-64) and ``win64`` /
        ``x86_64-windows``.  Default: this machine's only.

    Returns
    -------
    list of Target
        In the order given, without repeats.

    Raises
    ------
    ValueError
        For a name that is not this machine's platform nor win64, or an empty list.
    RuntimeError
        By default on a machine the builder does not compile for natively.
    """
    here = native()
    if platforms is None:
        if here is None:
            raise RuntimeError(f"building the FMU binary on {sys.platform}/{platform.machine()} is not supported "
                               "natively; ask for platforms=['win64'] (MinGW-w64), or compile the FMU's sources/ "
                               "folder in the importer")
        return [here]
    names = platforms.split(",") if isinstance(platforms, str) else list(platforms)
    names = [n.strip() for n in names if n.strip()]
    if not names:
        raise ValueError("no platform given: name at least one, e.g. 'linux64' or 'linux64,win64'")
    known = [t for t in (here, WIN64) if t is not None]
    out: list[Target] = []
    for n in names:
        t = next((t for t in known if n in (t.fmi2, t.fmi3)), None)
        if t is None:
            accepted = ", ".join(f"{t.fmi2} ({t.fmi3})" for t in known)
            raise ValueError(f"cannot build the FMU binary for platform {n!r} here; the platforms built on this "
                             f"machine are: {accepted} (others: compile the FMU's sources/ there)")
        if t not in out:
            out.append(t)
    return out


def resolve(platforms=None) -> list[Target]:
    """:func:`targets`, with each target's compiler checked to exist (before any work is done).

    Raises
    ------
    flexbeam.engine.build.CompilerNotFound
        A compiler is missing (the message says how to install it).
    ValueError, RuntimeError
        See :func:`targets`.
    """
    out = targets(platforms)
    for t in out:
        t.compiler()
    return out
