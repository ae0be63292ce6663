"""dem.sector_stream: how a periodic sector is fed (charging.dem_setup.gated_release_times and
DemCharger.charge_dump).  "gated" (the default) feeds the full rate only while the chute is over the sector;
"spread" (the default before 2026-12-24) feeds sector/360 of the rate all the time, the chute's azimuth seen
modulo the sector."""

import json
import math

import numpy as np
import pytest

from cases import loads_case
from charging.dem_setup import gated_release_times
from coupling.model import build_model

from .conftest import ROOT, edit_case

OMEGA = 2.0 * math.pi * 8.0 / 60.0       # 8 rpm


def _naive(window_s, phi0, omega, theta, dt=2e-5):
    """Step the chute's azimuth in time, add dt while it is over the sector, and note when each
    parcel's window time is reached."""
    out, acc, t, i = [], 0.0, 0.0, 0
    w = np.sort(window_s)
    while i < len(w):
        if (phi0 + omega * t) % (2.0 * math.pi) < theta:
            acc += dt
        t += dt
        while i < len(w) and acc >= w[i] - 1e-12:
            out.append(t)
            i += 1
    return np.array(out)


@pytest.mark.parametrize("phi0, theta_deg", [(0.0, 180.0), (1.0, 180.0), (4.0, 180.0), (0.3, 90.0), (5.9, 30.0),
                                             (7.5, 60.0)])
def test_gated_release_times_agree_with_stepping_the_chute(phi0, theta_deg):
    w = np.linspace(0.05, 12.0, 37)
    t = gated_release_times(w, phi0, OMEGA, math.radians(theta_deg))
    assert np.all(np.diff(t) >= 0.0)
    np.testing.assert_allclose(t, _naive(w, phi0, OMEGA, math.radians(theta_deg)), atol=3e-5)
    # every release is over the sector (a parcel due at a window's end is released there)
    az = (phi0 + OMEGA * t) % (2.0 * math.pi)
    assert np.all((az <= math.radians(theta_deg) + 1e-9) | (az >= 2.0 * math.pi - 1e-9))
    # the first parcel (no window time before it) leaves at once over the sector, else when the chute reaches it
    t0 = gated_release_times(np.zeros(1), phi0, OMEGA, math.radians(theta_deg))[0]
    p = phi0 % (2.0 * math.pi)
    assert t0 == pytest.approx(0.0 if p < math.radians(theta_deg) else (2.0 * math.pi - p) / OMEGA, abs=1e-12)


def test_a_gated_full_circle_is_the_plain_stream_and_a_stopped_chute_is_refused():
    w = np.linspace(0.0, 5.0, 11)
    np.testing.assert_allclose(gated_release_times(w, 2.0, OMEGA, 2.0 * math.pi), w, atol=1e-12)
    with pytest.raises(ValueError, match="rotating chute"):
        gated_release_times(w, 0.0, 0.0, math.pi)


QUICK = (ROOT / "cases" / "demo-dem-quick.toml").read_text()


def _azimuths_of_releases(stream, monkeypatch):
    """The chute's azimuth (mod 2 pi) at every batch release of the first dump of the quick case
    in a 180-degree sector fed `stream`-wise."""
    from charging.dem_charger import DemCharger
    from coupling.simulation import Simulation
    text = edit_case(QUICK, "[dem]\n", f'[dem]\nsector_deg = 180\nsector_stream = "{stream}"\n')
    model = build_model(loads_case(text))
    seen = []
    real = DemCharger._release

    def spy(self, *a, **k):
        seen.append(self.azimuth_rad % (2.0 * math.pi))
        return real(self, *a, **k)
    monkeypatch.setattr(DemCharger, "_release", spy)
    sim = Simulation(model)
    sim.step()
    rec = sim.state.dumps[-1]
    return np.array(seen), model, rec


