"""The campaign outputs written from the case files: ``summary.json``, ``envelope.csv``,
``turbulence.csv``, ``validity.csv``, ``models/family.json`` and the plots."""
from __future__ import annotations

import csv
import json
import math
from pathlib import Path

from .run import _write_atomic, read_result


def _results(cases, out_dir) -> list[tuple]:
    """(case, result) of every case with a readable result of its own fingerprint."""
    out = []
    for c in cases:
        r = read_result(out_dir, c)
        if r is not None:
            out.append((c, r))
    return out


#: The case kinds whose loads enter the envelope: gusts and maneuvers.
ENVELOPE_KINDS = ("gust", "maneuver", "checked_pitch", "roll")
ENVELOPE_FIELDS = ["load", "unit", "max", "max_case", "max_kind", "max_t_s", "min", "min_case", "min_kind", "min_t_s"]


def envelope(results) -> list[dict]:
    """Per load, the largest and smallest value over the gust and maneuver cases and the cases
    giving them.

    Parameters
    ----------
    results : list of (Case, dict)

    Returns
    -------
    list of dict
        :data:`ENVELOPE_FIELDS`: ``load``, ``unit``, ``max``, ``max_case``, ``max_kind``,
        ``max_t_s``, ``min``, ``min_case``, ``min_kind``, ``min_t_s``.
    """
    env: dict = {}
    for c, r in results:
        if r.get("kind") not in ENVELOPE_KINDS or r.get("status") != "ok":
            continue
        for name, v in r.get("loads", {}).items():
            e = env.setdefault(name, {"load": name, "unit": v["unit"], "max": -math.inf, "max_case": "",
                                      "max_kind": "", "max_t_s": 0.0, "min": math.inf, "min_case": "",
                                      "min_kind": "", "min_t_s": 0.0})
            if v["max"] > e["max"]:
                e.update(max=v["max"], max_case=c.id, max_kind=c.kind, max_t_s=v["t_max_s"])
            if v["min"] < e["min"]:
                e.update(min=v["min"], min_case=c.id, min_kind=c.kind, min_t_s=v["t_min_s"])
    return list(env.values())


def turbulence_rows(results) -> list[dict]:
    """One row per condition, spectrum and load: A-bar (load RMS per m/s of gust RMS) and N0;
    Monte Carlo rows carry their expected relative standard error."""
    rows, linear = [], {}
    for c, r in results:
        if r.get("kind") == "linear" and r.get("status") == "ok" and "turbulence" in r:
            linear[(c.mass_case, c.condition)] = r
            for kind, loads in r["turbulence"].items():
                if kind == "n_frequencies":
                    continue
                for name, v in loads.items():
                    rows.append({"case": c.id, "mass_case": c.mass_case, **c.condition.to_json(),
                                 "method": kind, "load": name, "unit": v["unit"], "A_bar": v["A_bar"],
                                 "N0_Hz": v["N0_Hz"], "rel_std_error": ""})
    for c, r in results:
        if r.get("kind") == "montecarlo" and r.get("status") == "ok":
            lin = linear.get((c.mass_case, c.condition))
            for name, v in r["loads"].items():
                err = ""
                if lin is not None and "dryden" in lin["turbulence"]:
                    err = lin["turbulence"]["dryden"][name]["rms_rel_error_sqrt_s"] / math.sqrt(r["record_s"])
                rows.append({"case": c.id, "mass_case": c.mass_case, **c.condition.to_json(),
                             "method": "dryden_monte_carlo", "load": name, "unit": v["unit"], "A_bar": v["A_bar"],
                             "N0_Hz": "", "rel_std_error": err})
    return rows


def model_family(results, out_dir) -> dict:
    """The saved linear models per mass case, and whether they agree: their signals (inputs and
    outputs), their descriptor states (flexbeam's unknowns: the same for every condition of a
    mass case, the form to interpolate for gain scheduling) and their explicit state-space
    states (chosen per model among those unknowns, so they may differ)."""
    import numpy as np

    fam: dict = {}
    for c, r in results:
        if r.get("kind") != "linear" or r.get("status") != "ok" or "file" not in r.get("linear_model", {}):
            continue
        lm = r["linear_model"]
        with np.load(Path(out_dir) / lm["file"], allow_pickle=False) as z:
            desc = [str(v) for v in z["state_names"]]
        f = fam.setdefault(c.mass_case, {"models": [], "input_names": lm["input_names"],
                                         "output_names": lm["output_names"], "same_signals": True,
                                         "same_descriptor_states": True, "same_explicit_states": True,
                                         "_desc": desc, "_expl": lm["state_names"]})
        f["models"].append({"file": lm["file"], **c.condition.to_json(), "n_states": lm["n_states"],
                            "stable": r["stable"]})
        f["same_signals"] &= lm["input_names"] == f["input_names"] and lm["output_names"] == f["output_names"]
        f["same_descriptor_states"] &= desc == f["_desc"]
        f["same_explicit_states"] &= lm["state_names"] == f["_expl"]
    for f in fam.values():
        f["n_descriptor_states"] = len(f.pop("_desc"))
        del f["_expl"]
    return fam


