"""`bfsim sweep SWEEP.toml`: what-if studies, one independent run per point.

A sweep file names a base case and the keys to vary, by their dotted path in the case
file (`program.dumps[2].mass_t`, with 1-based indices as in error messages, and `[*]`
for every entry of a list):

    [sweep]
    name = "demo-notch-coke"
    base = "../cases/demo.toml"        # relative to the sweep file
    mode = "grid"                      # every combination ("points": the listed points)
    workers = 2                        # local worker processes
    outputs = "summary"                # per point: summary.json + run.h5 ("full": also VTK, PNG)

    [[sweep.parameters]]
    key = "program.dumps[2].rings[*].notch"
    shift = [-1, 0, 1]                 # added to the base values ("values": set them;
                                       #  "range": {start, stop, num} evenly spaced values)
    [[sweep.parameters]]
    key = "program.dumps[1].mass_t"
    values = [20, 25, 30]

With mode = "points", `[[sweep.points]]` tables give the points: `"key" = value`
(a shift is written as `{ shift = k }`).

Each point gets a folder `points/pNNN/` with its own case file (so it reruns alone with
`bfsim run`) and the full outputs of a run. A point is done when its `row.json` exists;
rerunning a sweep runs only the points that are not done (a point stopped half-way
resumes from its last dump), and a point that fails is recorded with its error
(`error.json`) and the sweep goes on. Results: `results.csv` (and `results.parquet`
when pyarrow is installed) with a row per point and the headline figures of its last
cycle; `timings.csv` with the wall time per point (kept apart so that the results do
not depend on where the points ran); `lo_lc.png`, `gas_distribution.png`, and for a
two-parameter grid `heatmap_*.png`.

`--scheduler ADDRESS` sends the points to a Dask distributed cluster instead
(docs/sweeps.md says how to start one); the points and their results are the same.
"""

from __future__ import annotations

import copy
import csv
import itertools
import json
import math
import shutil
import sys
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path

from cases import CaseError, loads_case
from cases.ends import parse_path

from .atomic import atomic_write, write_json
from .from_run import anchored
from .records import nan_for_none
from .tomlwrite import dumps as toml_dumps



@dataclass
class Parameter:
    key: str
    op: str  # "set" or "shift"
    values: list


@dataclass
class Point:
    label: str
    settings: list  # [(key, op, value)]
    case_text: str


CONNECT_TIMEOUT_S = 30.0    # how long a sweep waits for its Dask scheduler to answer (--scheduler)


def _serr(file: str, key: str, value, msg: str) -> CaseError:
    return CaseError(msg, file=file, key=key, value=value)


def apply(raw: dict, key: str, op: str, value) -> None:
    """Set (or shift) the value(s) at a dotted key of a raw case dict, in place."""
    path = parse_path(key)

    def walk(node, rest, where):
        head, tail = rest[0], rest[1:]
        if head == "*":
            if not isinstance(node, list):
                raise ValueError(f"{where} is not a list")
            items = range(len(node))
        elif isinstance(head, int):
            if not isinstance(node, list) or not 0 <= head < len(node):
                raise ValueError(f"{where}[{head + 1}] does not exist")
            items = [head]
        else:
            if not isinstance(node, dict):
                raise ValueError(f"{where} is not a table")
            if head not in node and not (op == "set" and not tail):
                raise ValueError(f"{where}.{head} is not in the base case")
            items = [head]
        for i in items:
            if tail:
                walk(node[i], tail, f"{where}.{head}" if isinstance(head, str) else f"{where}[{i}]")
            elif op == "shift":
                node[i] = node[i] + value
            else:
                node[i] = value

    walk(raw, path, "case")


