"""Malformed case files are refused before any work: exit status 2, a message
that names the file, the dotted key and the rule (the allowed range for range
errors), no traceback, and no output folder left behind.

Each malformed case is `cases/demo.toml` with one edit.  Most run through
`coupling.cli.main` in-process; a few representative ones also run as real
subprocesses of `python -m coupling.cli`.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path

import pytest

from cases import CASES_DIR, CaseError, load_case, loads_case
from coupling import cli
from coupling.model import build_model

DEMO = CASES_DIR / "demo.toml"
DEMO_TEXT = DEMO.read_text(encoding="utf-8")
ROOT = Path(__file__).resolve().parents[1]


# --- building malformed cases from the demo ---------------------------------------------------
#
# Edits address a key inside its table (`[chute]`, the n-th `[[program.dumps]]`), so they do not
# depend on the demo's current numbers; the figures the messages must quote are read from it.

D = tomllib.loads(DEMO_TEXT)
R = D["furnace"]["throat_radius_m"]
TOP = D["furnace"]["throat_top_m"]
BOTTOM = TOP - D["furnace"]["throat_height_m"]
SETPOINT = D["furnace"]["stockline_setpoint_m"]
NOTCHES = len(D["chute"]["notch_angles_deg"])
COKE = D["materials"]["coke"]
assert D["program"]["dumps"][0]["material"] == "coke" and D["program"]["dumps"][1]["material"] == "sinter"


def _section(text: str, header: str, nth: int) -> tuple[int, int]:
    """Start and end of the nth [header] or [[header]] table: its header line up to the next header."""
    heads = list(re.finditer(r"^\[\[?" + re.escape(header) + r"\]\]?[ \t]*(#.*)?$", text, re.M))
    assert len(heads) >= nth, f"no table {nth} named [{header}] in the demo"
    nxt = re.compile(r"^\[", re.M).search(text, heads[nth - 1].end())
    return heads[nth - 1].start(), (nxt.start() if nxt else len(text))


def in_table(header: str, pattern: str, new, nth: int = 1):
    """An edit that replaces the first match of `pattern` (a regex, per line) inside one table."""
    def edit(text: str) -> str:
        a, b = _section(text, header, nth)
        repl = new if callable(new) else (lambda m: new)
        sec, n = re.subn(pattern, repl, text[a:b], count=1, flags=re.M)
        assert n == 1, f"{pattern!r} not in [{header}] of the demo"
        return text[:a] + sec + text[b:]
    return edit


def setk(header: str, key: str, value: str, nth: int = 1):
    """Set `key = value` (TOML text) in a table."""
    return in_table(header, rf"^{re.escape(key)}\s*=.*$", f"{key} = {value}", nth)


def delk(header: str, key: str, nth: int = 1):
    return in_table(header, rf"^{re.escape(key)}\s*=.*\n", "", nth)


def renk(header: str, key: str, new_key: str, nth: int = 1):
    return in_table(header, rf"^{re.escape(key)}(?=\s*=)", new_key, nth)


def addk(header: str, line: str, nth: int = 1):
    """Add a line right after a table's header."""
    return in_table(header, r"^\[.*$", lambda m: m.group(0) + "\n" + line, nth)


def append(more: str):
    return lambda text: text + more


def sub(old: str, new: str):
    """An edit that replaces a snippet that occurs exactly once in the demo."""
    def edit(text: str) -> str:
        assert text.count(old) == 1, f"snippet must occur once in the demo: {old!r}"
        return text.replace(old, new)
    return edit


def drop_table(header: str):
    """An edit that removes a whole table (header and keys)."""
    def edit(text: str) -> str:
        a, b = _section(text, header, 1)
        return text[:a] + text[b:]
    return edit


def line_of(header: str, key: str) -> int:
    a, b = _section(DEMO_TEXT, header, 1)
    m = re.search(rf"^{re.escape(key)}\s*=", DEMO_TEXT[a:b], re.M)
    return DEMO_TEXT[:a + m.start()].count("\n") + 1


