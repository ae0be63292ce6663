"""Freezing and the bank of the DEM charger (a mixin of charging.dem_charger.DemCharger).

Between chunks of a dump, parcels slower than `dem.freeze_speed_m_s` for `dem.freeze_time_s`
and deeper than the freeze depth below the local surface (the highest parcel top of their
polar cell) are frozen: they stay in the engine and still give contacts, but do not move.
Before a dump, the frozen parcels within the freeze depth of the surface may move again.

The bank: a frozen parcel deeper than freeze depth + 2 × the largest parcel diameter below
the local surface can never be touched by a moving one (the frozen parcels above it are a
solid floor at least two parcels thick), so it leaves the engine for ``self.bank``, where
it costs nothing per step and nothing at a list rebuild.  That floor is not watertight for
the smallest parcels (a random packing of parcels up to 4× their size has openings they
pass, squeezed by a heavy parcel landing on them), so the support's held parcels (its seal
and the spheres on the axis, charging.dem_support) are never banked: what slips through
stops on the seal instead of falling to the domain bottom.  The bank descends with the bed,
is counted in the mass, the cell fields and the particle output, and a banked parcel that
comes within freeze depth + one diameter of the surface (the surface may sink more than
the bed at a radius where the descent stretches the layers) returns to the engine, frozen.
"""

from __future__ import annotations

import math

import numpy as np

from .burden import Burden
from .dem.particles import Particles
from .dem_surface import polar_surface


