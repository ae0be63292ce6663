"""Has the run reached its periodic state?  Each cycle against the one before.

A whole-cycle run starts from an initial burden, and its cycles repeat only once the memory
of that start has left the domain.  A study of the last cycle (a sweep, a trade-off, a
what-if of Lo/Lc) is a study of the periodic state only if the run got there.  On
cases/demo.toml's fast path (no gas) the stock line after cycle 10 still moves 0.022 m from
cycle 9's and Lo/Lc by up to 0.11; the bed keeps 1.5 % of cycle 9's charge; from cycle 21 the
cycles repeat to rounding (docs/physics.md, "The periodic state").

Per cycle k >= 2 (and for cycle 1 of a run started from another bed, against that bed's last
cycle: a spin-up's, coupling/spin_up.py, or another run's, coupling/from_run.py; `baseline`),
``change_from_previous``:

* ``stock_line_m``: max over the output stations of |z_k(r) - z_(k-1)(r)|, the surface after
  each cycle's last dump;
* ``lo_lc``: max |Lo/Lc_k - Lo/Lc_(k-1)| over the stations where both cycles have it (None
  where there is none);
* ``bed_gain``: (mass charged - mass removed at the domain bottom) / mass charged over the
  cycle: the share of the cycle's charge the domain kept.  Mass conservation makes it 0 in a
  periodic state, whatever the surfaces do, so it sees the deep layers that the stock line
  does not.  On the DEM path it is counted in parcels (their mass supplied and removed);
  on the fast path in the layers' mass at their bulk densities;
* ``pressure_drop_rel``: |dp_k / dp_(k-1) - 1| where both cycles solved the gas.

A cycle repeats its predecessor when every figure it has is within its tolerance (the case's
``output.periodic_*`` keys; TOLERANCES are their defaults); the run is
periodic from the first cycle after which every cycle repeats its predecessor
(``summary["periodic"]["from_cycle"]``; None if the last cycle does not).  A DEM run's
cycles also differ by its parcels' scatter, which the default tolerances do not allow for:
set them to that scatter, which ``bfsim scatter RUN`` measures (coupling/scatter.py); each
station's Lo/Lc also carries its own standard error (``lo_lc_se``, coupling/lo_lc_error.py).
"""

from __future__ import annotations

import math

import numpy as np

TOLERANCES = {"stock_line_m": 0.01, "lo_lc": 0.02, "bed_gain": 1e-3, "pressure_drop_rel": 0.005}   # the defaults


def tolerances(output) -> dict:
    """The case's tolerances (its [output] periodic_* keys)."""
    return {k: getattr(output, f"periodic_{k}") for k in TOLERANCES}
UNITS = "stock_line_m: m; lo_lc, bed_gain, pressure_drop_rel: 1 (bed_gain: a share of the cycle's charge)"


def _charged_removed_kg(prev_last_dump: dict, dumps: list[dict]) -> tuple[float, float]:
    """Mass charged and removed over a cycle's dump records (in order)."""
    if "dem" in prev_last_dump and all("dem" in d for d in dumps):
        # parcels: the supplied and removed masses are cumulative after each dump
        a, b = prev_last_dump["dem"], dumps[-1]["dem"]
        return (b["parcel_mass_supplied_kg"] - a["parcel_mass_supplied_kg"],
                b["parcel_mass_removed_kg"] - a["parcel_mass_removed_kg"])
    return math.fsum(d["mass_kg"] for d in dumps), math.fsum(d["removed_during_wait_kg"] for d in dumps)


def change(prev_cycle: dict, cycle: dict, prev_last_dump: dict, cycle_dumps: list[dict]) -> dict:
    """The figures of ``cycle`` against ``prev_cycle`` (module docstring)."""
    charged, removed = _charged_removed_kg(prev_last_dump, cycle_dumps)
    out = apart(prev_cycle, prev_last_dump, cycle, cycle_dumps[-1])
    out["bed_gain"] = (charged - removed) / charged if charged > 0 else None
    return {k: out[k] for k in TOLERANCES}


def apart(cycle_a: dict, last_dump_a: dict, cycle_b: dict, last_dump_b: dict) -> dict:
    """How far cycle b is from cycle a (their records and those of their last dumps): the
    figures ``stock_line_m``, ``lo_lc`` and ``pressure_drop_rel`` of the module docstring."""
    z0 = np.asarray(last_dump_a["surface"]["z_m"], float)
    z1 = np.asarray(last_dump_b["surface"]["z_m"], float)
    lo = [abs(b - a) for a, b in zip(cycle_a["lo_lc"], cycle_b["lo_lc"]) if a is not None and b is not None]
    dp0, dp1 = cycle_a.get("pressure_drop_pa"), cycle_b.get("pressure_drop_pa")
    return {"stock_line_m": float(np.max(np.abs(z1 - z0))), "lo_lc": max(lo) if lo else None,
            "pressure_drop_rel": abs(dp1 / dp0 - 1.0) if dp0 and dp1 else None}


