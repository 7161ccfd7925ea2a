"""Execution of a campaign: :func:`run_campaign` (serial, any executor, or a Dask client),
resume, per-case result files, the progress bar."""
from __future__ import annotations

import concurrent.futures as cf
import json
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

from ..io.progress import Progress
from .cases import FORMAT, Case, expected_cost, run_case
from .executor import is_dask_client
from .spec import CampaignSpec, load_campaign


@dataclass
class CampaignResult:
    """Outcome of :func:`run_campaign`.

    Attributes
    ----------
    out_dir : Path
    cases : list of str
        Every case id, in campaign order.
    completed : list of str
        Cases with a result file (computed now or before), ok or failed.
    failed : list of dict
        ``{"case": id, "reason": text}`` of the cases that failed (in the case or on the
        cluster).
    computed : list of str
        Cases computed in this run (the others were resumed from their files).
    wall_time_s : float
    warnings : list of dict
        ``{"case": id, "warning": text}`` of every completed case (as in ``summary.json``; filled
        when the outputs are written).
    """

    out_dir: Path
    cases: list
    completed: list = field(default_factory=list)
    failed: list = field(default_factory=list)
    computed: list = field(default_factory=list)
    wall_time_s: float = 0.0
    warnings: list = field(default_factory=list)

    def warning_counts(self) -> list[tuple[str, int, int]]:
        """The warnings by kind: (text without the load's name, count, number of cases), most
        frequent first.

        Returns
        -------
        list of (str, int, int)
        """
        kinds: dict = {}
        for w in self.warnings:
            text = w["warning"]
            head, sep, tail = text.partition(": ")
            kind = tail if sep and " " not in head else text  # "root_M2_wing_Nm: extreme ..." -> "extreme ..."
            n, cases = kinds.get(kind, (0, set()))
            kinds[kind] = (n + 1, cases | {w["case"]})
        return sorted(((k, n, len(c)) for k, (n, c) in kinds.items()), key=lambda x: -x[1])

    def __repr__(self) -> str:
        """A few lines: counts, warnings by kind, where the results are (the lists stay in the attributes)."""
        lines = [f"CampaignResult ({self.out_dir}): {len(self.cases)} cases, {len(self.completed)} completed "
                 f"({len(self.computed)} computed now), {len(self.failed)} failed, {len(self.warnings)} warnings; "
                 f"{self.wall_time_s:.1f} s"]
        lines += [f"  {n} x in {c} case(s): {kind[:120]}" for kind, n, c in self.warning_counts()[:3]]
        lines.append("  ids in .cases, .completed, .computed; .failed and .warnings (case, text); .summary()")
        return "\n".join(lines)

    def summary(self) -> dict:
        """The contents of ``summary.json``."""
        return {"cases": len(self.cases), "completed": len(self.completed), "failed": self.failed}


def case_path(out_dir, case_id: str) -> Path:
    """The result file of a case."""
    return Path(out_dir) / "cases" / f"{case_id}.json"