VALIDITY_FIELDS = ["case", "kind", "surface", "max_abs_alpha_rad", "low_rad", "high_rad", "first_outside_s",
                   "max_abs_sideslip_rad", "sideslip_first_outside_s", "left_range"]


def validity_rows(results) -> list[dict]:
    """One row per time-domain case and surface: the largest |alpha|, the range its model
    describes, when a strip first left it (empty: never), the case's largest |sideslip| and
    when it passed the limit, and ``left_range`` (either happened).

    Parameters
    ----------
    results : list of (Case, dict)

    Returns
    -------
    list of dict
        Keys :data:`VALIDITY_FIELDS`.
    """
    rows = []
    for c, r in results:
        v = r.get("validity")
        if r.get("status") != "ok" or not v:
            continue
        for name, s in v["surfaces"].items():
            rows.append({"case": c.id, "kind": c.kind, "surface": name, "max_abs_alpha_rad": s["max_abs_alpha_rad"],
                         "low_rad": s["low_rad"], "high_rad": s["high_rad"], "first_outside_s": s["first_outside_s"],
                         "max_abs_sideslip_rad": v["max_abs_sideslip_rad"],
                         "sideslip_first_outside_s": v["sideslip_first_outside_s"], "left_range": not v["ok"]})
    return rows


def _csv(path: Path, rows: list[dict], fields: list[str]) -> None:
    import io

    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=fields, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in r.items()})
    _write_atomic(path, buf.getvalue().encode("utf-8"))


def write_outputs(spec, cases, res, plots: bool = True) -> None:
    """Write ``summary.json`` (with ``left_range``: the cases that left their aerodynamic model's
    range), ``envelope.csv``, ``turbulence.csv``, ``validity.csv``, ``models/family.json`` and
    (``plots``, matplotlib installed) the envelope and correlated-loads plots into
    ``res.out_dir``."""
    out = Path(res.out_dir)
    summary = res.summary()
    summary["name"] = spec.name
    summary["computed_now"] = len(res.computed)
    summary["warnings"] = [{"case": c.id, "warning": w} for c, r in _results(cases, out) for w in r.get("warnings", [])]
    res.warnings = list(summary["warnings"])
    summary["wall_time_s"] = res.wall_time_s
    results = _results(cases, out)
    val = validity_rows(results)
    # the cases whose aerodynamics left the range of their model (their loads there are not a section's)
    summary["left_range"] = sorted({row["case"] for row in val if row["left_range"]})
    _write_atomic(out / "summary.json", json.dumps(summary, indent=1).encode("utf-8"))
    if val:
        _csv(out / "validity.csv", val, VALIDITY_FIELDS)
    env = envelope(results)
    if env:
        _csv(out / "envelope.csv", env, ENVELOPE_FIELDS)
    turb = turbulence_rows(results)
    if turb:
        _csv(out / "turbulence.csv", turb, list(turb[0]))
    fam = model_family(results, out)
    if fam:
        _write_atomic(out / "models" / "family.json", json.dumps(fam, indent=1).encode("utf-8"))
    if plots and env:
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            return
        from .plots import plot_correlated, plot_envelope, plot_maneuvers

        title = f"{spec.name} ({spec.description})" if spec.description else spec.name
        gusts = [(c, r) for c, r in results if r.get("kind") == "gust"]
        if any(r.get("status") == "ok" for _, r in gusts):
            plot_envelope(gusts, out / "envelope.png", title=title)
            plot_correlated(gusts, envelope(gusts), out / "correlated_loads.png", title=title)
        if any(r.get("kind") in ("maneuver", "checked_pitch", "roll") and r.get("status") == "ok" for _, r in results):
            plot_maneuvers(results, out / "maneuver_envelope.png", title=title)