def repeats(ch: dict | None, tol: dict = TOLERANCES) -> bool:
    """Every figure of the change within its tolerance (False for a first cycle: no change)."""
    return ch is not None and all(v is None or abs(v) <= tol[k] for k, v in ch.items())


def advance(first: int | None, cycle: dict, tol: dict = TOLERANCES) -> int | None:
    """from_cycle after one more cycle: kept, started at this cycle, or reset."""
    if not repeats(cycle.get("change_from_previous"), tol):
        return None
    return cycle["cycle"] if first is None else first


def from_cycle(cycles: list[dict], tol: dict = TOLERANCES) -> int | None:
    """The first cycle after which every cycle repeats its predecessor, or None."""
    first = None
    for c in cycles:
        first = advance(first, c, tol)
    return first


def baseline(last_cycle: dict, last_dump: dict) -> dict:
    """What a run's cycle 1 is measured against when it starts from another bed (a spin-up's,
    another run's): the last cycle's Lo/Lc (and pressure drop, where it solved the gas) and its
    last dump's stock line.  The DEM's parcel counts are left out: the new run's are its own, so
    its first bed gain is counted in layers (`_charged_removed_kg`)."""
    cycle = {"cycle": last_cycle["cycle"], "lo_lc": last_cycle["lo_lc"]}
    dp = last_cycle.get("pressure_drop_pa")
    if dp and math.isfinite(dp):
        cycle["pressure_drop_pa"] = dp
    return {"last_cycle": cycle, "last_dump": {"surface": {"z_m": last_dump["surface"]["z_m"]}}}


def outside(ch: dict, tol: dict) -> list[str]:
    """'figure value (tolerance t: its key)' for each figure of a change beyond its tolerance."""
    return [f"{k} {v:.3g} (tolerance {tol[k]:g}: output.periodic_{k})" for k, v in ch.items()
            if v is not None and abs(v) > tol[k]]


def note(summary: dict, out_dir="RUN_DIR") -> str | None:
    """What to say at the end of a complete run (in folder ``out_dir``) whose last cycle does not
    repeat the one before (None if it does, or has none before it: a run's first cycle, unless
    spun up)."""
    cycles = summary["cycles"]
    if not cycles or summary["periodic"]["from_cycle"] is not None:
        return None
    ch = cycles[-1].get("change_from_previous")
    if ch is None:
        return None
    over = outside(ch, summary["periodic"]["tolerances"])
    dem = ""
    if summary.get("charging_model") == "dem":
        dem = (" (a DEM run's cycles also differ by its parcels' scatter: set the output.periodic_* tolerances to "
               f"it; bfsim scatter {out_dir} measures it")
        se = [e for e in cycles[-1].get("lo_lc_se") or [] if e is not None]
        if se:   # coupling/lo_lc_error.py: what the parcels alone make a station's Lo/Lc differ by
            span = f"{min(se):.2g}" if f"{min(se):.2g}" == f"{max(se):.2g}" else f"{min(se):.2g}-{max(se):.2g}"
            dem += (f"; the last cycle's stations carry a standard error of Lo/Lc of {span} from the parcels alone "
                    "(cycles[k].lo_lc_se)")
        last = (summary.get("dumps") or [{}])[-1].get("dem", {})
        if ch.get("bed_gain") is not None and last.get("parcel_mass_removed_kg") == 0.0:
            # bed_gain counts parcels: none leaves before the first reach the domain bottom
            dem += ("; no parcel has reached the domain bottom yet, so the domain keeps every parcel charged "
                    "(bed_gain) and the cell fields under the parcels are still the initial bed's, whatever the "
                    "tolerances: the DEM's periodic state begins once parcels leave (dumps[k].dem."
                    "parcel_mass_removed_kg)")
        dem += ")"
    return (f"the last cycle ({cycles[-1]['cycle']}) does not yet repeat the one before: {', '.join(over)}; its "
            "figures are of the approach to the periodic state, not the state itself: run more cycles, or start "
            f"nearer it (initial_burden.spin_up_cycles, or from_run: a run that got there), for a study of the last "
            f"cycle{dem} (summary.json: cycles[k].change_from_previous, periodic.from_cycle)")