def test_a_gated_sector_releases_only_while_the_chute_is_over_it(monkeypatch):
    """The quick case's first dump in a 180-degree sector: gated, every batch leaves while the
    chute's azimuth is within the sector (to one release interval), and the dump's parcels are
    all released; spread, the batches leave at every azimuth."""
    az, model, rec = _azimuths_of_releases("gated", monkeypatch)
    omega = 2.0 * math.pi * model.case.chute.rpm / 60.0
    slack = omega * 0.25                   # a release interval of the quick case is well under 0.25 s
    assert len(az) > 20
    assert np.all((az < math.pi + slack) | (az > 2.0 * math.pi - slack))
    assert rec["dem"]["parcels_inserted"] > 0 and rec["dem"]["parcel_mass_rel_error"] < 1e-12
    az_spread, _, _ = _azimuths_of_releases("spread", monkeypatch)
    assert np.mean(az_spread > math.pi + slack) > 0.3


def test_a_gated_sector_run_killed_inside_a_dump_resumes_to_the_same_figures(tmp_path):
    """The gated stream's release times depend on the chute's azimuth at the dump's start
    (DumpProgress.stream_az0_rad, kept in the in-dump checkpoint): a 180-degree sector of the
    one-cycle test case killed at dump 2's second in-dump checkpoint resumes inside dump 2 and
    ends with the uninterrupted run's figures, bit for bit.  (The killed run checkpoints after
    every chunk, so its kill comes however fast the machine: at 1.2 s of wall time apart, dump
    2 once ended before its second.)"""
    from .helpers import figures
    from .test_dem_cycle import ONE_CYCLE, bfsim, every_chunk
    case = tmp_path / "sector.toml"
    case.write_text(edit_case(ONE_CYCLE, "[dem]\n", "[dem]\nsector_deg = 180\n"))
    assert loads_case(case.read_text()).dem.sector_stream == "gated"       # the default
    whole = bfsim(["run", str(case), "--out", str(tmp_path / "whole"), "--quiet"])
    assert whole.returncode == 0, whole.stderr
    # the gas dump of a sector run carries the caveat on its centre flow index, on stderr too
    last = json.loads((tmp_path / "whole" / "summary.json").read_text())["dumps"][-1]
    assert "gas" in last and any("sector's pole fill" in w for w in last["warnings"])
    assert "sector's pole fill" in whole.stderr
    out = tmp_path / "out"
    often = every_chunk(case, tmp_path)
    killed = bfsim(["run", str(often), "--out", str(out), "--quiet"], {"BFSIM_KILL_AT": "after_mid_checkpoint_2:2"})
    assert killed.returncode == -9, killed.stderr
    resumed = bfsim(["run", str(often), "--out", str(out), "--quiet", "--resume"])
    assert resumed.returncode == 0, resumed.stderr
    assert "inside dump 2" in resumed.stderr
    ref = json.loads((tmp_path / "whole" / "summary.json").read_text())
    assert figures(json.loads((out / "summary.json").read_text())) == figures(ref)


def test_an_in_dump_checkpoint_without_the_stream_azimuth_is_refused_on_resume(tmp_path):
    """An in-dump checkpoint of a sector run written before the gated stream existed has no
    start azimuth (DumpProgress.stream_az0_rad): --resume refuses it with exit 2, naming the
    file and what to do, with no traceback, and leaves the checkpoint as it was."""
    import h5py
    from .test_dem_cycle import ONE_CYCLE, bfsim, every_chunk
    case = tmp_path / "sector.toml"
    case.write_text(edit_case(ONE_CYCLE, "[dem]\n", "[dem]\nsector_deg = 180\n"))
    case = every_chunk(case, tmp_path)          # the kill comes however fast the machine
    out = tmp_path / "out"
    killed = bfsim(["run", str(case), "--out", str(out), "--quiet"], {"BFSIM_KILL_AT": "after_mid_checkpoint_2:1"})
    assert killed.returncode == -9, killed.stderr
    mid = out / "checkpoints" / "dem_mid_charger.h5"
    with h5py.File(mid, "r+") as f:
        prog = json.loads(f.attrs["progress"])
        assert math.isfinite(prog.pop("stream_az0_rad"))
        f.attrs["progress"] = json.dumps(prog)
    before = mid.read_bytes()
    res = bfsim(["run", str(case), "--out", str(out), "--quiet", "--resume"])
    assert res.returncode == 2, res.stderr
    assert "Traceback" not in res.stderr
    assert "dem_mid_charger.h5" in res.stderr and "start azimuth" in res.stderr
    assert mid.read_bytes() == before