class FrozenBed:
    """The freezing, banking and thawing of DemCharger (its engine, bank, classes, case,
    throat, freeze_depth_m, bank_depth_m, unbank_depth_m, slow_s and support)."""

    def _polar_tops(self):
        """(radial bins, sectors, highest parcel top per polar cell [m]) of the engine's
        parcels: dem.surface_bins bins, sectors about two bins wide at the wall.  The support's
        held parcels (`support`: the seal and the spheres on the axis) are left out: they lie
        under the rest, and a polar cell that holds only them (near the axis, where a cell
        is narrower than a parcel) would put the surface there."""
        p, d = self.engine.particles, self.case.dem
        nb = d.surface_bins
        dr = self.throat.radius_m / nb
        ns = int(np.clip(math.ceil(math.radians(d.sector_deg) * self.throat.radius_m / (2.0 * dr)), 12, 720))
        top = ~self.support[p.pid]
        _c, _zr, zmap = polar_surface(p.position_m[top], p.radius_m[top], self.throat.radius_m, nb, n_sectors=ns,
                                      sector_deg=d.sector_deg)
        return nb, ns, zmap

    def _depth_below_lowest(self, pos_m, radius_m) -> np.ndarray:
        """The bank's depth: the lowest surface near a parcel minus the parcel's top [m].

        "Near" is the parcel's radial bin and the bins within 2 × the largest parcel
        diameter of it, over all azimuths (the polar cells' surface, as in
        _depth_below_surface): a parcel is banked only if it is that deep under every
        surface a moving parcel could stand on next to it, so no hole opens under one.
        Bins without engine parcels are left out (depth +inf if none is near)."""
        nb, _ns, zmap = self._polar_tops()
        dr = self.throat.radius_m / nb
        ring = np.where(np.isfinite(zmap), zmap, np.inf).min(axis=1)
        w = int(math.ceil(2.0 * max(c.diameter_m for cl in self.classes.values() for c in cl) / dr))
        low = np.array([ring[max(0, i - w):i + w + 1].min() for i in range(nb)])
        r = np.hypot(pos_m[:, 0], pos_m[:, 1])
        ib = np.clip((r / self.throat.radius_m * nb).astype(np.int64), 0, nb - 1)
        top = low[ib]
        return np.where(np.isfinite(top), top - (pos_m[:, 2] + radius_m), np.inf)

    def _depth_below_surface(self) -> np.ndarray:
        """Per slot: the local surface over the parcel minus its top [m].

        The local surface is the highest top of the engine's parcels in the parcel's own
        polar cell (radial bin × azimuthal sector, sectors about two bins wide at the
        wall), not the ring's: a heap at one azimuth must not make the rest of its ring
        count as deep."""
        nb, ns, zmap = self._polar_tops()
        p = self.engine.particles
        r = np.hypot(p.position_m[:, 0], p.position_m[:, 1])
        ib = np.clip((r / self.throat.radius_m * nb).astype(np.int64), 0, nb - 1)
        th = np.mod(np.arctan2(p.position_m[:, 1], p.position_m[:, 0]), 2.0 * math.pi)
        js = np.clip((th / math.radians(self.case.dem.sector_deg) * ns).astype(np.int64), 0, ns - 1)
        return zmap[ib, js] - (p.position_m[:, 2] + p.radius_m)   # its own cell: NaN for a held support parcel only

    def _freeze(self, dt_s: float) -> None:
        d = self.case.dem
        if not d.freeze:
            return
        p = self.engine.particles
        moving = p.frozen == 0
        if not moving.any():
            return
        speed = np.linalg.norm(p.velocity_m_s, axis=1) + np.linalg.norm(p.omega_rad_s, axis=1) * p.radius_m
        slow = moving & (speed < d.freeze_speed_m_s)
        self.slow_s[p.pid[moving & ~slow]] = 0.0
        self.slow_s[p.pid[slow]] += dt_s
        ready = slow & (self.slow_s[p.pid] >= d.freeze_time_s)
        if self.freeze_depth_m > 0.0 and ready.any():
            ready &= self._depth_below_surface() >= self.freeze_depth_m
        if ready.any():
            p.frozen[ready] = 1
            p.velocity_m_s[ready] = 0.0
            p.omega_rad_s[ready] = 0.0
            if not self._bank_deep():
                self.engine.rebuild()   # frozen–frozen pairs leave the list

    def _bank_deep(self, min_count: int | None = None) -> bool:
        """Move the frozen parcels below bank_depth_m out of the engine (module docstring);
        only when there are enough of them to be worth a list rebuild.  True if any moved."""
        eng = self.engine
        p = eng.particles
        frozen = p.frozen == 1
        if not self.case.dem.freeze or int(frozen.sum()) < 50:
            return False
        deep = frozen & (self._depth_below_lowest(p.position_m, p.radius_m) >= self.bank_depth_m)
        deep &= p.position_m[:, 2] - p.radius_m < self.throat.top_m
        deep &= ~self.support[p.pid]     # the held support stays: the floor above it may let a small parcel in
        need = max(50, len(p) // 20) if min_count is None else min_count
        if int(deep.sum()) < max(need, 1):
            return False
        gone = eng.remove(deep)
        gone.force_n[:] = 0.0
        gone.torque_n_m[:] = 0.0
        self.bank = Particles.concat([self.bank, gone])
        return True

    def _unbank_shallow(self) -> None:
        """Banked parcels that came within unbank_depth_m of the surface go back, frozen."""
        if len(self.bank) == 0 or self.engine is None or len(self.engine.particles) == 0:
            return
        b = self.bank
        shallow = self._depth_below_lowest(b.position_m, b.radius_m) < self.unbank_depth_m
        if shallow.any():
            back = b.subset(shallow)
            self.bank = b.subset(~shallow)
            self.engine.add_particles(back, keep_pid=True)

    def _unfreeze_top(self, burden: Burden) -> None:
        """Before a dump: parcels within freeze_depth of the surface may move again (also the
        initial bed's: a frozen parcel hit by the stream would be an infinitely heavy one)."""
        d = self.case.dem
        self._unbank_shallow()
        p = self.engine.particles
        if not d.freeze or self.freeze_depth_m <= 0.0 or len(p) == 0:
            return
        top = (p.frozen == 1) & (self._depth_below_surface() < self.freeze_depth_m)
        top &= ~self.support[p.pid]
        if top.any():
            p.frozen[top] = 0
            self.slow_s[p.pid[top]] = 0.0
            self.engine.rebuild()
