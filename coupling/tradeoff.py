"""`bfsim tradeoff CASE.toml`: the same scene along a fidelity ladder, each rung's cost and error.

A rung is the case with a few keys set (dotted paths, as in sweeps).  The default ladder
(issue 6): the profile model; the DEM with coarse-graining 4, 3, 2 (and 1 with
``--with-cg1``); periodic sectors of 30°, 90° and 360°; Young's modulus softened to 1e7,
1e8 Pa and the materials' own.  The DEM rungs vary one control at a time from the
reference rung: coarse-graining 2, 360°, the materials' own modulus (the finest
affordable by default; ``--ladder FILE`` gives another ladder and reference).  Every rung
runs as a normal `bfsim run` into ``OUT/rungs/<name>`` (resumable: a finished rung is not
rerun).

Errors of a rung against the reference, from the last cycle of `summary.json`:

* stock line: max and RMS over the radial stations of the final surface height [m], and
  the max over the stations outside a DEM sector's filled axis region
  (``stockline_outside_max_m``; the same as the max where neither run has one; shown, not
  used by the recommendation);
* Lo/Lc(r): RMS over the stations where both have a value [-];
* centre flow index [-] and pressure drop [Pa] (when the case solves the gas);
* the ore mass fraction M_ore/(M_ore + M_coke) in the radial divisions of the last dump
  (RMS), when the case reports divisions (``output.division_width_m``; seed 002's O/C in a
  bounded form), and d_norm in the same divisions (RMS weighted by the reference's ore mass
  per division, ``d_norm_divisions_rms``: seed 002's other measure, the radial size trend);

and its wall time (the sum of its dumps' wall times) and the CPU seconds of the process
that ran it (``time.process_time``; on a shared machine the fairer cost).  Output: ``tradeoff.csv``, ``tradeoff.md`` (the table and the
recommendation: the cheapest rung whose stock-line max error is within ``--tolerance-m``
and whose Lo/Lc RMS error is within ``--tolerance-lolc``), ``pareto.png`` (error against
wall time).  A rung that fails is recorded with its error and the others go on.
"""

from __future__ import annotations

import csv
import json
import math
import shutil
import time
import tomllib
from pathlib import Path

import numpy as np

from cases import CaseError, loads_case

from .atomic import atomic_write
from .from_run import anchored
from .sweep import apply
from .tomlwrite import dumps


def default_ladder(with_cg1: bool = False) -> tuple[list[dict], str]:
    ref = {"model.charging": "dem", "dem.coarse_grain": 2.0, "dem.sector_deg": 360.0, "dem.youngs_modulus_pa": None}
    rungs = [{"name": "profile", "set": {"model.charging": "profile"}}]
    for cg in ([1.0] if with_cg1 else []) + [2.0, 3.0, 4.0]:
        rungs.append({"name": f"dem-cg{cg:g}", "set": dict(ref, **{"dem.coarse_grain": cg})})
    for sec in (90.0, 30.0):
        rungs.append({"name": f"dem-sector{sec:g}", "set": dict(ref, **{"dem.sector_deg": sec})})
    for e in (1e8, 1e7):
        rungs.append({"name": f"dem-E{e:.0e}", "set": dict(ref, **{"dem.youngs_modulus_pa": e})})
    return rungs, ("dem-cg1" if with_cg1 else "dem-cg2")


def load_ladder(path: Path) -> tuple[list[dict], str]:
    """A ladder file: reference = "name"; [[rung]] name = "...", set = { "dotted.key" = value }
    [, noise = true: the reference's fidelity with another seed, its errors the noise floor]."""
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8-sig"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise CaseError(f"cannot read the ladder: {exc}", file=str(path)) from None
    rungs = raw.get("rung")
    if not isinstance(rungs, list) or not rungs:
        raise CaseError("needs at least one [[rung]] with name and set", file=str(path), key="rung")
    names = []
    for k, r in enumerate(rungs):
        if not isinstance(r.get("name"), str) or not isinstance(r.get("set", {}), dict):
            raise CaseError("each rung needs name = \"...\" and set = { ... }", file=str(path), key=f"rung[{k + 1}]")
        if not isinstance(r.get("noise", False), bool):
            raise CaseError("noise must be true or false", file=str(path), key=f"rung[{k + 1}].noise",
                            value=r.get("noise"))
        names.append(r["name"])
    if len(set(names)) != len(names):
        raise CaseError(f"rung names must be unique, got {names}", file=str(path), key="rung")
    ref = raw.get("reference", names[-1])
    if ref not in names:
        raise CaseError(f"is not one of the rungs {names}", file=str(path), key="reference", value=ref)
    return [{"name": r["name"], "set": dict(r.get("set", {})), "noise": r.get("noise", False)} for r in rungs], ref


