"""Issue 16's long severe-turbulence runs with stall data, and their figures (docs/stall.md section 4).

Runs, with the co-simulation (JSBSim MIL-F-8785C turbulence, severity 5, seed 1, at 20 km) and
the native FMU of ``examples/flying_wing_stall.toml`` (NACA 0015 tables over -180..180 deg;
static, except the ``dynamic`` run):

``open``   examples/scenarios/flying_wing_turbulence_stall.toml: open loop;
``lqg``    examples/scenarios/flying_wing_lqg_turbulence_stall.toml: the LQG controller;
``dynamic`` examples/scenarios/flying_wing_turbulence_dynamic_stall.toml: open loop with the
           Beddoes-Leishman dynamic-stall model on the wing (``examples/flying_wing_dynamic_stall.toml``);
``linear`` (``--baseline``) flying_wing_turbulence.toml as issue 16 ran it (the seed's linear
           lift), for comparison.

Each run writes ``<out>/long_turbulence_<name>.png`` (sideslip, roll, airspeed, altitude, the
largest angle of attack per surface with its range and the table's stall angle, tip deflection,
and the validity flags against time), the recording as CSV into ``--csv-dir`` (not kept in the
repository) and its key figures into ``<out>/long_turbulence_<name>.json``: max |alpha|, max
|sideslip|, minimum altitude, when the ranges were left, wall time and the process's resident
memory sampled every 10 s, with the growth a recorder alone shows for as many rows (a run keeps
every row until its end).  Run one scenario per process for a clean memory baseline.

Usage (from the repository root; each 30-minute run takes minutes)::

    for r in open lqg dynamic linear; do
        PYTHONPATH=$PWD OPENBLAS_NUM_THREADS=1 nice python docs/scripts/long_turbulence.py $r \\
            [--duration 1800] [--out docs/figures] [--csv-dir /tmp/long_turbulence]
    done
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import threading
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from cosim.master import run  # noqa: E402
from cosim.scenario import load_scenario  # noqa: E402
from flexbeam.timedomain.validity import SIDESLIP_LIMIT_RAD  # noqa: E402

SCENARIOS = ROOT / "examples" / "scenarios"
RUNS = {"open": SCENARIOS / "flying_wing_turbulence_stall.toml",
        "lqg": SCENARIOS / "flying_wing_lqg_turbulence_stall.toml",
        "dynamic": SCENARIOS / "flying_wing_turbulence_dynamic_stall.toml",
        "linear": SCENARIOS / "flying_wing_turbulence.toml"}


def rss_mb() -> float:
    """Resident memory of this process, MB (Linux /proc; NaN elsewhere)."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 1e6
    except OSError:
        return float("nan")


class MemorySampler(threading.Thread):
    """Samples :func:`rss_mb` every ``every_s`` seconds while a run goes."""

    def __init__(self, every_s: float = 10.0):
        super().__init__(daemon=True)
        self.every_s, self.samples, self._halt = every_s, [], threading.Event()
        self.t0 = time.perf_counter()

    def run(self):
        while not self._halt.is_set():
            self.samples.append((time.perf_counter() - self.t0, rss_mb()))
            self._halt.wait(self.every_s)

    def stop(self):
        self._halt.set()
        self.join()
        self.samples.append((time.perf_counter() - self.t0, rss_mb()))


def recorder_growth_mb(rec) -> float:
    """Memory a :class:`cosim.recording.Recorder` alone takes for as many rows as ``rec``, MB
    (traced Python and numpy allocations): the co-simulation keeps every row until the end, the
    growth a run is expected to show."""
    import tracemalloc

    from cosim.recording import Recorder

    ins = [k for k in rec.inputs if k != "throttle" and not k.startswith("setpoint:")]
    sps = [k[len("setpoint:"):] for k in rec.inputs if k.startswith("setpoint:")]
    y, u, sp = np.zeros(len(rec.outputs)), {k: 0.0 for k in ins}, {k: 0.0 for k in sps}
    tracemalloc.start()
    r = Recorder(list(rec.outputs), ins, sps)
    for k in range(len(rec.time_s)):
        r.add(float(k), y + k, {n: v + k for n, v in u.items()}, float(k), float(k), sp or None)
    grown = tracemalloc.get_traced_memory()[0] / 1e6
    tracemalloc.stop()
    del r
    return grown