@dataclass(frozen=True)
class Bad:
    id: str
    edit: object             # text -> text; None: the case file does not exist
    key: str                 # dotted key the message must name ("" for file-level errors)
    says: tuple = ()         # further fragments the message must contain (range, rule, hint)


RANGE_RADIUS = "[0.1, 20] m"
RANGE_RPM = "[0, 30] rpm"
DUMP = "program.dumps"
THROAT = f"({BOTTOM:g}, {TOP:g}) m"

BAD = [
    # wrong types
    Bad("string-for-number", setk("furnace", "throat_radius_m", '"5.4"'), "furnace.throat_radius_m",
        ("must be a number", RANGE_RADIUS)),
    Bad("bool-for-number", setk("chute", "rpm", "true"), "chute.rpm", ("chute.rpm = true:", "must be a number",
                                                                      RANGE_RPM)),
    Bad("number-for-string", setk("chute", "liner", "1"), "chute.liner",
        ("must be a string", "'straight', 'rockbox', 'hybrid'")),
    Bad("number-for-name", setk("case", "name", "42"), "case.name", ("must be a string",)),
    Bad("number-for-bool", setk("model", "coke_collapse", "1"), "model.coke_collapse", ("true or false",)),
    Bad("string-in-number-list", setk("materials.coke", "sizes_mm", '[30, "45", 60]'),
        "materials.coke.sizes_mm", ("entry 2", "must be a number", "[0.1, 500] mm")),
    Bad("number-for-list", setk("materials.coke", "sizes_mm", "30"), "materials.coke.sizes_mm",
        ("must be a list",)),
    Bad("fractional-cycles", setk("case", "cycles", "2.5"), "case.cycles", ("whole number", "[1, 10000]")),
    # out of range, both ends
    Bad("throat-radius-0", setk("furnace", "throat_radius_m", "0"), "furnace.throat_radius_m", (RANGE_RADIUS,)),
    Bad("throat-radius-25", setk("furnace", "throat_radius_m", "25"), "furnace.throat_radius_m", (RANGE_RADIUS,)),
    Bad("rpm-negative", setk("chute", "rpm", "-1"), "chute.rpm", (RANGE_RPM,)),
    Bad("rpm-31", setk("chute", "rpm", "31"), "chute.rpm", (RANGE_RPM,)),
    Bad("rpm-0", setk("chute", "rpm", "0.0"), "chute.rpm", ("(0, 30] rpm", "profile model")),
    Bad("notch-angle-75", in_table("chute", r"(?<=^notch_angles_deg = \[)\d+", "75"), "chute.notch_angles_deg",
        ("entry 1 (75)", "[0, 70] deg")),
    Bad("mass-negative", setk(DUMP, "mass_t", "-25"), f"{DUMP}[1].mass_t", ("(0, 1000] t",)),
    Bad("mass-0", setk(DUMP, "mass_t", "0"), f"{DUMP}[1].mass_t", ("(0, 1000] t",)),
    Bad("porosity-0.99", addk("materials.coke", "porosity = 0.99"), "materials.coke.porosity", ("[0.05, 0.95]",)),
    Bad("shape-factor-0", setk("materials.coke", "shape_factor", "0"), "materials.coke.shape_factor",
        ("[0.05, 1]",)),
    Bad("cycles-0", setk("case", "cycles", "0"), "case.cycles", ("[1, 10000]",)),
    Bad("seed-negative", setk("case", "seed", "-1"), "case.seed", ("[0, 9223372036854775807]",)),
    Bad("ring-notch-0", in_table(DUMP, r"(?<=\{ notch = )\d+", "0"), f"{DUMP}[1].rings[1].notch", ("[1, 100]",)),
    Bad("radial-stations-1", setk("output", "radial_stations", "1"), "output.radial_stations", ("[2, 1001]",)),
    # not finite
    Bad("nan", setk("chute", "rpm", "nan"), "chute.rpm", ("finite", RANGE_RPM)),
    Bad("inf", setk("furnace", "throat_radius_m", "inf"), "furnace.throat_radius_m", ("finite", RANGE_RADIUS)),
    Bad("minus-inf-in-list", setk("materials.coke", "sizes_mm", "[30, -inf, 60]"), "materials.coke.sizes_mm",
        ("entry 2", "finite")),
    # unknown keys: a typo gets a "did you mean" naming the right key
    Bad("typo-throat-radius", renk("furnace", "throat_radius_m", "throat_radus_m"), "furnace.throat_radus_m",
        ("unknown key", "did you mean 'furnace.throat_radius_m'")),
    Bad("typo-rpm", renk("chute", "rpm", "rmp"), "chute.rmp", ("unknown key", "did you mean 'chute.rpm'")),
    Bad("typo-table", sub("[furnace]", "[furnce]"), "furnce", ("unknown table", "did you mean 'furnace'")),
    Bad("typo-material-key", renk("materials.coke", "shape_factor", "shape_factr"), "materials.coke.shape_factr",
        ("did you mean 'materials.coke.shape_factor'",)),
    Bad("typo-ring-key", in_table(DUMP, r"revolutions(?= =)", "revolution"), f"{DUMP}[1].rings[1].revolution",
        (f"did you mean '{DUMP}[1].rings[1].revolutions'",)),
    # missing required keys and tables
    Bad("missing-throat-radius", delk("furnace", "throat_radius_m"), "furnace.throat_radius_m",
        ("furnace.throat_radius_m: missing required key (radius of the vertical throat wall)",)),
    Bad("missing-chute-table", drop_table("chute"), "chute", ("chute: missing required table [chute]",)),
    Bad("missing-dump-material", delk(DUMP, "material"), f"{DUMP}[1].material", ("missing required key",)),
    # cross-key rules of the loader
    Bad("undefined-material", setk(DUMP, "material", '"sintr"', nth=2), f"{DUMP}[2].material",
        ("not a material", "did you mean 'sinter'")),
    Bad("notch-beyond-table", in_table(DUMP, r"(?<=\{ notch = )\d+", str(NOTCHES + 1), nth=2),
        f"{DUMP}[2].rings[1].notch", (f"1..{NOTCHES}",)),
    Bad("fractions-sum", setk("materials.coke", "mass_fractions", "[0.3, 0.4, 0.4]"),
        "materials.coke.mass_fractions", ("must sum to 1", "sum to 1.1")),
    Bad("fractions-length", setk("materials.coke", "mass_fractions", "[0.5, 0.5]"),
        "materials.coke.mass_fractions", ("one entry per size class", f"{len(COKE['sizes_mm'])} in sizes_mm")),
    Bad("bulk-above-particle", setk("materials.coke", "bulk_density_kg_m3", str(COKE["particle_density_kg_m3"] + 100)),
        "materials.coke.bulk_density_kg_m3", (f"below the particle density ({COKE['particle_density_kg_m3']:g} kg/m3)",)),
    Bad("porosity-disagrees", addk("materials.coke", "porosity = 0.05"), "materials.coke.porosity",
        ("disagrees with the densities",)),
    Bad("setpoint-above-top", setk("furnace", "stockline_setpoint_m", str(TOP + 1)), "furnace.stockline_setpoint_m",
        (THROAT,)),
    Bad("setpoint-below-bottom", setk("furnace", "stockline_setpoint_m", str(BOTTOM - 0.5)),
        "furnace.stockline_setpoint_m", (THROAT,)),
    Bad("domain-bottom-above-setpoint", setk("furnace", "domain_bottom_m", str(SETPOINT + 0.5)),
        "furnace.domain_bottom_m", (f"below the stock-line set point ({SETPOINT:g} m)",)),
    Bad("stockrod-outside-throat", setk("descent", "stockrod_radius_m", str(R + 0.6)), "descent.stockrod_radius_m",
        ("inside the throat", f"<= {R:g} m")),
    Bad("both-rates", addk("descent", "charges_per_day = 100"), "descent",
        ("exactly one of", "descent.production_t_hm_per_day", "descent.charges_per_day")),
    Bad("neither-rate", delk("descent", "production_t_hm_per_day"), "descent", ("exactly one of", "neither")),
    Bad("chute-tip-outside-throat", setk("chute", "length_m", "10.0"), f"{DUMP}[1].rings[1].notch",
        ("chute.length_m = 10 m at", "outside the throat", f"R = {R:g} m")),
    Bad("chute-tip-below-setpoint", setk("chute", "pivot_height_m", str(SETPOINT)), f"{DUMP}[1].rings[1].notch",
        (f"not above the stock-line set point ({SETPOINT:g} m)", f"chute.pivot_height_m = {SETPOINT:g} m")),
    Bad("gas-flow-zero", setk("gas", "flow_nm3_min", "0"), "gas.flow_nm3_min", ("(0, 50000] Nm3/min",)),
    Bad("gas-profile-lengths", addk("gas", "inlet_profile_r_m = [0, 3, 6]\ninlet_profile_weight = [1, 2]"),
        "gas.inlet_profile_weight", ("as many entries",)),
    Bad("gas-top-pressure", setk("gas", "top_pressure_bar_abs", "50"), "gas.top_pressure_bar_abs",
        ("[0.5, 10] bar",)),
    Bad("gas-composition", addk("gas", "co_mole_fraction = 0.5"), "gas.n2_mole_fraction", ("sum to 1",)),
    Bad("model-unknown", setk("model", "charging", '"dme"'), "model.charging", ("must be one of", "'profile', 'dem'")),
    Bad("unknown-liner", setk("chute", "liner", '"rockbx"'), "chute.liner",
        ("must be one of", "'straight', 'rockbox', 'hybrid'")),
    Bad("dem-bed-porosity", append('\n[dem]\nbed_porosity = "lattice"\n'), "dem.bed_porosity",
        ("must be one of", "'parcels', 'materials'")),
    # rules that need the model (coupling.model.build_model)
    Bad("stockrod-at-2R/3", setk("descent", "stockrod_radius_m", f"{2 * R / 3:.12g}"), "descent.stockrod_radius_m",
        ("2R/3", "singular")),
    Bad("negative-axis-speed", setk("descent", "rod_speed_mm_s", "6"), "descent.rod_speed_mm_s",
        ("descent.rod_speed_mm_s = 6.0:", "negative descent speed", "r = 0 m")),
    Bad("dump-overfills-throat", setk(DUMP, "mass_t", "300"), f"{DUMP}[1].mass_t", ("overfills the throat",)),
    # file-level errors
    Bad("invalid-toml", setk("chute", "rpm", "= 8.0"), "", ("not valid TOML", f"line {line_of('chute', 'rpm')}")),
    Bad("unclosed-array", setk("materials.coke", "sizes_mm", "[30, 45, 60"), "", ("not valid TOML",)),
    Bad("duplicate-key", addk("chute", "rpm = 9.0"), "", ("not valid TOML",)),
    Bad("missing-file", None, "", ("not found",)),
]