def load_sweep(path: Path):
    path = Path(path)
    f = str(path)
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8-sig"))
    except FileNotFoundError:
        raise CaseError("sweep file not found", file=f) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise CaseError(f"cannot read the sweep file ({exc})", file=f) from None
    except tomllib.TOMLDecodeError as exc:
        raise CaseError(f"not valid TOML: {exc}", file=f) from None
    sw = raw.get("sweep")
    if not isinstance(sw, dict):
        raise _serr(f, "sweep", None, "missing required table [sweep]")
    allowed = {"name", "base", "mode", "workers", "outputs", "parameters", "points"}
    for k in sw:
        if k not in allowed:
            raise _serr(f, f"sweep.{k}", sw[k], "unknown key; allowed: " + ", ".join(sorted(allowed)))
    name = sw.get("name")
    if not isinstance(name, str) or not name:
        raise _serr(f, "sweep.name", name, "must be a non-empty string")
    base = path.parent / str(sw.get("base", ""))
    if not sw.get("base") or not base.is_file():
        raise _serr(f, "sweep.base", sw.get("base"), "must name the base case file (relative to the sweep file)")
    try:
        base_text = base.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise CaseError(f"cannot read the case file ({exc})", file=str(base)) from None
    loads_case(base_text, str(base))  # the base must be valid itself
    mode = sw.get("mode", "grid")
    if mode not in ("grid", "points"):
        raise _serr(f, "sweep.mode", mode, "must be 'grid' or 'points'")
    workers = sw.get("workers", 2)
    if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= 256:
        raise _serr(f, "sweep.workers", workers, "must be a whole number in [1, 256]")
    outputs = sw.get("outputs", "summary")
    if outputs not in ("summary", "full"):
        raise _serr(f, "sweep.outputs", outputs, "must be 'summary' (summary.json and run.h5 per point) or 'full'")
    base_raw = anchored(tomllib.loads(base_text), base.parent)   # the points' case files lie elsewhere
    if outputs == "summary":  # no VTK and no plots per point: the sweep's own table and plots compare them
        base_raw.setdefault("output", {}).update(vtk=False, plots=False)
    combos = []
    if mode == "grid":
        params = []
        for i, p in enumerate(sw.get("parameters", [])):
            where = f"sweep.parameters[{i + 1}]"
            if not isinstance(p, dict) or "key" not in p:
                raise _serr(f, where, p, "each parameter needs a key")
            given = [k for k in ("values", "shift", "range") if k in p]
            if len(given) != 1:
                raise _serr(f, where, p.get("key"), "give exactly one of values, shift, range")
            kind = given[0]
            vals = p[kind]
            if kind == "range":
                if not (isinstance(vals, dict) and {"start", "stop", "num"} <= set(vals)):
                    raise _serr(f, where + ".range", vals, "must be { start = a, stop = b, num = n }")
                n = vals["num"]
                if not isinstance(n, int) or n < 1:
                    raise _serr(f, where + ".range.num", n, "must be a whole number >= 1")
                a, b = float(vals["start"]), float(vals["stop"])
                vals = [a + (b - a) * k / max(n - 1, 1) for k in range(n)]
            if not isinstance(vals, list) or not vals:
                raise _serr(f, where + "." + kind, vals, "must be a non-empty list")
            twice = [v for i, v in enumerate(vals) if v in vals[:i]]
            if twice:       # the same point run twice: a cost, and a table with a repeated row
                raise _serr(f, where + "." + kind, vals, f"gives {twice[0]!r} more than once: each value once")
            params.append(Parameter(p["key"], "shift" if kind == "shift" else "set", vals))
        if not params:
            raise _serr(f, "sweep.parameters", [], "a grid sweep needs at least one parameter")
        for values in itertools.product(*[p.values for p in params]):
            combos.append([(p.key, p.op, v) for p, v in zip(params, values)])
    else:
        for i, pt in enumerate(sw.get("points", [])):
            if not isinstance(pt, dict) or not pt:
                raise _serr(f, f"sweep.points[{i + 1}]", pt, "must be a table of key = value")
            combos.append([(k, "shift", v["shift"]) if isinstance(v, dict) and "shift" in v else (k, "set", v)
                           for k, v in pt.items()])
        if not combos:
            raise _serr(f, "sweep.points", [], "a points sweep needs at least one [[sweep.points]] table")
        for i, c in enumerate(combos):
            if c in combos[:i]:
                raise _serr(f, f"sweep.points[{i + 1}]", sw["points"][i],
                            f"repeats sweep.points[{combos.index(c) + 1}]: each point once")
    points = []
    for n, settings in enumerate(combos):
        raw_pt = copy.deepcopy(base_raw)
        for key, op, value in settings:
            try:
                apply(raw_pt, key, op, value)
            except (ValueError, TypeError) as exc:
                raise _serr(f, key, value, f"cannot be applied to the base case: {exc}") from None
        if any(key == "initial_burden.from_run" for key, _, _ in settings):
            anchored(raw_pt, path.parent)     # a folder the sweep names: relative to the sweep file
        raw_pt.setdefault("case", {})["name"] = f"{name}-p{n:03d}"
        text = f"# point p{n:03d} of sweep {name}: " + ", ".join(
            f"{k} {'+' if op == 'shift' else '='} {v}" for k, op, v in settings) + "\n" + toml_dumps(raw_pt)
        try:
            loads_case(text, f"{f} (point p{n:03d})")
        except CaseError as exc:
            raise CaseError(f"point p{n:03d} ({', '.join(f'{k}={v}' for k, _, v in settings)}) is not a valid "
                            f"case: {exc}", file=f) from None
        points.append(Point(f"p{n:03d}", settings, text))
    return {"name": name, "workers": workers, "points": points, "keys": list(dict.fromkeys(
        k for pt in points for k, _, _ in pt.settings))}