def table_stall(aircraft_file) -> dict:
    """Per surface, the angle of its table's maximum lift near zero lift (the static stall), rad
    (None without a table)."""
    import flexbeam
    from flexbeam.timedomain.validity import surface_names

    ac = flexbeam.load_aircraft(aircraft_file)
    afs = [s.airfoil for s in ac.aero.surfaces] + [r.airfoil for r in ac.aero.rigid_surfaces]
    return {n: (float(af.alpha_stall) if af.table is not None else None) for n, af in zip(surface_names(ac), afs)}


def key_figures(rec, stall: dict, wall_s: float, mem: list) -> dict:
    """The run's figures for docs/stall.md."""
    t = rec.time_s
    alphas = {k[len("max_alpha_"):-len("_rad")]: rec.outputs[k] for k in rec.outputs if k.startswith("max_alpha_")}
    beta = rec.outputs["beta_rad"]
    out = {"status": rec.status, "message": rec.message, "t_end_s": float(t[-1]),
           "wall_time_s": wall_s, "stepping_wall_time_s": rec.stepping_wall_time_s,
           "real_time_factor": float(t[-1] / rec.stepping_wall_time_s) if rec.stepping_wall_time_s else None,
           "max_abs_sideslip_rad": float(np.nanmax(np.abs(beta))),
           "sideslip_first_beyond_limit_s": _first(t, np.abs(beta) > SIDESLIP_LIMIT_RAD),
           "sideslip_first_beyond_1_rad_s": _first(t, np.abs(beta) > 1.0),
           "min_altitude_m": float(np.nanmin(rec.altitude_m)), "max_altitude_m": float(np.nanmax(rec.altitude_m)),
           "airspeed_range_m_s": [float(np.nanmin(rec.airspeed_m_s)), float(np.nanmax(rec.airspeed_m_s))],
           "max_abs_roll_rad": float(np.nanmax(np.abs(rec.outputs["roll_rad"]))),
           "max_abs_tip_dz_m": float(np.nanmax(np.abs(rec.tip_dz_wing_m))),
           "sideslip_std_first_100_s_rad": float(np.std(beta[t <= 100.0])),
           "surfaces": {}, "validity": rec.validity.to_json() if rec.validity is not None else None,
           "fmu_log": list(rec.validity_log),
           "rss_mb": {"first": mem[0][1], "min": min(m for _, m in mem), "max": max(m for _, m in mem),
                      "last": mem[-1][1], "samples": len(mem),
                      "series_wall_s_mb": [[round(w, 1), round(m, 1)] for w, m in mem],
                      "recorder_rows_mb": recorder_growth_mb(rec)}}
    for name, a in alphas.items():
        s = stall.get(name)
        out["surfaces"][name] = {"max_abs_alpha_rad": float(np.nanmax(np.abs(a))), "table_stall_rad": s,
                                 "first_beyond_table_stall_s": _first(t, np.abs(a) > s) if s else None,
                                 "time_beyond_table_stall_fraction": float(np.mean(np.abs(a) > s)) if s else None}
    return out


def _first(t, mask):
    k = np.nonzero(mask)[0]
    return float(t[k[0]]) if len(k) else None


