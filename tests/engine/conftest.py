"""Shared helpers of the compiled engine's tests.

The example files are read with their default gust model (Kuessner gust-lag states on models
with inflow and the three inertial axes); tests that compare both models set it explicitly.
"""
from __future__ import annotations

import pytest


# This file shadows tests/conftest.py for `from conftest import ...` in these tests: re-export
# the shared model builders from it.
def _shared():
    import importlib.util
    from pathlib import Path

    spec = importlib.util.spec_from_file_location("_flexbeam_tests_conftest", Path(__file__).parents[1] / "conftest.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


_mod = _shared()
HALE, hale_section, straight_beam = _mod.HALE, _mod.hale_section, _mod.straight_beam


@pytest.fixture(scope="module")
def native():
    """The binding :mod:`flexbeam.engine.native`, after the engine's sources compiled with
    -Werror (the tests' warning policy); the test is skipped without a C compiler."""
    from flexbeam.engine import build

    try:
        build.library(extra=("-Werror",))
    except build.CompilerNotFound as exc:
        pytest.skip(str(exc))
    from flexbeam.engine import native as binding

    return binding