def headline(summary: dict) -> dict:
    """The figures of a point's last cycle that go into the table."""
    row = {}
    cyc = summary["cycles"][-1] if summary["cycles"] else {}
    for r, v in zip(summary["radii_m"], cyc.get("lo_lc", [])):
        row[f"lo_lc_r{r:.2f}"] = v
    for key in ("pressure_drop_pa", "centre_flow_index", "wall_flow_index"):
        row[key] = cyc.get(key)
    for r, v in zip(summary["radii_m"], cyc.get("gas_velocity_m_s", [])):
        row[f"gas_velocity_m_s_r{r:.2f}"] = v
    row["mass_rel_error"] = summary["conservation"]["mass_rel_error"]
    # the last cycle is the periodic state's only from this cycle on (coupling/periodic.py); empty: not reached
    row["periodic_from_cycle"] = summary.get("periodic", {}).get("from_cycle")
    return row


def run_point(folder: str, case_text: str) -> dict:
    """Run one point into its folder (resuming it if it was stopped); returns its record."""
    from .cli import RunStopped, run_case
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    case_path = folder / "case.toml"
    if not case_path.exists() or case_path.read_text() != case_text:
        # the point's case changed since it ran (the base case or the sweep file was edited):
        # its run there is another case's, so it starts over (it could not resume)
        for stale in ("run", "row.json", "error.json"):
            if (folder / stale).is_dir():
                shutil.rmtree(folder / stale)
            else:
                (folder / stale).unlink(missing_ok=True)
        atomic_write(case_path, lambda tmp: tmp.write_text(case_text))
    t0 = time.perf_counter()
    try:
        case = loads_case(case_text, str(case_path))
        summary = run_case(case, folder / "run", resume=True, quiet=True, light=True)
        rec = {"status": "ok", "error": "", "figures": headline(summary), "summary": {
            "radii_m": summary["radii_m"], "last_cycle": summary["cycles"][-1] if summary["cycles"] else {}}}
    except (CaseError, RunStopped, RuntimeError, ValueError) as exc:
        rec = {"status": "failed", "error": str(exc), "figures": {}, "summary": {}}
    rec["wall_s"] = time.perf_counter() - t0
    write_json(folder / ("row.json" if rec["status"] == "ok" else "error.json"), rec)
    return rec


def _done(folder: Path) -> dict | None:
    for name in ("row.json", "error.json"):
        p = folder / name
        if p.exists():
            return json.loads(p.read_text())
    return None


def run_sweep(sweep_file: Path, out: Path | None = None, scheduler: str | None = None, workers: int | None = None,
              progress: bool = True) -> Path:
    sw = load_sweep(sweep_file)
    out = Path(out) if out else Path("results") / sw["name"]
    if not scheduler:
        return _run_sweep(sw, out, None, workers, progress)
    with _connect(scheduler) as client:            # before anything is written
        return _run_sweep(sw, out, client, workers, progress)


def _connect(address: str):
    """A dask.distributed Client of the scheduler at `address`; a CaseError (exit 2) naming it
    when dask.distributed is missing or no scheduler answers there in CONNECT_TIMEOUT_S."""
    try:
        from distributed import Client
    except ImportError:
        raise CaseError("--scheduler needs dask.distributed: pip install 'dask[distributed]'") from None
    try:
        return Client(address, timeout=f"{CONNECT_TIMEOUT_S:g}s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise CaseError(f"--scheduler {address}: no Dask scheduler answers there ({str(exc).splitlines()[0]}); "
                        "start one (`dask scheduler`) or leave --scheduler out for local workers") from None


