"""Campaigns on a real Dask LocalCluster of 2 worker processes: the results equal a serial
run bit for bit, also when a worker process is killed mid-campaign; sweeps on the same path."""
from __future__ import annotations

import os
import signal
import threading

import pytest

distributed = pytest.importorskip("distributed")

from flexbeam.campaign import run_campaign  # noqa: E402

from test_campaign import ROOT, read_cases, small_campaign  # noqa: E402  (tests/ is on sys.path)

TIMEOUT_S = 240.0  # whole-campaign limit: the tests fail instead of hanging


class _ThisCheckout(distributed.WorkerPlugin):
    """Every worker process, also one the nanny restarts, imports flexbeam from this checkout:
    spawned processes inherit the test process's sys.path, which other tests change (the FMU
    tests put an unpacked FMU's copy of flexbeam on it)."""

    def __init__(self, root: str):
        self.root = root

    def setup(self, worker):
        import sys

        sys.path[:] = [self.root] + [p for p in sys.path if p != self.root and "resources" not in p]
        for name in [m for m in sys.modules if m == "flexbeam" or m.startswith("flexbeam.")]:
            del sys.modules[name]


@pytest.fixture(scope="module")
def client():
    """A LocalCluster of 2 worker processes (one thread each) importing this checkout."""
    env = {"PYTHONPATH": os.pathsep.join([str(ROOT)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep)
                                                         if p]),
           "OPENBLAS_NUM_THREADS": "1"}
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                       env=env, death_timeout=60)
    c = distributed.Client(cluster, timeout=60)
    try:
        c.wait_for_workers(2, timeout=120)
        c.register_plugin(_ThisCheckout(str(ROOT)))
        where = c.run(lambda: __import__("flexbeam").__file__)
        assert all(str(ROOT) in f for f in where.values()), where
        yield c
    finally:
        c.close(timeout=30)
        cluster.close(timeout=30)


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    """The small campaign (2 speeds x 3 gust lengths x up/down) run in this process."""
    d = tmp_path_factory.mktemp("serial")
    path = small_campaign(d)
    res = run_campaign(path, d / "out", progress=False, plots=False)
    assert len(res.computed) == 12 and not res.failed
    return path, read_cases(d / "out"), (d / "out" / "envelope.csv").read_bytes()


def test_dask_campaign_equals_serial_bitwise(client, serial, tmp_path):
    path, cases, envelope = serial
    res = run_campaign(path, tmp_path / "out", executor=client, progress=False, plots=False, timeout_s=TIMEOUT_S)
    assert len(res.computed) == 12 and not res.failed
    assert read_cases(tmp_path / "out") == cases
    assert (tmp_path / "out" / "envelope.csv").read_bytes() == envelope


def test_killing_a_worker_mid_campaign_loses_nothing(client, serial, tmp_path):
    path, cases, envelope = serial
    client.wait_for_workers(2, timeout=120)
    killed = {}
    lock = threading.Lock()

    def kill_one(result):
        with lock:
            if killed:
                return
            busy = {w: list(ts) for w, ts in client.processing().items() if ts}
            pids = client.run(os.getpid)
            victim = next(iter(busy)) if busy else next(iter(pids))
            killed["worker"], killed["tasks"] = victim, busy.get(victim, [])
            os.kill(pids[victim], signal.SIGKILL)

    res = run_campaign(path, tmp_path / "out", executor=client, progress=False, plots=False, timeout_s=TIMEOUT_S,
                       on_result=kill_one)
    assert killed and killed["tasks"], "the killed worker was running a case"
    assert not res.failed, res.failed
    assert len(res.completed) == 12
    assert read_cases(tmp_path / "out") == cases
    assert (tmp_path / "out" / "envelope.csv").read_bytes() == envelope
    client.wait_for_workers(2, timeout=120)  # the nanny restarted it
    where = client.run(lambda: __import__("flexbeam").__file__)
    assert all(str(ROOT) in f for f in where.values()), where


def test_sweep_on_the_cluster_equals_serial(client):
    """A sweep given the Dask client runs its chunks on the cluster (the campaigns' path).  The
    chunks restart differently from one serial chain, so the trims agree to the solver's
    tolerance, not bitwise."""
    from dataclasses import replace

    import numpy as np

    from flexbeam.sweep import run_sweep
    from flexbeam.sweep.spec import load_sweep

    spec = load_sweep(ROOT / "examples" / "sweeps" / "airspeed.toml")
    spec = replace(spec, values=spec.values[:4])
    a = run_sweep(spec, progress=False)
    b = run_sweep(spec, executor=client, jobs=2, progress=False)
    assert b.jobs == 2
    assert [p.value for p in a.points] == [p.value for p in b.points]
    for p, q in zip(a.points, b.points):
        assert p.converged and q.converged
        assert q.angle_of_attack_deg == pytest.approx(p.angle_of_attack_deg, rel=1e-7)
        np.testing.assert_allclose(q.eigenvalues, p.eigenvalues, rtol=1e-6, atol=1e-9)


def test_maneuver_campaign_on_the_cluster_equals_serial(client, tmp_path):
    """The maneuver cases (steady pull-ups, push-overs and turns, checked pitch maneuvers, rolls)
    beside a gust case, on the cluster: every result file and envelope.csv equal a serial run's
    bit for bit."""
    from test_campaign_maneuvers import MANEUVERS

    path = small_campaign(tmp_path, MANEUVERS, "maneuvers.toml")
    a = run_campaign(path, tmp_path / "serial", progress=False, plots=False)
    b = run_campaign(path, tmp_path / "dask", executor=client, progress=False, plots=False, timeout_s=TIMEOUT_S)
    assert not a.failed and not b.failed and len(b.computed) == 8
    assert read_cases(tmp_path / "dask") == read_cases(tmp_path / "serial")
    assert (tmp_path / "dask" / "envelope.csv").read_bytes() == (tmp_path / "serial" / "envelope.csv").read_bytes()
