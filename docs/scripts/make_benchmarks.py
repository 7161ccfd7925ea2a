"""The site's benchmarks page, generated from benchmarks/run.py's JSON (never typed by hand).

Two steps, so that the site's build runs no benchmark::

    python docs/scripts/make_benchmarks.py --run targets flutter cosim   # measure: docs/benchmarks.json
    python docs/scripts/make_benchmarks.py                               # render:  docs/benchmarks.md

``--run`` calls ``benchmarks/run.py --<part>-only --json`` for each part named (``targets``,
``flutter``, ``cosim``, ``campaign``; ``all`` is the whole run without a ``--*-only`` flag) and
stores each part's figures with when, where and under what load they were measured (UTC date, the
commit, the machine, the 1-minute load average before and after); parts not named keep their
stored measurement.  Rendering turns the stored JSON into ``docs/benchmarks.md``;
tests/unit/test_benchmarks_page.py checks that the committed page is that rendering.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
JSON_PATH = ROOT / "docs" / "benchmarks.json"
PAGE_PATH = ROOT / "docs" / "benchmarks.md"
PARTS = {"targets": "--targets-only", "flutter": "--flutter-only", "cosim": "--cosim-only",
         "campaign": "--campaign-only", "all": None}

# What each part measures, and what its keys mean (units in the key's suffix: _ms, _s, ...).  A key
# without an entry is shown by its name.
TITLES = {
    "targets": ("The public calls (`--targets-only`)",
                "The wall time the user waits for, median of repeated calls after a warm-up: the flying "
                "wing (603 unknowns) and the HALE wing for flutter.  The target column is for an idle "
                "machine."),
    "flutter": ("Flutter sweeps (`--flutter-only`)",
                "The HALE wing's 26-speed sweep with the followed set from the wing's modes, with every "
                "root at every speed, its 675-unknown 20-element version over 81 speeds, and the Goland "
                "wing's 17 speeds ([](flutter_tracking.md))."),
    "cosim": ("Co-simulation over the FMU (`--cosim-only`)",
              "The gust scenario `examples/scenarios/flying_wing_gust.toml`, per 0.1 s macro step, against "
              "the FMU alone fed the inputs the master set (the recorded ones, replayed: the same FMU work, "
              "so the ratio is the master's own cost: JSBSim, coupler, recording, the rollback state), and "
              "against the FMU left at trim with its inputs held.  CPU times are of the stepping thread, "
              "which a loaded machine does not inflate."),
    "campaign": ("Loads campaign on Dask (`--campaign-only`)",
                 "A 40-case gust campaign of the flying wing on a Dask `LocalCluster` of one and of two "
                 "worker processes, and in-process ([](campaigns.md))."),
    "all": ("The whole run", "`benchmarks/run.py --json` without a part flag."),
}
KEYS = {
    "simulate_real_time_factor": "`simulate()` 60 s from trim, every output every step: simulated over wall time",
    "simulate_own_clock": "the same history's own clock (`TimeHistory.real_time_factor`, the march alone)",
    "trim_ms": "`trim(aircraft)`, the same aircraft object again, ms",
    "trim_fresh_aircraft_ms": "`trim(aircraft)` of an aircraft object used for the first time (with its set-up), ms",
    "linearize_ms": "`linearize(aircraft, trim)` to an explicit state space, ms",
    "trim_stability_ms": "`stability(aircraft, trim(aircraft))`, ms",
    "flutter_hale_26_s": "`flutter(hale, 26 speeds)`, s",
    "flutter_26_speeds_s": "HALE wing, 26 speeds, first call, s",
    "flutter_hale_s": "HALE wing, 26 speeds, median, s",
    "flutter_hale_full_s": "the same with every root at every speed (`method=\"full\"`), s",
    "flutter_goland_s": "Goland wing, 17 speeds, window from its modes, s",
    "flutter_goland_60_s": "the same with the fixed 60 1/s window of earlier releases (misses its flutter), s",
    "flutter_675_s": "the HALE wing with 20 elements, 81 speeds, s",
    "flutter_675_unknowns": "its unknowns",
    "flutter_675_speed_m_s": "its flutter speed, m/s",
    "ratio": "co-simulation over the FMU fed the same inputs, wall time (target <= 1.2)",
    "ratio_cpu": "co-simulation over the FMU fed the same inputs, CPU time",
    "ratio_held_inputs": "co-simulation over the FMU left at trim with its inputs held, wall time",
    "ratio_held_inputs_cpu": "co-simulation over the FMU left at trim with its inputs held, CPU time",
    "cosim_step_s": "co-simulation, wall time per macro step, s",
    "fmu_step_s": "the FMU fed the same inputs, wall time per macro step, s",
    "fmu_held_step_s": "the FMU with its inputs held, wall time per macro step, s",
    "cosim_cpu_step_s": "co-simulation, CPU time per macro step, s",
    "fmu_cpu_step_s": "the FMU fed the same inputs, CPU time per macro step, s",
    "fmu_held_cpu_step_s": "the FMU with its inputs held, CPU time per macro step, s",
    "n_steps": "macro steps timed",
    "repeats": "repeats (the median is shown)",
}


def _machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} cores, {platform.system()} {platform.release()}, Python {platform.python_version()}"


def _commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True,
                              text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def measure(part: str) -> dict:
    """Run one part of benchmarks/run.py and return its figures with their circumstances.

    Parameters
    ----------
    part : str
        A key of :data:`PARTS`.

    Returns
    -------
    dict
        ``{"figures": ..., "date_utc", "commit", "machine", "load_average_1min": [before, after],
        "openblas_num_threads"}``.
    """
    cmd = [sys.executable, str(ROOT / "benchmarks" / "run.py"), "--json"]
    if PARTS[part]:
        cmd.append(PARTS[part])
    load0 = os.getloadavg()[0]
    out = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=True).stdout
    figures = json.loads(out.strip().splitlines()[-1])
    if PARTS[part]:
        (figures,) = figures.values()     # {"targets": {...}}: the part's own dict
    return {"figures": figures, "date_utc": time.strftime("%Y-%m-%d %H:%M", time.gmtime()),
            "commit": _commit(), "machine": _machine(),
            "load_average_1min": [round(load0, 2), round(os.getloadavg()[0], 2)],
            "openblas_num_threads": os.environ.get("OPENBLAS_NUM_THREADS", "unset")}


def _rows(figures: dict, prefix: str = ""):
    """(key, value) pairs of a nested figures dict, nested keys joined by '.'."""
    for key, value in figures.items():
        if isinstance(value, dict):
            yield from _rows(value, f"{prefix}{key}.")
        else:
            yield prefix + key, value


def _value(value) -> str:
    if isinstance(value, list):
        return " / ".join(_value(v) for v in value)
    if value is None:
        return "not measured (extra not installed)"
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def render(data: dict) -> str:
    """The Markdown page for the stored measurements.

    Parameters
    ----------
    data : dict
        ``{part: measure(part)}`` as stored in docs/benchmarks.json.

    Returns
    -------
    str
        The page's text.
    """
    lines = ["# Benchmarks", "",
             "<!-- generated by docs/scripts/make_benchmarks.py from docs/benchmarks.json: do not edit -->", "",
             "Measured by `benchmarks/run.py` (`python benchmarks/run.py --help` lists its parts) and turned "
             "into this page by `docs/scripts/make_benchmarks.py`; each part says when, on which commit and "
             "machine and at what load average it was measured.  The machine is shared: a load average "
             "above its core count means other work ran beside the benchmark, and wall times then "
             "stretch by about that factor (CPU times do not).", ""]
    for part in PARTS:
        if part not in data:
            continue
        m = data[part]
        title, what = TITLES[part]
        figures = dict(m["figures"])
        targets = figures.pop("targets", {}) if part == "targets" else {}
        load = figures.pop("load_average_1min", None)
        lines += [f"## {title}", "", what, "",
                  f"Measured {m['date_utc']} UTC on commit `{m['commit']}`, {m['machine']}; load average "
                  f"(1 min) {_value(m['load_average_1min'])} before / after"
                  + (f" ({_value(load)} inside the run)" if load not in (None, m["load_average_1min"]) else "")
                  + f"; `OPENBLAS_NUM_THREADS={m['openblas_num_threads']}`.", ""]
        lines += ["| figure | measured | target |" if targets else "| figure | measured |",
                  "|---|---|---|" if targets else "|---|---|"]
        known = [k for k in KEYS if k in figures]          # the table's order, then the rest
        figures = {**{k: figures[k] for k in known}, **{k: v for k, v in figures.items() if k not in known}}
        for key, value in _rows(figures):
            name = f"{KEYS[key]} (`{key}`)" if key in KEYS else f"`{key}`"
            row = f"| {name} | {_value(value)} |"
            if targets:
                row += f" {targets.get(key, '')} |"
            lines.append(row)
        lines.append("")
    missing = [p for p in PARTS if p not in data]
    if missing:
        lines += ["## Not measured here", "",
                  "Not in the stored measurement (they take both cores for minutes, which a shared machine "
                  "cannot give): " + ", ".join(f"`{p}` (`python benchmarks/run.py --json"
                                              + (f" {PARTS[p]}`)" if PARTS[p] else "`)") for p in missing)
                  + ".  `python docs/scripts/make_benchmarks.py --run " + " ".join(missing)
                  + "` measures and adds them.", ""]
    return "\n".join(lines)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--run", nargs="+", choices=sorted(PARTS), default=[],
                   help="parts of benchmarks/run.py to measure now (default: none, render the stored JSON)")
    args = p.parse_args()
    data = json.loads(JSON_PATH.read_text()) if JSON_PATH.exists() else {}
    for part in args.run:
        print(f"measuring {part} ...", file=sys.stderr, flush=True)
        data[part] = measure(part)
        JSON_PATH.write_text(json.dumps(data, indent=1) + "\n")
    PAGE_PATH.write_text(render(data))
    print(f"wrote {PAGE_PATH.relative_to(ROOT)}", file=sys.stderr)


if __name__ == "__main__":
    main()