def _run_sweep(sw: dict, out: Path, client, workers: int | None, progress: bool) -> Path:
    (out / "points").mkdir(parents=True, exist_ok=True)
    todo, records = [], {}
    for pt in sw["points"]:
        folder = out / "points" / pt.label
        rec = _done(folder)
        if rec is not None and (folder / "case.toml").exists() and (folder / "case.toml").read_text() == pt.case_text:
            records[pt.label] = rec
        else:
            todo.append(pt)
    if todo:
        print(f"sweep {sw['name']}: {len(todo)} of {len(sw['points'])} points to run", file=sys.stderr)
    t0 = time.perf_counter()
    if todo and client is not None:
        records.update(_run_dask(client, out, todo, progress))
    elif todo:
        records.update(_run_local(workers or sw["workers"], out, todo, progress))
    elapsed = time.perf_counter() - t0
    _write_tables(out, sw, records)
    _plots(out, sw, records)
    if todo:
        ok = sum(1 for pt in todo if records[pt.label]["status"] == "ok")
        print(f"sweep {sw['name']}: ran {len(todo)} points ({ok} ok) in {elapsed:.1f} s "
              f"({60.0 * len(todo) / max(elapsed, 1e-9):.1f} points/min) -> {out}/", file=sys.stderr)
    said = periodic_note(sw, records)
    if said:
        print(f"bfsim: note: {said}", file=sys.stderr)
    return out


def periodic_note(sw: dict, records: dict) -> str | None:
    """The points whose last cycle, the one results.csv compares, is still on the approach to
    the periodic state (coupling/periodic.py): None if there are none.  A point of one cycle, or
    one recorded before the measure, is not counted."""
    late = [pt.label for pt in sw["points"]
            if records[pt.label]["status"] == "ok" and "periodic_from_cycle" in records[pt.label]["figures"]
            and records[pt.label]["figures"]["periodic_from_cycle"] is None
            and records[pt.label]["summary"].get("last_cycle", {}).get("change_from_previous")]
    if not late:
        return None
    names = ", ".join(late[:6]) + (f" and {len(late) - 6} more" if len(late) > 6 else "")
    return (f"{len(late)} of {len(sw['points'])} points end before their periodic state ({names}): their "
            "last-cycle figures in results.csv are of the approach, not the state; run more cycles "
            "(case.cycles) or spin up (initial_burden.spin_up_cycles) to compare periodic states (results.csv: "
            "periodic_from_cycle)")


def _bar(total, progress):
    if not progress or not sys.stderr.isatty():
        return None
    from tqdm import tqdm
    return tqdm(total=total, unit="point", file=sys.stderr)


def _run_local(workers: int, out: Path, todo: list, progress: bool) -> dict:
    """Local worker processes; a worker that dies loses only the point it was running."""
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool
    records = {}
    pending = list(todo)
    bar = _bar(len(todo), progress)
    while pending:
        with ProcessPoolExecutor(max_workers=min(workers, len(pending))) as pool:
            futures = {pool.submit(run_point, str(out / "points" / pt.label), pt.case_text): pt for pt in pending}
            broken = False
            for fut in as_completed(futures):
                pt = futures[fut]
                try:
                    records[pt.label] = fut.result()
                except BrokenProcessPool:
                    broken = True
                    continue
                if bar:
                    bar.update(1)
        lost = [pt for pt in pending if pt.label not in records]
        if broken and lost:
            # the pool broke: the points that were running are recorded as failed, the rest run again
            running = [pt for pt in lost if (out / "points" / pt.label / "run").exists()]
            for pt in running or lost[:1]:
                rec = {"status": "failed", "error": "the worker process running this point died", "figures": {},
                       "summary": {}, "wall_s": 0.0}
                write_json(out / "points" / pt.label / "error.json", rec)
                records[pt.label] = rec
        pending = [pt for pt in pending if pt.label not in records]
    if bar:
        bar.close()
    return records


def _run_dask(client, out: Path, todo: list, progress: bool) -> dict:
    from distributed import as_completed
    records = {}
    bar = _bar(len(todo), progress)
    futures = {client.submit(run_point, str((out / "points" / pt.label).resolve()), pt.case_text,
                             key=f"bfsim-{out.name}-{pt.label}-{abs(hash(pt.case_text))}", pure=False): pt
               for pt in todo}
    for fut in as_completed(list(futures)):
        pt = futures[fut]
        try:
            records[pt.label] = fut.result()
        except Exception as exc:  # a worker lost for good: that point only
            rec = {"status": "failed", "error": f"dask: {exc}", "figures": {}, "summary": {}, "wall_s": 0.0}
            write_json(out / "points" / pt.label / "error.json", rec)
            records[pt.label] = rec
        if bar:
            bar.update(1)
    if bar:
        bar.close()
    return records


def _fmt(v):
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v)
    return str(v)


