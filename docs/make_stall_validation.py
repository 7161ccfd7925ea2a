"""Evidence for docs/stall.md: the dynamic-stall model against oscillating NACA 0012 experiments.

Runs (about 30 s) and writes docs/figures/stall_validation.png and
docs/figures/stall_validation.json: the cl and cm loops of McAlister et al. (1982, NASA
TM-84245) frames 10221 (attached), 10208 (light stall) and 10022 (deep stall), as digitised
in tests/data/, against flexbeam's 2D section (flexbeam.aero.oscillating): the table alone and
with the Beddoes-Leishman type model, each with the tunnel's quasi-static table (the one the
tests use, tests/verification/test_dynamic_stall_experiments.py) and with the built-in
Sheldahl & Klimas NACA 0012 (Re = 2e6).

Usage::

    PYTHONPATH=$PWD OPENBLAS_NUM_THREADS=1 python docs/make_stall_validation.py
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests" / "verification"))
from flexbeam.aero.airfoils import naca0012_sk1981  # noqa: E402
from flexbeam.aero.stall import DynamicStall  # noqa: E402
from test_dynamic_stall_experiments import (FRAMES, loop_area, loop_rms, quasi_static_table,  # noqa: E402
                                            read_frame, run)

TITLES = {10221: "frame 10221: 5 + 5 sin, k = 0.099 (attached)",
          10208: "frame 10208: 10 + 4.9 sin, k = 0.099 (light stall)",
          10022: "frame 10022: 12 + 9.9 sin, k = 0.098 (deep stall)"}


def main():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tables = {"tunnel quasi-static table": quasi_static_table(), "built-in naca0012_sk1981_re2e6": naca0012_sk1981()}
    fig, ax = plt.subplots(2, 3, figsize=(15, 8.5))
    summary = {}
    for j, frame in enumerate(FRAMES):
        d = read_frame(frame)
        mean, amp, _ = FRAMES[frame]
        ax[0, j].plot(d["cl"][:, 0], d["cl"][:, 1], "ko", ms=3, label="McAlister et al. 1982")
        ax[1, j].plot(d["cm"][:, 0], d["cm"][:, 1], "ko", ms=3)
        summary[frame] = {"measured": {"Cl_max": float(d["cl"][:, 1].max()),
                                       "alpha_Cl_max_deg": float(d["cl"][np.argmax(d["cl"][:, 1]), 0]),
                                       "Cm_min": float(d["cm"][:, 1].min()),
                                       "Cl_loop_area": loop_area(d["cl"][:, 0], d["cl"][:, 1])}}
        for (tname, tab), color in zip(tables.items(), ("C0", "C1")):
            for stall, ls in ((None, ":"), (DynamicStall(), "-")):
                loop = run(frame, tab, stall)
                a = np.degrees(loop.alpha_rad)
                lab = f"{'dynamic stall' if stall else 'table alone'}, {tname}"
                ax[0, j].plot(a, loop.Cl, ls, color=color, label=lab)
                ax[1, j].plot(a, loop.Cm, ls, color=color)
                summary[frame][lab] = {"Cl_max": float(loop.Cl.max()), "alpha_Cl_max_deg": float(a[np.argmax(loop.Cl)]),
                                       "Cm_min": float(loop.Cm.min()), "Cl_rms": loop_rms(d["cl"], a, loop.Cl),
                                       "Cm_rms": loop_rms(d["cm"], a, loop.Cm), "Cl_loop_area": loop_area(a, loop.Cl)}
        for i in range(2):
            ax[i, j].set_xlim(mean - amp - 1, mean + amp + 1)
            ax[i, j].grid(alpha=0.3)
            ax[i, j].set_xlabel("alpha, deg")
        ax[0, j].set_title(TITLES[frame], fontsize=10)
        ax[0, j].set_ylabel("Cl")
        ax[1, j].set_ylabel("Cm (quarter chord)")
    ax[0, 0].legend(fontsize=7, loc="upper left")
    fig.suptitle("NACA 0012 pitching about the quarter chord, M = 0.3: measured loops against flexbeam's strip "
                 "model (Peters inflow, apparent mass) with and without dynamic stall", fontsize=11)
    fig.tight_layout()
    out = ROOT / "docs" / "figures"
    fig.savefig(out / "stall_validation.png", dpi=110)
    (out / "stall_validation.json").write_text(json.dumps(summary, indent=1) + "\n")
    for frame, rows in summary.items():
        print(frame)
        for k, v in rows.items():
            print(f"  {k:58s} " + " ".join(f"{kk}={vv:.3f}" for kk, vv in v.items()))


if __name__ == "__main__":
    main()