SUBPROCESS_IDS = ["string-for-number", "rpm-31", "typo-throat-radius", "negative-axis-speed",
                  "invalid-toml", "missing-file"]


def _write_case(bad: Bad, tmp_path: Path) -> Path:
    path = tmp_path / "case.toml"
    if bad.edit is not None:
        text = bad.edit(DEMO_TEXT)
        assert text != DEMO_TEXT
        path.write_text(text, encoding="utf-8")
    return path


def _check_refusal(bad: Bad, rc: int, err: str, case_path: Path, out_dir: Path) -> None:
    assert rc == 2, err
    assert "Traceback" not in err, err
    assert err.startswith("bfsim: "), err
    assert str(case_path) in err, err
    if bad.key:
        # the dotted key, as a whole word (not just a prefix of a longer key)
        assert re.search(re.escape(bad.key) + r"(?![\w.\[])", err), err
    for frag in bad.says:
        assert frag in err, f"{frag!r} not in: {err}"
    assert not out_dir.exists(), "a refused case must leave no output folder"


def test_at_least_30_malformed_cases():
    assert len(BAD) >= 30
    assert len({b.id for b in BAD}) == len(BAD)


@pytest.mark.parametrize("bad", BAD, ids=[b.id for b in BAD])
def test_refused_in_process(bad, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    case_path = _write_case(bad, tmp_path)
    out_dir = tmp_path / "out"
    rc = cli.main(["run", str(case_path), "--out", str(out_dir)])
    captured = capsys.readouterr()
    _check_refusal(bad, rc, captured.err, case_path, out_dir)
    assert captured.out == ""


@pytest.mark.parametrize("bad", [b for b in BAD if b.id in SUBPROCESS_IDS], ids=SUBPROCESS_IDS)
def test_refused_by_the_cli_subprocess(bad, tmp_path):
    case_path = _write_case(bad, tmp_path)
    out_dir = tmp_path / "out"
    env = dict(os.environ, FIPY_SOLVERS="scipy", PYTHONPATH=str(ROOT))
    proc = subprocess.run([sys.executable, "-m", "coupling.cli", "run", str(case_path), "--out", str(out_dir)],
                          cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    _check_refusal(bad, proc.returncode, proc.stderr, case_path, out_dir)
    assert proc.stdout == ""


@pytest.mark.parametrize("bad", [b for b in BAD if b.edit is not None and b.key], ids=lambda b: b.id)
def test_check_command_refuses_too(bad, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    case_path = _write_case(bad, tmp_path)
    rc = cli.main(["check", str(case_path)])
    err = capsys.readouterr().err
    assert rc == 2 and bad.key in err and "Traceback" not in err, err


# --- positive checks --------------------------------------------------------------------------

def test_demo_checks_ok_subprocess():
    env = dict(os.environ, FIPY_SOLVERS="scipy", PYTHONPATH=str(ROOT))
    proc = subprocess.run([sys.executable, "-m", "coupling.cli", "check", str(DEMO)],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "ok" in proc.stdout
    assert proc.stderr == ""


def test_demo_checks_ok_in_process(capsys):
    assert cli.main(["check", str(DEMO)]) == 0
    want = f"ok ({len(D['program']['dumps'])} dumps per cycle, {D['case'].get('cycles', 1)} cycles)"
    assert want in capsys.readouterr().out


def test_error_carries_file_key_value(tmp_path):
    path = tmp_path / "case.toml"
    path.write_text(setk("chute", "rpm", "31")(DEMO_TEXT), encoding="utf-8")
    with pytest.raises(CaseError) as info:
        load_case(path)
    e = info.value
    assert e.file == str(path)
    assert e.key == "chute.rpm"
    assert e.value == 31
    assert "[0, 30] rpm" in e.rule
    assert str(e).startswith(f"{path}: chute.rpm = 31: ")


def test_cross_check_error_carries_file_key_value():
    with pytest.raises(CaseError) as info:
        loads_case(setk(DUMP, "material", '"sintr"', nth=2)(DEMO_TEXT), "x.toml")
    e = info.value
    assert (e.file, e.key, e.value) == ("x.toml", "program.dumps[2].material", "sintr")


def test_model_error_carries_file_key_value():
    case = loads_case(setk("descent", "rod_speed_mm_s", "6")(DEMO_TEXT), "x.toml")
    with pytest.raises(CaseError) as info:
        build_model(case)
    e = info.value
    assert (e.file, e.key) == ("x.toml", "descent.rod_speed_mm_s")
    assert e.value == pytest.approx(6.0)


def test_missing_file_error_names_the_file(tmp_path):
    path = tmp_path / "nope.toml"
    with pytest.raises(CaseError) as info:
        load_case(path)
    assert info.value.file == str(path) and info.value.key == ""


OUTPUT_COMMANDS = [
    ("run", lambda: [str(DEMO)]),
    ("run", lambda: [str(CASES_DIR / "lab" / "pile.toml")]),
    ("tradeoff", lambda: [str(DEMO)]),
    ("sweep", lambda: [str(CASES_DIR / "sweeps" / "demo-notch-coke.toml")]),
]


@pytest.mark.parametrize("cmd, args", OUTPUT_COMMANDS, ids=["run", "run-lab", "tradeoff", "sweep"])
@pytest.mark.parametrize("where", ["a file", "under a file"])
def test_an_output_path_that_cannot_be_a_folder_is_refused_before_any_work(cmd, args, where, tmp_path, capsys):
    """--out naming a file (or a path under one) is refused with exit status 2 and its words,
    no traceback and nothing written: `bfsim run demo.toml --out afile` was a NotADirectoryError
    traceback from the output-folder check (exit 1), after the model was built."""
    blocker = tmp_path / "afile"
    blocker.write_text("not a folder")
    out = blocker if where == "a file" else blocker / "sub"
    assert cli.main([cmd, *args(), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert (f"{out}: is a file, not an output folder" if where == "a file"
            else f"{out}: cannot be made, {blocker} is a file") in err, err
    assert blocker.read_text() == "not a folder" and sorted(tmp_path.iterdir()) == [blocker]


def test_an_unwritable_output_folder_is_refused(tmp_path, monkeypatch, capsys):
    """Where the nearest existing folder cannot be written (root ignores the mode bits, so
    os.access is stubbed to say so for it), the run is refused before any work."""
    ro = tmp_path / "ro"
    ro.mkdir()
    from coupling import outfolder
    real = os.access
    monkeypatch.setattr(outfolder.os, "access", lambda p, mode: False if Path(p) == ro else real(p, mode))
    assert cli.main(["run", str(DEMO), "--out", str(ro / "x")]) == 2
    assert f"{ro / 'x'}: cannot be made or written, {ro} is not writable" in capsys.readouterr().err
    assert list(ro.iterdir()) == []


@pytest.mark.parametrize("cmd, args", OUTPUT_COMMANDS, ids=["run", "run-lab", "tradeoff", "sweep"])
def test_a_second_run_into_a_busy_output_folder_is_refused(cmd, args, tmp_path, capsys):
    """Two runs into one folder would interleave their files: while one holds the folder's
    lock (coupling.outfolder), another is refused with exit 2, naming the holder, and writes
    nothing; once the lock is released the folder is free again."""
    import os as os_

    from coupling.outfolder import hold, lock_path
    out = tmp_path / "out"
    with hold(out):
        assert cli.main([cmd, *args(), "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert f"{out}: another bfsim run is writing there (pid {os_.getpid()})" in err and "Traceback" not in err
        assert not out.exists()
    assert not lock_path(out).exists() and list(tmp_path.iterdir()) == []     # removed by its holder


def test_the_output_lock_is_released_when_its_holder_dies(tmp_path):
    """flock belongs to the process: a killed holder leaves no stale lock."""
    import signal

    from coupling.outfolder import hold
    out = tmp_path / "out"
    code = f"from coupling.outfolder import hold\nimport time\nwith hold({str(out)!r}):\n    print('held', flush=True)\n    time.sleep(60)\n"
    child = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True, cwd=ROOT,
                             env=dict(os.environ, PYTHONPATH=str(ROOT)))
    try:
        assert child.stdout.readline().strip() == "held"
        with pytest.raises(Exception, match="another bfsim run"):
            with hold(out):
                pass
    finally:
        child.send_signal(signal.SIGKILL)
        child.wait(timeout=30)
    with hold(out):                       # free again
        pass


def test_a_refused_run_leaves_no_folder_it_made_for_its_lock(tmp_path, capsys):
    """The lock file's folder is made for the run; a run refused after taking the lock (here
    by a DEM charger's refusal as the model is built) leaves none of it behind."""
    text = (CASES_DIR / "demo-dem-quick.toml").read_text(encoding="utf-8").replace(
        "[dem]\n", '[dem]\nchute = "walls"\nspout_radius_m = 0.05\n', 1)
    text = re.sub(r"(?m)^sector_deg = .*$", "sector_deg = 360.0", text)
    case = tmp_path / "c.toml"
    case.write_text(text)
    out = tmp_path / "new" / "deep" / "out"
    assert cli.main(["run", str(case), "--out", str(out), "--quiet"]) == 2
    assert "dem.spout_radius_m" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.toml"]


def test_the_lock_follows_its_file_when_the_holder_removed_it_meanwhile(tmp_path, monkeypatch):
    """A run that opened the lock file just before its holder ended (and removed it) locks a
    file no name leads to: hold() sees the name lead elsewhere (or nowhere) and locks anew."""
    from coupling import outfolder
    out = tmp_path / "out"
    real, calls = outfolder._open, []

    def racing(path):
        fd = real(path)
        calls.append(path)
        if len(calls) == 1:
            os.unlink(path)          # the holder, ending, removes the file this run has just opened
        return fd
    monkeypatch.setattr(outfolder, "_open", racing)
    with outfolder.hold(out) as path:
        assert len(calls) == 2 and path.exists()
        monkeypatch.setattr(outfolder, "_open", real)
        with pytest.raises(outfolder.FolderBusy):    # and it is the lock others see
            with outfolder.hold(out):
                pass


def test_a_case_file_saved_with_a_byte_order_mark_is_read(tmp_path, capsys):
    """Windows editors save UTF-8 with a byte-order mark; it read as 'not valid TOML: Invalid
    statement (at line 1, column 1)'.  Case, lab, sweep and ladder files are now read past it,
    to the same case as without it."""
    bom = tmp_path / "bom.toml"
    bom.write_bytes(b"\xef\xbb\xbf" + DEMO.read_bytes())
    assert load_case(bom).case == load_case(DEMO).case
    assert cli.main(["check", str(bom)]) == 0
    lab = tmp_path / "pile.toml"
    lab.write_bytes(b"\xef\xbb\xbf" + (CASES_DIR / "lab" / "pile.toml").read_bytes())
    assert cli.main(["check", str(lab)]) == 0
    from coupling.sweep import load_sweep
    from coupling.tradeoff import load_ladder
    (tmp_path / "demo.toml").write_bytes(b"\xef\xbb\xbf" + DEMO.read_bytes())
    sweep = tmp_path / "s.toml"
    sweep.write_bytes(b"\xef\xbb\xbf" + b'[sweep]\nname = "t"\nbase = "demo.toml"\n[[sweep.parameters]]\n'
                      b'key = "chute.rpm"\nvalues = [8.0, 9.0]\n')
    assert len(load_sweep(sweep)["points"]) == 2
    ladder = tmp_path / "l.toml"
    ladder.write_bytes(b"\xef\xbb\xbf" + (ROOT / "cases" / "ladders" / "quick.toml").read_bytes())
    assert load_ladder(ladder)[1]


def test_a_sweep_or_ladder_file_not_in_utf8_is_refused_by_name(tmp_path):
    from coupling.sweep import load_sweep
    from coupling.tradeoff import load_ladder
    bad = tmp_path / "bad.toml"
    bad.write_bytes(b"\xff\xfe[sweep]\n")
    with pytest.raises(CaseError, match="cannot read the sweep file"):
        load_sweep(bad)
    with pytest.raises(CaseError, match="cannot read the ladder"):
        load_ladder(bad)
