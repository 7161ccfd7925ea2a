"""The analyses run their dense linear algebra on FLEXBEAM_BLAS_THREADS BLAS threads (one by
default) and put the process's own setting back (flexbeam/analysis/blas.py)."""
from pathlib import Path

import numpy as np
import pytest
from threadpoolctl import ThreadpoolController, threadpool_limits

import flexbeam as fb
import flexbeam.analysis.modes as modes_mod
import flexbeam.analysis.stability as stability_mod
import scipy.linalg
from flexbeam.analysis.blas import ENV, blas_threads, limited_blas

EX = Path(__file__).resolve().parents[2] / "examples"


def _blas_threads_now() -> list[int]:
    counts = [i["num_threads"] for i in ThreadpoolController().info() if i["user_api"] == "blas"]
    assert counts, "threadpoolctl sees no BLAS library (numpy's OpenBLAS should be one)"
    return counts


@pytest.mark.parametrize("text, expected", [("", 1), ("  ", 1), ("1", 1), ("3", 3), (" 2 ", 2), ("0", None)])
def test_thread_count_from_the_environment(monkeypatch, text, expected):
    monkeypatch.setenv(ENV, text)
    assert blas_threads() == expected


def test_unset_is_one_thread(monkeypatch):
    monkeypatch.delenv(ENV, raising=False)
    assert blas_threads() == 1


@pytest.mark.parametrize("text", ["-1", "two", "1.5"])
def test_a_bad_thread_count_is_refused_by_name(monkeypatch, text):
    monkeypatch.setenv(ENV, text)
    with pytest.raises(fb.ConfigError, match=f"{ENV}={text!r}.*positive integer.*or to 0"):
        blas_threads()


def test_the_limit_holds_inside_and_is_put_back(monkeypatch):
    seen = []
    probe = limited_blas(lambda: seen.append(_blas_threads_now()))
    with threadpool_limits(limits=2, user_api="blas"):
        monkeypatch.delenv(ENV, raising=False)
        probe()
        monkeypatch.setenv(ENV, "0")  # leave BLAS alone
        probe()
        assert _blas_threads_now() == [2] * len(seen[0])
    assert set(seen[0]) == {1} and set(seen[1]) == {2}


def test_put_back_when_the_call_raises(monkeypatch):
    monkeypatch.delenv(ENV, raising=False)

    @limited_blas
    def fails():
        raise RuntimeError("inside")

    with threadpool_limits(limits=2, user_api="blas"):
        with pytest.raises(RuntimeError, match="inside"):
            fails()
        assert set(_blas_threads_now()) == {2}


def _spy(monkeypatch, module, name, seen):
    real = getattr(module, name)

    def spy(*args, **kwargs):
        seen.append((f"{module.__name__}.{name}", _blas_threads_now()))
        return real(*args, **kwargs)

    monkeypatch.setattr(module, name, spy)


def test_public_analyses_run_on_one_blas_thread(monkeypatch):
    """The dense work of linearize, stability, modes and flutter sees one thread while the
    process has two."""
    monkeypatch.delenv(ENV, raising=False)
    seen = []
    _spy(monkeypatch, scipy.linalg, "schur", seen)  # linearize's split
    _spy(monkeypatch, stability_mod, "sparse_eig", seen)
    _spy(monkeypatch, modes_mod, "sparse_eig", seen)
    _spy(monkeypatch, np.linalg, "eig", seen)  # flutter's dense spectra
    fw = fb.load_aircraft(EX / "flying_wing.toml")
    hale = fb.load_aircraft(EX / "hale_wing.toml")
    with threadpool_limits(limits=2, user_api="blas"):
        tr = fb.trim(fw)
        fb.linearize(fw, tr)
        fb.stability(fw, tr)
        fb.modes(hale, n=4)
        fb.flutter(hale, np.array([20.0, 30.0]), progress=False)
        assert set(_blas_threads_now()) == {2}
    names = {name for name, _ in seen}
    assert names == {"scipy.linalg.schur", "flexbeam.analysis.stability.sparse_eig",
                     "flexbeam.analysis.modes.sparse_eig", "numpy.linalg.eig"}, names
    assert all(set(counts) == {1} for _, counts in seen), seen
