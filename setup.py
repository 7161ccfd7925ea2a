"""Build step of the wheel: the C engine compiled into the package (metadata: pyproject.toml).

``pip wheel .`` / ``python -m build`` / ``pip install .`` compile ``fmu_src/engine/*.c`` with
``flexbeam.engine.build.compile_library`` (C99, the flags of a build on first use) into
``flexbeam/engine/lib/flexbeam_engine-<source hash>.<so|dylib|dll>``, which the installed package
loads without a compiler.  Such a wheel is platform-specific but not tied to a Python version or
ABI (the library is loaded with ctypes): tag ``py3-none-<platform>``, e.g.
``py3-none-linux_x86_64``.  Without a C compiler the wheel is pure (``py3-none-any``) and the
engine is compiled on first use, as from the sources; editable installs (``pip install -e .``)
compile on first use too.
"""
import functools
import importlib.util
import sys
from pathlib import Path

from setuptools import Distribution, setup
from setuptools.command.bdist_wheel import bdist_wheel
from setuptools.command.build_py import build_py

ROOT = Path(__file__).resolve().parent


@functools.lru_cache(maxsize=None)
def _engine_build():
    """flexbeam/engine/build.py alone (the package's __init__ imports numpy, absent while building)."""
    sys.path.insert(0, str(ROOT))  # its `import fmu_src` finds this tree's C sources
    try:
        spec = importlib.util.spec_from_file_location("_flexbeam_engine_build", ROOT / "flexbeam/engine/build.py")
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return module
    finally:
        sys.path.remove(str(ROOT))


@functools.lru_cache(maxsize=None)
def _compiler():
    """The C compiler the engine is compiled with, None without one."""
    eb = _engine_build()
    try:
        return eb.compiler()
    except eb.CompilerNotFound as exc:
        print(f"flexbeam: {exc}: the wheel carries no compiled engine (it is compiled on first use, or the "
              "Python engine runs)", file=sys.stderr)
        return None


class BuildPyWithEngine(build_py):
    """build_py, then the engine library compiled into build_lib/flexbeam/engine/lib/."""

    def run(self):
        super().run()
        if getattr(self, "editable_mode", False) or _compiler() is None:
            return
        eb = _engine_build()
        out = Path(self.build_lib) / "flexbeam" / "engine" / "lib" / eb.library_name(eb.source_hash())
        out.parent.mkdir(parents=True, exist_ok=True)
        print(f"flexbeam: compiling the engine ({eb.compiler()} {' '.join(eb.DEFAULT_FLAGS)}) into {out}",
              file=sys.stderr)
        eb.compile_library(out)
        self._engine = [str(out)]

    def get_outputs(self, include_bytecode=True):
        return super().get_outputs(include_bytecode) + getattr(self, "_engine", [])


class EngineDistribution(Distribution):
    """With the engine compiled in, the package is platform-specific (its files go to platlib)."""

    def has_ext_modules(self):
        return _compiler() is not None


class PlatformWheel(bdist_wheel):
    """A platform's wheel for any Python 3 (py3-none-<platform>): ctypes loads the library."""

    def get_tag(self):
        impl, abi, plat = super().get_tag()
        return (impl, abi, plat) if self.root_is_pure else ("py3", "none", plat)


setup(distclass=EngineDistribution, cmdclass={"build_py": BuildPyWithEngine, "bdist_wheel": PlatformWheel})