def with_keys(base_text: str, base_path: str, settings: dict) -> str:
    """The case text with each dotted key of `settings` set as given (None: removed, so the
    schema default applies), checked before any work."""
    raw = tomllib.loads(base_text)
    for key, value in settings.items():
        if value is None:
            node = raw
            parts = key.split(".")
            for p in parts[:-1]:
                node = node.setdefault(p, {})
            node.pop(parts[-1], None)
        else:
            raw.setdefault(key.split(".")[0], {})
            apply(raw, key, "set", value)
    text = dumps(raw)
    loads_case(text, base_path)   # refuse a bad setting before any work
    return text


def rung_text(base_text: str, base_path: str, settings: dict) -> str:
    """A rung's case text: `with_keys`, with the ladder's rule that a rung's dem.coarse_grain
    is the factor for every material (the materials' own factors are removed, unless the rung
    sets one itself)."""
    if "dem.coarse_grain" in settings:
        own = {f"materials.{name}.coarse_grain": None
               for name, m in tomllib.loads(base_text).get("materials", {}).items() if "coarse_grain" in m}
        settings = {**own, **settings}
    return with_keys(base_text, base_path, settings)


def _last(summary: dict) -> dict:
    return summary["cycles"][-1] if summary["cycles"] else {}


def _surface(summary: dict) -> np.ndarray:
    return np.asarray(summary["dumps"][-1]["surface"]["z_m"], float)


def _measured(summary: dict, ref: dict) -> np.ndarray:
    """The stations where both surfaces are the parcels' own: outside a DEM sector's pole,
    inside which z(r) is a copy of the bin outside it (`surface.filled_below_m`; runs before
    that key, and the profile path, have none)."""
    r = ref["dumps"][-1]["surface"].get("radii_m")
    if r is None:
        return np.ones(len(_surface(ref)), bool)
    return np.asarray(r, float) >= max(s["dumps"][-1]["surface"].get("filled_below_m", 0.0) for s in (summary, ref))


def errors(summary: dict, ref: dict) -> dict:
    """A rung's errors against the reference.  ``stockline_outside_max_m`` is the stock-line
    error over the stations outside either run's filled axis region (`_measured`): a sector
    cannot see a funnel narrower than its pole (docs/tradeoff.md, "The sector rungs again")."""
    dz = _surface(summary) - _surface(ref)
    a, b = _last(summary).get("lo_lc", []), _last(ref).get("lo_lc", [])
    both = [(x, y) for x, y in zip(a, b) if x is not None and y is not None]
    seen = _measured(summary, ref)
    out = {"stockline_max_m": float(np.max(np.abs(dz))), "stockline_rms_m": float(np.sqrt(np.mean(dz**2))),
           "stockline_outside_max_m": float(np.max(np.abs(dz[seen]))) if seen.any() else math.nan,
           "lo_lc_rms": float(np.sqrt(np.mean([(x - y) ** 2 for x, y in both]))) if both else math.nan}
    for k in ("centre_flow_index", "pressure_drop_pa"):
        x, y = _last(summary).get(k), _last(ref).get(k)
        out[f"{k}_abs"] = abs(x - y) if x is not None and y is not None else math.nan
    a, b = _ore_fraction(summary["dumps"][-1]), _ore_fraction(ref["dumps"][-1])
    both = [(x, y) for x, y in zip(a, b) if x is not None and y is not None]
    out["ore_fraction_divisions_rms"] = float(np.sqrt(np.mean([(x - y) ** 2 for x, y in both]))) if both else math.nan
    out["d_norm_divisions_rms"] = d_norm_rms(summary["dumps"][-1], ref["dumps"][-1])
    return out


def d_norm_rms(dump: dict, ref_dump: dict) -> float:
    """RMS of d_norm − d_norm(reference) per radial division, weighted by the reference's ore
    mass there, over the divisions where both hold ore (NaN where none does)."""
    a, b = dump.get("d_norm_divisions") or [], ref_dump.get("d_norm_divisions") or []
    w = ref_dump.get("division_ore_kg") or []
    both = [(x, y, m) for x, y, m in zip(a, b, w) if x is not None and y is not None and m > 0.0]
    if not both:
        return math.nan
    return float(math.sqrt(sum(m * (x - y) ** 2 for x, y, m in both) / sum(m for *_, m in both)))