def _write_tables(out: Path, sw: dict, records: dict) -> None:
    keys = sw["keys"]
    figure_cols = []
    for pt in sw["points"]:
        for k in records[pt.label]["figures"]:
            if k not in figure_cols:
                figure_cols.append(k)
    header = ["point"] + keys + ["status"] + figure_cols + ["error"]
    rows = []
    for pt in sw["points"]:
        rec = records[pt.label]
        values = {k: v for k, _, v in pt.settings}
        rows.append([pt.label] + [values.get(k) for k in keys] + [rec["status"]] +
                    [rec["figures"].get(c) for c in figure_cols] + [rec["error"]])

    def write_csv(path, head, body):
        def w(tmp):
            with open(tmp, "w", newline="") as fh:
                cw = csv.writer(fh)
                cw.writerow(head)
                for r in body:
                    cw.writerow([_fmt(v) for v in r])
        atomic_write(path, w)

    write_csv(out / "results.csv", header, rows)
    write_csv(out / "timings.csv", ["point", "status", "wall_s"],
              [[pt.label, records[pt.label]["status"], records[pt.label].get("wall_s")] for pt in sw["points"]])
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return
    cols = {h: [r[i] for r in rows] for i, h in enumerate(header)}
    table = pa.table({h: pa.array([None if v is None else (str(v) if h in ("point", "status", "error") else v)
                                   for v in vals]) for h, vals in cols.items()})
    atomic_write(out / "results.parquet", lambda tmp: pq.write_table(table, tmp))


def _plots(out: Path, sw: dict, records: dict) -> None:
    import numpy as np

    from . import plots
    ok = [(pt, records[pt.label]) for pt in sw["points"] if records[pt.label]["status"] == "ok"]
    if not ok:
        return
    label = lambda pt: ", ".join(f"{k.split('.')[-1]}{'+' if op == 'shift' else '='}{v}"  # noqa: E731
                                 for k, op, v in pt.settings)
    radii = np.array(ok[0][1]["summary"]["radii_m"])
    for key, name, ylabel in (("lo_lc", "lo_lc.png", "Lo/Lc (-)"),
                              ("gas_velocity_m_s", "gas_distribution.png", "gas velocity under the surface (m/s)")):
        curves = {f"{pt.label}: {label(pt)}": nan_for_none(rec["summary"]["last_cycle"][key])
                  for pt, rec in ok if rec["summary"]["last_cycle"].get(key)}
        if curves:
            plots.plot_curves(out / name, radii, curves, ylabel, title=f"sweep {sw['name']}: last cycle")
    if len(sw["keys"]) == 2 and all(len(pt.settings) == 2 for pt in sw["points"]):
        _heatmaps(out, sw, records)


def _heatmaps(out: Path, sw: dict, records: dict) -> None:
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.figure import Figure
    import numpy as np
    k1, k2 = sw["keys"]
    v1 = list(dict.fromkeys(pt.settings[0][2] for pt in sw["points"]))
    v2 = list(dict.fromkeys(pt.settings[1][2] for pt in sw["points"]))
    for fig_key in ("pressure_drop_pa", "centre_flow_index", "wall_flow_index"):
        grid = np.full((len(v1), len(v2)), np.nan)
        for pt in sw["points"]:
            val = records[pt.label]["figures"].get(fig_key)
            if val is not None:
                grid[v1.index(pt.settings[0][2]), v2.index(pt.settings[1][2])] = val
        if np.all(np.isnan(grid)):
            continue
        fig = Figure(figsize=(6, 4.5))
        ax = fig.add_subplot()
        im = ax.imshow(grid, origin="lower", cmap="viridis", aspect="auto")
        ax.set_xticks(range(len(v2)), [str(v) for v in v2])
        ax.set_yticks(range(len(v1)), [str(v) for v in v1])
        ax.set_xlabel(k2 + (" (shift)" if sw["points"][0].settings[1][1] == "shift" else ""))
        ax.set_ylabel(k1 + (" (shift)" if sw["points"][0].settings[0][1] == "shift" else ""))
        for i in range(len(v1)):
            for j in range(len(v2)):
                if math.isfinite(grid[i, j]):
                    ax.text(j, i, f"{grid[i, j]:.3g}", ha="center", va="center", color="w", fontsize=8)
        fig.colorbar(im, ax=ax, label=fig_key)
        ax.set_title(f"sweep {sw['name']}: {fig_key}")
        fig.tight_layout()
        atomic_write(out / f"heatmap_{fig_key}.png", lambda tmp: fig.savefig(tmp, dpi=110))
