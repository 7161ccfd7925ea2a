"""The engine loader (flexbeam/engine/build.py) takes the library a wheel carries when it was compiled
from the installed sources (its name holds their hash), else compiles into the cache as from the
sources; tests/test_wheel.py (slow) builds and installs a real wheel."""
from __future__ import annotations

import shutil

import pytest

from flexbeam.engine import build


@pytest.fixture
def compiled():
    try:
        return build.library()
    except build.CompilerNotFound as exc:
        pytest.skip(str(exc))


def test_the_wheels_library_is_used_when_its_hash_is_the_sources(compiled, tmp_path, monkeypatch):
    monkeypatch.setattr(build, "BUNDLED_DIR", tmp_path)
    assert build.bundled() is None
    assert build.library() == compiled  # nothing bundled: the cached build
    lib = tmp_path / build.library_name(build.source_hash())
    shutil.copyfile(compiled, lib)
    assert build.bundled() == lib and build.library() == lib
    # extra flags (-Werror, sanitizers) are a build of this machine's, never the wheel's
    assert build.library(extra=("-Werror",)).parent == build.cache_dir()


def test_a_library_of_other_sources_is_not_used(compiled, tmp_path, monkeypatch):
    monkeypatch.setattr(build, "BUNDLED_DIR", tmp_path)
    stale = tmp_path / build.library_name("0" * 16)  # a wheel's library of other sources
    shutil.copyfile(compiled, stale)
    assert build.bundled() is None and build.library() == compiled
    # the hash covers the sources and the flags: an edit changes it
    before = build.source_hash()
    monkeypatch.setattr(build, "DEFAULT_FLAGS", (*build.DEFAULT_FLAGS, "-DFLEXBEAM_EDITED"))
    assert build.source_hash() != before