def _ore_fraction(dump: dict) -> list:
    """Ore mass fraction M_ore/(M_ore + M_coke) per radial division (None where a division got nothing).

    The bounded form of seed 002's O/C: O/C itself runs to 10³ in a division that got a few
    coke parcels, and one such division would be the whole RMS."""
    ore, coke = dump.get("division_ore_kg") or [], dump.get("division_coke_kg") or []
    return [o / (o + c) if o + c > 0.0 else None for o, c in zip(ore, coke)]


def base_text(case_path: Path) -> str:
    """The scene's case text, its relative `initial_burden.from_run` made absolute: the rungs'
    case files lie in the trade-off's folder."""
    text = case_path.read_text(encoding="utf-8-sig")
    raw = tomllib.loads(text)
    return dumps(anchored(raw, case_path.parent)) if raw.get("initial_burden", {}).get("from_run") else text


def run_tradeoff(case_path: Path, out: Path, ladder: list[dict], reference: str, tol_m: float, tol_lolc: float,
                 quiet: bool = True, cost: str = "wall") -> dict:
    """Run the ladder; ``cost`` ("wall" or "cpu") is the figure the recommendation and the
    Pareto plot rank the rungs by (CPU seconds are the fairer one on a shared machine)."""
    if cost not in ("wall", "cpu"):
        raise ValueError(f"cost must be 'wall' or 'cpu', got {cost!r}")
    from .cli import RunStopped, run_case
    base = base_text(case_path)
    texts = {r["name"]: rung_text(base, str(case_path), r["set"]) for r in ladder}   # all refused up front
    results = {}
    for r in ladder:
        folder = out / "rungs" / r["name"]
        done = folder / "rung.json"
        if (folder / "case.toml").exists() and (folder / "case.toml").read_text() != texts[r["name"]]:
            shutil.rmtree(folder)      # the rung of another base case (edited since): run it again
        folder.mkdir(parents=True, exist_ok=True)
        if done.exists():
            results[r["name"]] = json.loads(done.read_text())
            continue
        atomic_write(folder / "case.toml", lambda tmp, t=texts[r["name"]]: tmp.write_text(t))
        t0, c0 = time.perf_counter(), time.process_time()
        try:
            summary = run_case(loads_case(texts[r["name"]], str(folder / "case.toml")), folder / "run", resume=True,
                               quiet=quiet)
            rec = {"status": "ok", "error": "", "wall_s": None, "summary": summary}
        except (CaseError, RunStopped, RuntimeError, ValueError) as exc:
            rec = {"status": "failed", "error": str(exc), "summary": None}
        # a finished run: its dumps' own times (right across resumes); a failed one: this attempt's
        rec["wall_s"] = (sum(d["wall_s"] for d in rec["summary"]["dumps"]) if rec["summary"]
                         else time.perf_counter() - t0)
        rec["cpu_s"] = time.process_time() - c0     # this attempt's (a resumed rung: the last part only)
        atomic_write(done, lambda tmp, rec=rec: tmp.write_text(json.dumps(rec)))
        results[r["name"]] = rec
    ref = results[reference]
    rows = []
    for r in ladder:
        rec = results[r["name"]]
        row = {"rung": r["name"], "status": rec["status"], "wall_s": rec["wall_s"], "cpu_s": rec.get("cpu_s"),
               "error": rec["error"], "noise": bool(r.get("noise", False))}
        if rec["status"] == "ok" and ref["status"] == "ok":
            row.update(errors(rec["summary"], ref["summary"]))
        rows.append(row)
    key = f"{cost}_s"
    best = recommend(rows, tol_m, tol_lolc, key)
    _write(out, rows, reference, best, tol_m, tol_lolc, case_path, key)
    return {"rows": rows, "reference": reference, "recommended": best["rung"] if best else None}


def recommend(rows: list[dict], tol_m: float, tol_lolc: float, key: str = "wall_s") -> dict | None:
    """The cheapest (by ``key``) finished rung within both tolerances; noise rungs never."""
    ok = [row for row in rows if row.get("stockline_max_m") is not None and row["status"] == "ok"
          and not row.get("noise") and row["stockline_max_m"] <= tol_m
          and not (row.get("lo_lc_rms", 0.0) > tol_lolc) and row.get(key) is not None]
    return min(ok, key=lambda row: row[key]) if ok else None


COLUMNS = ("rung", "status", "wall_s", "cpu_s", "stockline_max_m", "stockline_rms_m", "stockline_outside_max_m", "lo_lc_rms",
           "centre_flow_index_abs", "pressure_drop_pa_abs", "ore_fraction_divisions_rms", "d_norm_divisions_rms",
           "error")


def _fmt(v):
    if v is None:
        return ""
    if isinstance(v, float):
        return "nan" if math.isnan(v) else f"{v:.4g}"
    return str(v)


