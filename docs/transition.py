"""A charging change, started from the old program's periodic bed (`initial_burden.from_run`)
and from the initial burden: how many cycles each start takes to the new periodic state, and
whether both reach the same one (docs/physics.md, "Starting from another run's bed").

    .venv/bin/python docs/transition.py [--case cases/demo.toml] [--masses 132 108] \\
        [--work results/transition] [--figure docs/figures/transition_demo.png]

The case's program is run for --base-cycles (gas off, as every run here; no VTK, no plots);
then, for each ore-dump mass of --masses (the last dump's `mass_t`: Lo/Lc up or down), the
changed program for --cycles from the base run's bed and from the case's initial burden, with
`model.coke_collapse` as the case has it and off.  Printed per point: the first periodic cycle
of each start, the first cycle's step from the old state, and the largest difference between
the two starts' last stock lines and Lo/Lc (the periodic state is the program's, not the
start's, if it is at rounding level).  The figure shows, cycle by cycle, the stock line's change
and the mixed layer laid, for the first mass.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def case_text(text: str, cycles: int, ore_t: float | None = None, collapse: bool = True, source: str = "") -> str:
    """The case with `cycles`, gas, VTK and plots off, the last dump's mass, coke collapse, and
    from_run set."""
    from coupling.tradeoff import with_keys
    n = len(re.findall(r"(?m)^\[\[program\.dumps\]\]", text))
    keys = {"case.cycles": cycles, "gas.enabled": False, "output.vtk": False, "output.plots": False,
            "model.coke_collapse": collapse}
    if ore_t is not None:
        keys[f"program.dumps[{n}].mass_t"] = ore_t
    if source:
        keys["initial_burden.from_run"] = source
    return with_keys(text, "transition.toml", keys)


def run(work: Path, name: str, text: str) -> dict:
    from cases import loads_case
    from coupling.cli import run_case
    path = work / f"{name}.toml"
    path.write_text(text)
    return run_case(loads_case(text, str(path)), work / name, force=True, quiet=True)


def largest_difference(a: dict, b: dict) -> tuple[float, float]:
    """(stock line m, Lo/Lc) largest difference between two runs' last cycles."""
    za, zb = a["dumps"][-1]["surface"]["z_m"], b["dumps"][-1]["surface"]["z_m"]
    la, lb = a["cycles"][-1]["lo_lc"], b["cycles"][-1]["lo_lc"]
    lo = [abs(x - y) for x, y in zip(la, lb) if x is not None and y is not None]
    return max(abs(x - y) for x, y in zip(za, zb)), max(lo) if lo else 0.0


def study(case: Path, masses: list[float], work: Path, base_cycles: int, cycles: int) -> list[dict]:
    work.mkdir(parents=True, exist_ok=True)
    text = case.read_text()
    rows = []
    for collapse in (True, False):
        tag = "on" if collapse else "off"
        base = run(work, f"base-{tag}", case_text(text, base_cycles, collapse=collapse))
        for m in masses:
            fresh = run(work, f"fresh-{m:g}-{tag}", case_text(text, cycles, m, collapse))
            moved = run(work, f"from-{m:g}-{tag}", case_text(text, cycles, m, collapse, str(work / f"base-{tag}")))
            dz, dl = largest_difference(fresh, moved)
            rows.append({"collapse": collapse, "ore_t": m, "base_periodic_from": base["periodic"]["from_cycle"],
                         "fresh_periodic_from": fresh["periodic"]["from_cycle"],
                         "from_run_periodic_from": moved["periodic"]["from_cycle"],
                         "first_step": moved["cycles"][0]["change_from_previous"],
                         "end_difference_m": dz, "end_difference_lo_lc": dl, "runs": (fresh, moved)})
    return rows


def figure(rows: list[dict], path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    r = rows[0]
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.8))
    for run_, label, style in zip(r["runs"], ("from the initial burden", "from the old program's bed"), ("-", "--")):
        k = [c["cycle"] for c in run_["cycles"]]
        dz = [(c.get("change_from_previous") or {}).get("stock_line_m") for c in run_["cycles"]]
        ax[0].semilogy([a for a, b in zip(k, dz) if b], [b for b in dz if b], style, marker=".", label=label)
        mix = [d["mixed_layer"]["volume_m3"] if d.get("mixed_layer") else 0.0
               for d in run_["dumps"] if d["material"] != run_["dumps"][0]["material"]]
        ax[1].plot(k[:len(mix)], mix, style, marker=".", label=label)
    ax[0].axhline(0.01, color="grey", lw=0.8)
    ax[0].set(xlabel="cycle", ylabel="stock line change from the cycle before (m)",
              title=f"ore dump {r['ore_t']:g} t; grey: tolerance")
    ax[1].set(xlabel="cycle", ylabel="mixed layer laid by the ore dump (m³)", title="the Kajiwara pool")
    ax[0].legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--case", type=Path, default=ROOT / "cases" / "demo.toml")
    p.add_argument("--masses", type=float, nargs="+", default=[132.0, 108.0])
    p.add_argument("--work", type=Path, default=ROOT / "results" / "transition")
    p.add_argument("--base-cycles", type=int, default=20)
    p.add_argument("--cycles", type=int, default=30)
    p.add_argument("--figure", type=Path, default=ROOT / "docs" / "figures" / "transition_demo.png")
    a = p.parse_args(argv)
    rows = study(a.case, a.masses, a.work, a.base_cycles, a.cycles)
    print("| coke collapse | ore dump t | base periodic from | fresh start periodic from | from the base's bed "
          "periodic from | first step: stock line m / Lo/Lc / bed gain | last cycles apart: m / Lo/Lc |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        s = r["first_step"]
        print(f"| {'on' if r['collapse'] else 'off'} | {r['ore_t']:g} | {r['base_periodic_from']} | "
              f"{r['fresh_periodic_from']} | {r['from_run_periodic_from']} | {s['stock_line_m']:.3f} / "
              f"{s['lo_lc']:.3f} / {s['bed_gain']:+.3f} | {r['end_difference_m']:.1e} / {r['end_difference_lo_lc']:.1e} |")
    figure(rows, a.figure)
    print(f"wrote {a.figure}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
