"""Execution of a sweep: chunks of values, workers (one BLAS thread each), a progress bar,
:func:`run_sweep`."""
from __future__ import annotations

import concurrent.futures as cf
import os
import time

import numpy as np

from ..analysis.blas import one_blas_thread_for_process
from ..errors import ConfigError
from ..io.progress import Progress
from .cases import _Chunk, _run_chunk
from .results import SweepPoint, SweepResult
from .spec import SweepSpec, load_sweep


def _chunks(values: tuple, n: int) -> list[tuple]:
    """``values`` split into ``n`` contiguous chunks of near-equal size."""
    bounds = np.linspace(0, len(values), n + 1).round().astype(int)
    return [tuple(values[a:b]) for a, b in zip(bounds[:-1], bounds[1:]) if b > a]


def _case_text(parameter: str, p: SweepPoint) -> str:
    state = f"ok ({p.seconds:.2f} s)" if p.converged else f"FAILED: {p.message[:60]}"
    return f"{parameter} = {p.value:g}: {state}"


def run_sweep(spec: SweepSpec | str | os.PathLike, *, executor: cf.Executor | None = None, jobs: int = 1,
              progress: bool = True) -> SweepResult:
    """Trim and stability of every case of a sweep.

    Parameters
    ----------
    spec : SweepSpec or path
        The sweep (a path is read with :func:`load_sweep`).
    executor : concurrent.futures.Executor or distributed.Client, optional
        Where to run the chunks (any object with a ``submit`` returning
        ``concurrent.futures.Future``-like objects, e.g. a ``ThreadPoolExecutor``, or a Dask
        client, used through its ``get_executor()`` as campaigns use it, see
        :func:`flexbeam.campaign.dask_client`).  Default: this process if ``jobs == 1``, else a
        ``ProcessPoolExecutor(max_workers=jobs)``.
    jobs : int
        Number of contiguous chunks the values are split into (restarts work inside a
        chunk); give the number of workers of ``executor``.
    progress : bool
        A progress bar on stderr when it is a terminal (per case in this process, per chunk
        otherwise).

    Returns
    -------
    SweepResult

    Raises
    ------
    ConfigError
        If the sweep is invalid or ``jobs < 1``.  Failed cases are recorded, not raised.
    """
    if not isinstance(spec, SweepSpec):
        spec = load_sweep(spec)
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ConfigError(f"jobs must be a positive integer, got {jobs!r}", source="arguments", key="jobs")
    kind = spec.kind
    t0 = time.perf_counter()
    chunks = [_Chunk(spec, c) for c in _chunks(tuple(spec.values), min(jobs, len(spec.values)))]
    with Progress(len(spec.values), spec.parameter, unit="case", enabled=progress) as bar:
        points = _run_chunks(spec, chunks, executor, bar)
    return SweepResult(name=spec.name, parameter=spec.parameter, values=tuple(spec.values), points=points,
                       unit=kind.unit, wall_time_s=time.perf_counter() - t0, jobs=len(chunks))


def _run_chunks(spec: SweepSpec, chunks: list, executor, bar: Progress) -> list:
    """The points of every chunk, in order (this process for one chunk without an executor)."""
    if executor is None and len(chunks) == 1:
        points = _run_chunk(chunks[0], lambda p: bar.advance(1, _case_text(spec.parameter, p)))
    else:
        own = executor is None
        from ..campaign.executor import is_dask_client

        if not own and is_dask_client(executor):
            executor = executor.get_executor(pure=False)
        if own:
            from .. import stability, trim  # noqa: F401  (imported once, before the workers fork)

            pool = cf.ProcessPoolExecutor(max_workers=len(chunks), initializer=one_blas_thread_for_process)
        else:
            pool = executor
        try:
            futures = {pool.submit(_run_chunk, c): i for i, c in enumerate(chunks)}
            results: list = [None] * len(chunks)
            # concurrent.futures (and Dask's get_executor()) futures in order of completion;
            # other future-like objects with a result() method in order of submission
            done = (cf.as_completed(futures) if all(isinstance(f, cf.Future) for f in futures)
                    else list(futures))
            for fut in done:
                i = futures[fut]
                results[i] = fut.result()
                failed = sum(not p.converged for p in results[i])
                bar.advance(len(results[i]), f"chunk {i + 1}/{len(chunks)} done"
                                             f"{f', {failed} failed' if failed else ''}")
        finally:
            if own:
                pool.shutdown()
        points = [p for r in results for p in r]
    return points
