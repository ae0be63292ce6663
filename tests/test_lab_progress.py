"""The progress bar of a lab scene (coupling/lab_progress.py): a delivery scene's simulated
seconds, parcels and tonnes; a pile or bed scene's steps; quiet when disabled."""

from __future__ import annotations

import io
from pathlib import Path
from types import SimpleNamespace

from cases.lab_schema import load_lab_case
from charging.dem.delivery import run_delivery
from coupling.lab_progress import LabProgress

ROOT = Path(__file__).resolve().parents[1]


def test_delivery_bar_counts_simulated_seconds_to_the_end():
    case = load_lab_case(ROOT / "tests" / "data" / "delivery-quick.toml")
    buf = io.StringIO()
    bar = LabProgress(case, enabled=True, file=buf)
    run = run_delivery(case, progress=bar)
    assert bar.bar is not None
    total = bar.bar.total
    assert total == round(run["charge_time_s"] + case.delivery.drain_s, 1)
    last_n = bar.bar.n
    b = bar.bar
    bar.close({"simulated_time_s": run["simulated_s"],
               "mass": {"inserted_kg": run["inserted_kg"], "delivered_kg": run["delivered_kg"]}})
    assert b.n == b.total == round(run["simulated_s"], 1)
    text = buf.getvalue()
    assert "parcels alive" in text and "t delivered" in text and case.scene.name in text
    assert 0.0 <= last_n <= run["simulated_s"]      # reports come at most once a second of wall time
    assert bar.bar is None


def test_pile_bar_counts_steps_and_quiet_writes_nothing():
    case = SimpleNamespace(scene=SimpleNamespace(name="pile-x", kind="pile"),
                           pile=SimpleNamespace(settle_steps=300, collapse_steps=700))
    eng = SimpleNamespace(steps_done=450, particles=[0] * 12)
    buf = io.StringIO()
    bar = LabProgress(case, enabled=True, file=buf)
    bar("collapse", eng)
    assert bar.bar.total == 1000 and bar.bar.n == 450
    bar.close()
    assert "collapse, 12 particles" in buf.getvalue()
    quiet = io.StringIO()
    q = LabProgress(case, enabled=False, file=quiet)
    q("collapse", eng)
    q.close()
    assert quiet.getvalue() == "" and q.bar is None
    assert LabProgress(case, file=io.StringIO()).enabled is False     # not a terminal: no bar (lines instead)
    bed = SimpleNamespace(scene=SimpleNamespace(name="bed-x", kind="bed"),
                          bed=SimpleNamespace(damped_steps=200, free_steps=50))
    bb = LabProgress(bed, enabled=True, file=io.StringIO())
    bb("free", SimpleNamespace(steps_done=250, particles=[0]))
    assert bb.bar.total == 250 and bb.bar.n == 250
    bb.close({"steps": 250})


def test_close_shows_where_the_scene_ended():
    case = SimpleNamespace(scene=SimpleNamespace(name="d", kind="delivery"), delivery=SimpleNamespace(drain_s=8.0))
    buf = io.StringIO()
    bar = LabProgress(case, enabled=True, file=buf)
    bar(dict(time_s=10.0, charge_s=80.0, alive=5, inserted_kg=1e3, delivered_kg=5e2))
    assert bar.bar.total == 88.0
    b = bar.bar
    bar.close({"simulated_time_s": 83.04})       # the drain ended early, at 3 s
    assert b.n == b.total == 83.0 and bar.bar is None


def test_a_resumed_delivery_bar_starts_where_the_scene_resumes():
    """tqdm's rate and ETA count from the first report, so a resumed scene's ETA is not the
    rate of the seconds simulated before the stop."""
    case = SimpleNamespace(scene=SimpleNamespace(name="d", kind="delivery"), delivery=SimpleNamespace(drain_s=8.0))
    bar = LabProgress(case, enabled=True, file=io.StringIO())
    bar(dict(time_s=30.04, charge_s=80.0, alive=10, inserted_kg=1.0, delivered_kg=0.0))
    assert bar.bar.initial == 30.0 and bar.bar.n == 30.0 and bar.bar.total == 88.0
    bar.close()