def _write_atomic(path: Path, data: bytes) -> None:
    """Write through a temporary file and a rename, so a file is either whole or absent."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_bytes(data)
    os.replace(tmp, path)


def read_result(out_dir, case: Case) -> dict | None:
    """The stored result of ``case`` if it exists, is readable and matches its fingerprint."""
    p = case_path(out_dir, case.id)
    try:
        r = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if r.get("fingerprint") != case.fingerprint or r.get("format") != FORMAT:
        return None
    return r


def _store(out_dir: Path, result: dict) -> None:
    model = result.pop("_model_npz", None)
    if model is not None:
        mp = out_dir / "models" / f"{result['case']}.npz"
        _write_atomic(mp, model)
        result["linear_model"]["file"] = str(mp.relative_to(out_dir))
    _write_atomic(case_path(out_dir, result["case"]), json.dumps(result, indent=1).encode("utf-8"))


def run_campaign(spec: CampaignSpec | str | os.PathLike, out_dir, *, executor=None, progress: bool = True,
                 resume: bool = True, timeout_s: float | None = None, on_result=None,
                 outputs: bool = True, plots: bool = True) -> CampaignResult:
    """Run every case of a campaign, writing each result as it completes.

    Parameters
    ----------
    spec : CampaignSpec or path
    out_dir : path
        Results: ``cases/<id>.json`` (one per case), ``models/<id>.npz``, ``summary.json``,
        ``envelope.csv``, ``turbulence.csv``, ``models/family.json`` and plots.
    executor : optional
        None: this process, in campaign order.  A ``distributed.Client``: the cases are
        submitted to its cluster (a worker that dies has its cases rerun elsewhere by the
        scheduler).  Any ``concurrent.futures.Executor``: submitted to it.
    progress : bool
        Progress on stderr (:class:`flexbeam.io.progress.Progress`: a bar on a terminal, a line
        per tenth of the cases in a log).
    resume : bool
        Skip the cases whose result file exists with the same fingerprint.
    timeout_s : float, optional
        Give up waiting for the outstanding cases after so long (they are recorded as
        failed, not written, so a rerun computes them).
    on_result : callable, optional
        Called with each new result dict after it is written (e.g. to stop early).
    outputs, plots : bool
        Write the campaign outputs (summary, envelope, turbulence table, model family) and
        the plots (matplotlib) at the end.

    Returns
    -------
    CampaignResult
    """
    if not isinstance(spec, CampaignSpec):
        spec = load_campaign(spec)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    cases = spec.cases()
    res = CampaignResult(out_dir, [c.id for c in cases])
    todo = []
    for c in cases:
        r = read_result(out_dir, c) if resume else None
        if r is None:
            todo.append(c)
        else:
            res.completed.append(c.id)
            if r.get("status") != "ok":
                res.failed.append({"case": c.id, "reason": r.get("reason", "")})
    bar = Progress(len(cases), spec.name, unit="case", enabled=progress)
    bar.advance(len(cases) - len(todo), "resumed")

    def done(result: dict) -> None:
        _store(out_dir, result)
        res.completed.append(result["case"])
        res.computed.append(result["case"])
        if result["status"] != "ok":
            res.failed.append({"case": result["case"], "reason": result["reason"]})
        bar.advance(1, f"{result['case']}: {result['status']}")
        if on_result is not None:
            on_result(result)

    try:
        if executor is None:
            for c in todo:
                done(run_case(c))
        elif is_dask_client(executor):
            _run_dask(executor, todo, done, res, timeout_s)
        else:
            futs = {executor.submit(run_case, c): c for c in sorted(todo, key=expected_cost, reverse=True)}
            try:
                for f in cf.as_completed(futs, timeout=timeout_s):
                    exc = f.exception()
                    if exc is not None:
                        res.failed.append({"case": futs[f].id, "reason": f"{type(exc).__name__}: {exc}"})
                        continue
                    done(f.result())
            except cf.TimeoutError:
                for f, c in futs.items():
                    if not f.done():
                        f.cancel()
                        res.failed.append({"case": c.id, "reason": f"timed out after {timeout_s} s"})
    finally:
        bar.close()
        res.wall_time_s = time.perf_counter() - t0
        order = {cid: i for i, cid in enumerate(res.cases)}
        res.completed.sort(key=order.get)
        res.failed.sort(key=lambda f: order.get(f["case"], 0))
        if outputs:
            from .outputs import write_outputs

            write_outputs(spec, cases, res, plots=plots)
    return res


def _run_dask(client, todo: list, done, res: CampaignResult, timeout_s) -> None:
    """Submit every case to the cluster and handle them as they complete."""
    import distributed

    futs = {}
    for c in todo:
        # a unique key per case and submission; pure=False: never served from another key;
        # the long cases first (priority), so the campaign does not end waiting on one
        f = client.submit(run_case, c, key=f"flexbeam-case-{c.id}-{time.time_ns()}", pure=False,
                          priority=int(expected_cost(c)))
        futs[f] = c
    pending = set(futs)
    try:
        for f in distributed.as_completed(list(futs), timeout=timeout_s):
            pending.discard(f)
            c = futs.pop(f)  # and the result is released on the cluster once handled
            if f.status == "finished":
                done(f.result())
            else:  # the cluster gave up on it (e.g. KilledWorker after repeated deaths)
                exc = f.exception()
                res.failed.append({"case": c.id, "reason": f"{type(exc).__name__}: {exc}"})
    except TimeoutError:
        pass
    finally:
        for f in pending:
            res.failed.append({"case": futs[f].id, "reason": "not completed: the campaign was interrupted"
                               + ("" if timeout_s is None else f" or took longer than {timeout_s} s")})
            f.cancel()