def plot(rec, fig_path: Path, title: str, stall: dict) -> None:
    """Sideslip, roll, airspeed, altitude, max alpha per surface, tip deflection and the validity
    flags against time."""
    from matplotlib.figure import Figure

    t = rec.time_s
    fig = Figure(figsize=(8, 13))
    ax = fig.subplots(7, 1, sharex=True)
    beta = rec.outputs["beta_rad"]
    ax[0].plot(t, beta, lw=0.5)
    for b in (SIDESLIP_LIMIT_RAD, -SIDESLIP_LIMIT_RAD):
        ax[0].axhline(b, color="r", ls="--", lw=0.7)
    ax[0].set_ylabel("sideslip (rad)")
    ax[1].plot(t, rec.outputs["roll_rad"], lw=0.5)
    ax[1].set_ylabel("roll (rad)")
    ax[2].plot(t, rec.airspeed_m_s, lw=0.5)
    ax[2].set_ylabel("airspeed (m/s)")
    ax[3].plot(t, rec.altitude_m / 1000.0, lw=0.8)
    ax[3].set_ylabel("altitude (km)")
    names = [k for k in rec.outputs if k.startswith("max_alpha_")]
    for k in names:
        ax[4].plot(t, rec.outputs[k], lw=0.5, label=k)
        n = k[len("max_alpha_"):-len("_rad")]
        s = stall.get(n)
        if s:
            for b in (s, -s):
                ax[4].axhline(b, color="k", ls=":", lw=0.7)
        v = rec.validity.surfaces.get(n) if rec.validity is not None else None
        if v is not None:
            for b in (v.low_rad, v.high_rad):
                if np.isfinite(b):
                    ax[4].axhline(b, color="r", ls="--", lw=0.7)
    ax[4].set_ylabel("max alpha (rad)")
    ax[4].legend(fontsize=7, loc="upper left")
    ax[5].plot(t, rec.tip_dz_wing_m, lw=0.5)
    ax[5].set_ylabel("tip dz (m)")
    # validity flags: 1 where the quantity is outside what the model describes
    flags = {"|beta| > 20 deg": np.abs(beta) > SIDESLIP_LIMIT_RAD}
    for k in names:
        n = k[len("max_alpha_"):-len("_rad")]
        v = rec.validity.surfaces.get(n) if rec.validity is not None else None
        a = rec.outputs[k]
        if v is not None:
            flags[f"{n}: outside data range"] = (a < v.low_rad) | (a > v.high_rad)
        if stall.get(n):
            flags[f"{n}: |alpha| > table stall"] = np.abs(a) > stall[n]
    for j, (lab, f) in enumerate(flags.items()):
        ax[6].fill_between(t, j, j + 0.8 * f, step="post", lw=0, label=lab)
    ax[6].set_yticks([j + 0.4 for j in range(len(flags))])
    ax[6].set_yticklabels(list(flags), fontsize=7)
    ax[6].set_ylabel("validity flags")
    ax[6].set_xlabel("time (s)")
    for a in ax:
        a.grid(True, alpha=0.3)
    ax[0].set_title(title, fontsize=9)
    fig.tight_layout()
    fig_path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(fig_path, dpi=90)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("runs", nargs="*", default=["open", "lqg"], choices=sorted(RUNS))
    p.add_argument("--duration", type=float, default=1800.0, help="simulated time per run, s")
    p.add_argument("--baseline", action="store_true", help="also run the linear-lift case of issue 16")
    p.add_argument("--out", default=str(ROOT / "docs" / "figures"), help="figures and key figures")
    p.add_argument("--csv-dir", default="/tmp/long_turbulence", help="recordings (CSV)")
    args = p.parse_args(argv)
    runs = list(dict.fromkeys(args.runs + (["linear"] if args.baseline else [])))
    out, csv_dir = Path(args.out), Path(args.csv_dir)
    csv_dir.mkdir(parents=True, exist_ok=True)
    for name in runs:
        sc = load_scenario(RUNS[name])
        sc = dataclasses.replace(sc, duration_s=args.duration)
        stall = table_stall(sc.aircraft)
        mem = MemorySampler()
        mem.start()
        t0 = time.perf_counter()
        rec = run(sc, out=csv_dir / f"long_turbulence_{name}.csv", progress=False)
        wall = time.perf_counter() - t0
        mem.stop()
        fig = key_figures(rec, stall, wall, mem.samples)
        fig["scenario"] = str(RUNS[name].relative_to(ROOT))
        fig["duration_s"] = args.duration
        tag = f"long_turbulence_{name}" + ("" if args.duration == 1800.0 else f"_{args.duration:g}s")
        (out / f"{tag}.json").write_text(json.dumps(fig, indent=1))
        plot(rec, out / f"{tag}.png", f"{RUNS[name].name}, {args.duration:g} s: {rec.status}"
             + (f" ({rec.message[:80]})" if rec.message else ""), stall)
        print(f"{name}: {rec.status} to t = {fig['t_end_s']:.6g} s in {wall:.0f} s; max |beta| "
              f"{fig['max_abs_sideslip_rad']:.3g} rad, min altitude {fig['min_altitude_m']:.0f} m, "
              f"memory {fig['rss_mb']['first']:.0f}..{fig['rss_mb']['max']:.0f} MB", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