LABEL_SLOTS = ((4, 3, "left"), (4, -10, "left"), (-4, 3, "right"), (-4, -10, "right"))   # (dx, dy) points, ha


def label_offsets(points, near_decades: float = 0.12) -> list[tuple[int, int, str]]:
    """Label placement on a log-log plot: (dx, dy) offset in points and the horizontal
    alignment.  Each label takes the first slot of LABEL_SLOTS (above right, below right, above
    left, below left) that no label placed before it near its point (within `near_decades` in
    both log10 x and log10 y) holds; when all four are held, the least held one."""
    placed, out = [], []
    for x, y in points:
        lx, ly = math.log10(x), math.log10(y)
        held = [sum(1 for px, py, s in placed if s == k and abs(lx - px) < near_decades and abs(ly - py) < near_decades)
                for k in range(len(LABEL_SLOTS))]
        k = held.index(0) if 0 in held else held.index(min(held))
        placed.append((lx, ly, k))
        out.append(LABEL_SLOTS[k])
    return out


def _write(out, rows, reference, best, tol_m, tol_lolc, case_path, key="wall_s") -> None:
    what = "wall time" if key == "wall_s" else "CPU time"
    floors = [row for row in rows if row.get("noise") and row["status"] == "ok" and row.get("stockline_max_m") is not None]
    def csv_file(tmp):
        with open(tmp, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(COLUMNS)
            for row in rows:
                w.writerow([_fmt(row.get(c)) for c in COLUMNS])
    atomic_write(out / "tradeoff.csv", csv_file)
    lines = [f"# Trade-off: {case_path.name}", "",
             f"Reference rung: `{reference}`.  Errors are against it, from the last cycle.", "",
             "| " + " | ".join(COLUMNS[:-1]) + " |", "|" + "---|" * (len(COLUMNS) - 1)]
    for row in rows:
        lines.append("| " + " | ".join(_fmt(row.get(c)) for c in COLUMNS[:-1]) + " |")
    for row in floors:
        lines += ["", f"Noise floor: `{row['rung']}` is the reference's fidelity with another seed; its errors "
                  f"(stock line max {row['stockline_max_m']:.3g} m, RMS {row['stockline_rms_m']:.3g} m) are what "
                  "chance alone gives, so a rung's error below them says nothing about its fidelity.  It is "
                  "not a candidate for the recommendation."]
    failed = [row for row in rows if row["status"] != "ok"]
    if failed:
        lines += ["", "Failed rungs:"] + [f"- `{row['rung']}`: {row['error']}" for row in failed]
    lines += ["", (f"**Recommendation:** `{best['rung']}` is the cheapest rung ({what} {best[key]:.1f} s) within "
                   f"{tol_m:g} m of the reference stock line and {tol_lolc:g} in Lo/Lc (RMS)." if best else
                   f"**Recommendation:** no rung but the reference is within {tol_m:g} m and {tol_lolc:g} in Lo/Lc.")]
    atomic_write(out / "tradeoff.md", lambda tmp: tmp.write_text("\n".join(lines) + "\n"))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    shown = [row for row in rows
             if row.get("stockline_max_m") is not None and row["status"] == "ok" and row.get(key) is not None]
    points = [(row[key], max(row["stockline_max_m"], 1e-4)) for row in shown]
    outside_label = "outside the filled region (a DEM sector's axis)"
    for row, xy, (dx, dy, ha) in zip(shown, points, label_offsets(points)):
        ax.scatter(*xy, color="C3" if row is best else "C0")
        ax.annotate(row["rung"], xy, fontsize=8, xytext=(dx, dy), textcoords="offset points", ha=ha)
        outside = row.get("stockline_outside_max_m")
        if outside is not None and not math.isnan(outside) and outside < row["stockline_max_m"]:
            ax.plot([xy[0]] * 2, [xy[1], max(outside, 1e-4)], color="0.6", lw=0.8)
            ax.scatter(xy[0], max(outside, 1e-4), facecolors="none", edgecolors="C0", label=outside_label)
            outside_label = None
    ax.axhline(tol_m, color="0.5", ls="--", lw=0.8, label=f"tolerance {tol_m:g} m")
    for row in floors:
        ax.axhline(row["stockline_max_m"], color="C2", ls=":", lw=1.0, label=f"noise floor ({row['rung']}: another seed)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(f"{what} of the run [s]")
    ax.set_ylabel("stock-line max error vs reference [m]")
    ax.set_title(f"{case_path.name}: error against cost (reference {reference})", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    atomic_write(out / "pareto.png", lambda tmp: fig.savefig(tmp, dpi=120, format="png"))
    plt.close(fig)
