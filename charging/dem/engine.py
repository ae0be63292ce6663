"""The DEM engine: particles, walls and contact models, advanced in time by a scene.

    eng = Engine(particles, registry, walls=[Plane(...)], dt_s=None)   # None: recommended Δt
    eng.run(steps)            # jitted loop; rebuilds the neighbour list when needed
    eng.particles.by_pid("position_m")

Particles may be added (``add_particles``: insertion) and removed (``remove``: sampling
planes, the domain bottom) between calls of ``run``; walls may be replaced
(``set_wall``: the rotating, tilting chute).  An engine may start empty when it is given
``template`` particles (the sizes and materials to come) for its time step.  Particles may
be frozen and unfrozen (``freeze``/``unfreeze``, freeze.py), and the domain may be a
periodic sector about the furnace axis (``sector=Sector(Θ)``, sector.py: seam contacts and
the wrap at each rebuild).  The cost controls are described in docs/dem-costs.md.

Construction refuses an unsafe Δt (timestep.UnsafeTimestepError names the safe value) and
material pairs without a contact model.  ``drag`` (gas_drag.drag_table) lets the rising gas drag
the particles in free flight.  ``run`` stops with OverlapError, naming the
particle, when a contact overlaps more than ``overlap_guard`` × the smaller radius.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import exact
from . import neighbours as nbm
from . import threads as dem_threads
from .forces import forces_parallel, forces_serial
from .gas_drag import NCOL, no_drag
from .particles import Particles
from .registry import NORMAL_HERTZ, ContactRegistry, P_KN
from .sector import SeamList, Sector, seam_forces
from .stepper import OK, OVERLAP, REBUILD, run_parallel, run_serial
from .timestep import advise, check_timestep
from .walls import pack_walls


class OverlapError(RuntimeError):
    """A contact overlapped more than the guard allows, or a particle left the finite numbers;
    the message names the particle."""


class OverlapGuardError(OverlapError):
    """A contact overlapped more than `overlap_guard` × the smaller radius.  The guard only stops
    the run, so a run resumed from a checkpoint before the stop with a higher guard is the run
    made with that guard from the start (coupling/cli.py, `_check_resumable`)."""


@dataclass
class NeighbourList:
    start: np.ndarray      # (N+1,) int64
    partner: np.ndarray    # (E,) int32 slots
    hist: np.ndarray       # (E, 6) float64: ξ_t, ξ_r [m]
    touch: np.ndarray      # (E,) uint8
    jside: np.ndarray      # (E, 6) float64: force [N] and torque [N·m] on the partner (parallel)
    rstart: np.ndarray     # (N+1,) int64 (parallel)
    rentry: np.ndarray     # (E,) int32 (parallel)
    own: np.ndarray        # (N, 6) float64 scratch: sums P_i of the own rows (forces.py)
    partner_sum: np.ndarray  # (N, 6) float64 scratch: sums Q_j as partner

    def as_tuple(self):
        return (self.start, self.partner, self.hist, self.touch, self.jside, self.rstart, self.rentry,
                self.own, self.partner_sum)

    def nbytes(self) -> int:
        return sum(a.nbytes for a in self.as_tuple())


class Engine:
    def __init__(self, particles: Particles, registry: ContactRegistry, walls=(), dt_s: float | None = None,
                 gravity_m_s2=(0.0, 0.0, -9.81), skin_m: float | None = None, overlap_guard: float = 0.1,
                 parallel: bool | None = None, viscous_kg_s: float = 0.0, max_impact_speed_m_s: float = 5.0,
                 template: Particles | None = None, sector: Sector | None = None, drag: np.ndarray | None = None):
        n = len(particles)
        probe = particles if template is None else Particles.concat([particles, template])
        if len(probe) == 0:
            raise ValueError("Engine needs at least one particle, or template particles for its time step")
        self.registry = registry
        self._check_materials(probe)
        self.particles = particles
        self.walls = list(walls)
        self.wall_kind, self.wall_material, self.wall_geom = pack_walls(self.walls, registry.index)
        self.sector = sector
        self.seam = SeamList.empty()
        self._seam_pid = (np.zeros(0, np.int64), np.zeros(0, np.int64))
        if sector is not None:
            sector.check_walls(self.walls, self.wall_kind, self.wall_geom)
        self.max_impact_speed_m_s = float(max_impact_speed_m_s)
        self.advice = advise(registry, probe.material, probe.radius_m, probe.mass_kg,
                             self.wall_material, max_impact_speed_m_s)
        self.dt_s = check_timestep(dt_s, self.advice)
        self.next_pid = int(particles.pid.max()) + 1 if n else 0
        if not 0.0 < overlap_guard < 1.0:
            raise ValueError(f"overlap_guard = {overlap_guard} must be in (0, 1)")
        self.overlap_guard = overlap_guard
        self.gravity_m_s2 = tuple(float(g) for g in gravity_m_s2)
        self.skin_m = 0.4 * float(probe.radius_m.max()) if skin_m is None else float(skin_m)
        if not self.skin_m > 0.0:
            raise ValueError(f"skin_m = {skin_m} must be > 0")
        # None: the process's setting (charging.dem.threads, `bfsim run --threads N`)
        self._parallel = dem_threads.parallel() if parallel is None else bool(parallel)
        self.viscous_kg_s = float(viscous_kg_s)
        self.drag = self._checked_drag(drag)
        nw = len(self.walls)
        self.wall_hist = np.zeros((n * nw, 6))
        self.wall_touch = np.zeros(n * nw, np.uint8)
        self.worst = np.zeros(n)
        #: the largest contact overlap / smaller radius seen by any step so far (the overlap
        #: guard's figure; a caller may reset it to 0)
        self.peak_overlap = np.zeros(1)
        self.nlist: NeighbourList | None = None
        self._list_pid = np.zeros(0, np.int64)   # pid of each slot of the current list
        self._old_slot = None                   # set by add/remove: slot -> slot of the current list
        self.steps_done = 0
        self.time_s = 0.0
        self.rebuilds = 0
        self.rebuild()
        if n:
            self._evaluate_forces()

    def _checked_drag(self, drag) -> np.ndarray:
        """The gas-drag table (gas_drag.drag_table; None: no drag), one row per registry material."""
        if drag is None or len(drag) == 0:
            return no_drag()
        drag = np.ascontiguousarray(drag, np.float64)
        if drag.shape != (len(self.registry.materials), NCOL) or not np.all(np.isfinite(drag)):
            raise ValueError(f"drag: a finite ({len(self.registry.materials)}, {NCOL}) table (gas_drag.drag_table) "
                             f"is needed, got shape {drag.shape}")
        return drag

    @property
    def parallel(self) -> bool:
        """prange kernels (True) or the serial ones; both give bit-identical results."""
        return self._parallel

    @parallel.setter
    def parallel(self, value: bool) -> None:
        if bool(value) != self._parallel:
            self._parallel = bool(value)
            self.rebuild()  # the prange variant needs the partner slots and the reverse index

    def _check_materials(self, p: Particles) -> None:
        nm = len(self.registry.materials)
        if len(p) and (p.material.min() < 0 or p.material.max() >= nm):
            raise ValueError(f"particle material ids must be in [0, {nm - 1}]")

    # ---- a changing population and moving walls ------------------------------------
    def add_particles(self, new: Particles, keep_pid: bool = False) -> np.ndarray:
        """Append particles (new pids are assigned, or with ``keep_pid`` their own, which must
        be pids this engine issued and no longer holds); returns their pids.

        Refuses (UnsafeTimestepError) particles whose size or material would make the
        engine's Δt unsafe; the caller should have given them as ``template``.
        """
        if len(new) == 0:
            return np.zeros(0, np.int64)
        self._check_materials(new)
        adv = advise(self.registry, new.material, new.radius_m, new.mass_kg, self.wall_material,
                     self.max_impact_speed_m_s)
        check_timestep(self.dt_s, adv)
        new = new.subset(slice(None))
        if keep_pid:
            if np.any(new.pid >= self.next_pid) or np.any(np.isin(new.pid, self.particles.pid)):
                raise ValueError("add_particles(keep_pid=True): a pid was not issued by this engine or is still in it")
        else:
            new.pid = np.arange(self.next_pid, self.next_pid + len(new), dtype=np.int64)
            self.next_pid += len(new)
        n0 = len(self.particles)
        base = self._slot_map()
        self.particles = Particles.concat([self.particles, new])
        self._old_slot = np.concatenate([base, np.full(len(new), -1, np.int64)])
        nw = len(self.walls)
        self.wall_hist = np.concatenate([self.wall_hist, np.zeros((len(new) * nw, 6))])
        self.wall_touch = np.concatenate([self.wall_touch, np.zeros(len(new) * nw, np.uint8)])
        self.worst = np.zeros(len(self.particles))
        self.rebuild()
        self._evaluate_forces()
        assert len(self.particles) == n0 + len(new)
        return new.pid.copy()

    def remove(self, mask: np.ndarray) -> Particles:
        """Remove the slots where ``mask`` is true; returns them (a copy, with their pids)."""
        mask = np.asarray(mask, bool)
        if mask.shape != (len(self.particles),):
            raise ValueError("remove: the mask needs one entry per particle slot")
        gone = self.particles.subset(mask)
        if not mask.any():
            return gone
        keep = ~mask
        base = self._slot_map()
        self.particles = self.particles.subset(keep)
        self._old_slot = base[keep]
        nw = len(self.walls)
        if nw:
            self.wall_hist = np.ascontiguousarray(self.wall_hist.reshape(-1, nw, 6)[keep].reshape(-1, 6))
            self.wall_touch = np.ascontiguousarray(self.wall_touch.reshape(-1, nw)[keep].reshape(-1))
        self.worst = np.zeros(len(self.particles))
        self.rebuild()
        if len(self.particles):
            self._evaluate_forces()
        return gone

    def freeze(self, mask: np.ndarray) -> int:
        """Freeze the slots where ``mask`` is true: they stop moving (v = ω = 0) and their
        pairs with other frozen particles leave the neighbour list (they cost nothing);
        they still give contacts to moving particles.  The contact history of a pair of
        two frozen particles is dropped (it restarts from zero if they are unfrozen).
        Returns how many particles changed state."""
        return self._set_frozen(mask, 1)

    def unfreeze(self, mask: np.ndarray) -> int:
        """Unfreeze the slots where ``mask`` is true (they start again from rest)."""
        return self._set_frozen(mask, 0)

    def _set_frozen(self, mask, value: int) -> int:
        p = self.particles
        mask = np.asarray(mask, bool)
        if mask.shape != (len(p),):
            raise ValueError("freeze/unfreeze: the mask needs one entry per particle slot")
        change = mask & (p.frozen != value)
        k = int(change.sum())
        if k == 0:
            return 0
        p.frozen[change] = value
        for a in (p.velocity_m_s, p.omega_rad_s, p.velocity_pred_m_s, p.omega_pred_rad_s):
            a[change] = 0.0
        self.rebuild()
        self._evaluate_forces()
        return k

    def _slot_map(self) -> np.ndarray:
        """Slot of the current list for each current slot (identity unless add/remove pending)."""
        if self._old_slot is not None:
            return self._old_slot
        return np.arange(len(self.particles), dtype=np.int64)

    def set_wall(self, k: int, wall) -> None:
        """Replace wall k by a moved one (same kind and material: its contact history stays)."""
        kind, geom = wall.pack()
        if kind != self.wall_kind[k] or self.registry.index(wall.material) != self.wall_material[k]:
            raise ValueError(f"set_wall({k}): a wall can only be moved, not changed in kind or material")
        self.walls[k] = wall
        self.wall_geom[k] = geom

    def set_wall_geometry(self, k: int, geom: np.ndarray) -> None:
        """Overwrite wall k's packed geometry in place (hot path of moving walls)."""
        self.wall_geom[k, :] = geom

    # ---------------------------------------------------------------------------------
    def _pt(self):
        p = self.particles
        return (p.position_m, p.velocity_m_s, p.omega_rad_s, p.force_n, p.torque_n_m, p.radius_m,
                p.mass_kg, p.inertia_kg_m2, p.material, p.rolling_coef, p.frozen, p.position_at_build_m,
                p.velocity_pred_m_s, p.omega_pred_rad_s)

    def _wl(self):
        return (self.wall_kind, self.wall_material, self.wall_geom, self.wall_hist, self.wall_touch)

    def _md(self):
        return (self.registry.codes, self.registry.params)

    def _evaluate_forces(self) -> None:
        """Forces at the current state without advancing (Δt = 0: no history increment, no kick)."""
        self.particles.velocity_pred_m_s[:] = self.particles.velocity_m_s
        self.particles.omega_pred_rad_s[:] = self.particles.omega_rad_s
        fn = forces_parallel if self.parallel else forces_serial
        fn(self._pt(), self.nlist.as_tuple(), self._wl(), self._md(), 0.0, 0.0, 0.0, 0.0, 0.0, self.worst)
        if len(self.seam.i):
            seam_forces(self._pt(), self.seam.as_tuple(), self._md(), 0.0, *self._cs(), self.worst)
        self._check_overlap()

    def _cs(self) -> tuple[float, float]:
        return (self.sector.cos, self.sector.sin) if self.sector is not None else (1.0, 0.0)

    def rebuild(self, _shuffle: np.random.Generator | None = None) -> None:
        """Sort particles by cell, rebuild the half list, carry the contact history by pid.

        ``_shuffle`` (tests only) permutes the particles within each cell at random, so that
        slots change while the list stays valid.
        """
        old_contacts = self.sector.before_rebuild(self) if self.sector is not None else None
        p = self.particles
        n = len(p)
        base = self._slot_map()
        self._old_slot = None
        if n == 0:
            self.seam = SeamList.empty()
            z = np.zeros(0, np.int32)
            self.nlist = NeighbourList(np.zeros(1, np.int64), z, np.zeros((0, 6)), np.zeros(0, np.uint8),
                                       np.zeros((0, 6)), np.zeros(1, np.int64), z, np.zeros((0, 6)),
                                       np.zeros((0, 6)))
            self._list_pid = p.pid.copy()
            self.rebuilds += 1
            return
        lo, cell, dims = nbm.grid_for(p.position_m, nbm.cell_size_m(p.radius_m, self.skin_m))
        cid = nbm.cell_index(p.position_m, lo, cell, dims)
        order, cell_start = nbm.counting_sort(cid, int(np.prod(dims)))
        if _shuffle is not None:
            for c in np.nonzero(np.diff(cell_start) > 1)[0]:
                seg = order[cell_start[c]:cell_start[c + 1]]
                order[cell_start[c]:cell_start[c + 1]] = _shuffle.permutation(seg)
        old = self.nlist
        old_pid = self._list_pid
        p.reorder(order)
        cid = cid[order]
        nw = len(self.walls)
        if nw:
            self.wall_hist = np.ascontiguousarray(self.wall_hist.reshape(n, nw, 6)[order].reshape(n * nw, 6))
            self.wall_touch = np.ascontiguousarray(self.wall_touch.reshape(n, nw)[order].reshape(n * nw))
        start, partner = nbm.build_half_list(p.position_m, p.radius_m, p.pid, p.frozen, cid, cell_start,
                                             dims, self.skin_m)
        e = len(partner)
        hist = np.zeros((e, 6))
        touch = np.zeros(e, np.uint8)
        if old is not None:
            nbm.carry_history(start, partner, p.pid, np.ascontiguousarray(base[order]), old.start,
                              np.ascontiguousarray(old_pid[old.partner]), old.hist, old.touch, hist, touch)
        if self.parallel:
            rstart, rentry = nbm.reverse_index(start, partner, n)
            jside = np.zeros((e, 6))
        else:  # the serial kernel scatters: no partner slots, no reverse index
            rstart, rentry = np.zeros(1, np.int64), np.zeros(0, np.int32)
            jside = np.zeros((0, 6))
        partner_sum = np.zeros((n, 6))
        self.nlist = NeighbourList(start, partner, hist, touch, jside, rstart, rentry, np.zeros((n, 6)),
                                   partner_sum)
        p.position_at_build_m[:] = p.position_m
        self._list_pid = p.pid.copy()
        if self.sector is not None:
            self.sector.after_rebuild(self, old_contacts)
        self.rebuilds += 1

    def _check_finite(self) -> None:
        """Stop, naming the particle, when a position or velocity is no longer finite."""
        p = self.particles
        bad = ~(np.isfinite(p.position_m).all(axis=1) & np.isfinite(p.velocity_m_s).all(axis=1))
        if bad.any():
            k = int(np.argmax(bad))
            raise OverlapError(
                f"particle pid {int(p.pid[k])} (material {self.registry.materials[p.material[k]].name!r}, radius "
                f"{p.radius_m[k]:.4g} m) has a non-finite position or velocity at step {self.steps_done} "
                f"(t = {self.time_s:.6g} s); it was at {np.array2string(p.position_at_build_m[k], precision=4)} m "
                f"at the last neighbour-list build")

    def _check_overlap(self) -> None:
        if len(self.worst) == 0:
            return
        k = int(np.argmax(self.worst))
        if self.worst[k] > self.overlap_guard:
            p = self.particles
            raise OverlapGuardError(
                f"overlap {self.worst[k]:.3g} × radius exceeds the guard {self.overlap_guard} at step "
                f"{self.steps_done} (t = {self.time_s:.6g} s): particle pid {int(p.pid[k])} "
                f"(material {self.registry.materials[p.material[k]].name!r}, radius {p.radius_m[k]:.4g} m, "
                f"at {np.array2string(p.position_m[k], precision=4)} m). The particles are too soft for the "
                f"loads of this scene, or the time step ({self.dt_s:.3g} s) too long for its speeds.")

    # ---------------------------------------------------------------------------------
    def run(self, steps: int) -> None:
        """Advance ``steps`` time steps."""
        runner = run_parallel if self.parallel else run_serial
        gx, gy, gz = self.gravity_m_s2
        half_skin2 = (0.5 * self.skin_m) ** 2
        left = int(steps)
        if len(self.particles) == 0:   # nothing to integrate: time passes
            self.steps_done += left
            self.time_s = self.steps_done * self.dt_s
            return
        resume = False
        cs, sn = self._cs()
        while left > 0:
            done, status, _slot = runner(left, resume, self._pt(), self.nlist.as_tuple(), self._wl(),
                                         self._md(), self.dt_s, gx, gy, gz, self.viscous_kg_s, self.drag,
                                         half_skin2, self.overlap_guard, self.worst, self.seam.as_tuple(), cs, sn,
                                         self.peak_overlap)
            left -= done
            self.steps_done += done
            self.time_s = self.steps_done * self.dt_s
            self._check_finite()
            resume = False
            if status == REBUILD:
                self.rebuild()
                resume = True
            elif status == OVERLAP:
                self._check_overlap()
            else:
                assert status == OK

    # ---------------------------------------------------------------------------------
    def nbytes(self) -> int:
        """Memory held by the engine's arrays (particles, list, wall history, scratch)."""
        return (self.particles.nbytes() + self.nlist.nbytes() + self.wall_hist.nbytes
                + self.wall_touch.nbytes + self.worst.nbytes + sum(a.nbytes for a in self.seam.as_tuple()))

    def contacts(self) -> int:
        """Particle–particle contacts at the last force evaluation."""
        return int(self.nlist.touch.sum())

    def elastic_energy_j(self) -> float:
        """Normal elastic energy of all contacts: (8/15)·E*·sqrt(R*)·δ^(5/2) (Hertz), k·δ²/2 (Hooke)."""
        p, nl = self.particles, self.nlist
        own = np.repeat(np.arange(len(p)), np.diff(nl.start))
        d = p.position_m[nl.partner] - p.position_m[own]
        r = np.sqrt(np.einsum("ij,ij->i", d, d))
        ri, rj = p.radius_m[own], p.radius_m[nl.partner]
        delta = np.maximum(ri + rj - r, 0.0)
        total = float(np.sum(self._spring_energy(p.material[own], p.material[nl.partner], delta, ri * rj / (ri + rj))))
        if len(self.seam.i):   # periodic sector: contacts with the +Θ images
            si, sj = self.seam.i, self.seam.j
            img = p.position_m[sj].copy()
            c, s = self._cs()
            xj, yj = p.position_m[sj, 0], p.position_m[sj, 1]
            img[:, 0], img[:, 1] = c * xj - s * yj, s * xj + c * yj
            r = np.linalg.norm(img - p.position_m[si], axis=1)
            ri, rj = p.radius_m[si], p.radius_m[sj]
            total += float(np.sum(self._spring_energy(p.material[si], p.material[sj], np.maximum(ri + rj - r, 0.0),
                                                      ri * rj / (ri + rj))))
        from .walls import geometry_tuple, wall_geometry
        for w in range(len(self.walls)):
            g = geometry_tuple(self.wall_geom[w])
            for i in range(len(p)):
                dl = wall_geometry(self.wall_kind[w], g, *p.position_m[i], p.radius_m[i])[0]
                if dl > 0.0:
                    total += float(self._spring_energy(np.array([p.material[i]]), np.array([self.wall_material[w]]),
                                                       np.array([dl]), np.array([p.radius_m[i]]))[0])
        return total

    def _spring_energy(self, ma, mb, delta, rstar):
        kn = self.registry.params[ma, mb, P_KN]
        hertz = self.registry.codes[ma, mb, 0] == NORMAL_HERTZ
        return np.where(hertz, (8.0 / 15.0) * kn * np.sqrt(rstar) * delta**2.5, 0.5 * kn * delta**2)

    def potential_energy_j(self) -> float:
        """Gravitational potential −m·g·x (relative to the origin)."""
        p = self.particles
        m = p.frozen == 0
        return float(-np.sum(p.mass_kg[m] * exact.rows_dot(p.position_m[m], self.gravity_m_s2)))

    def total_energy_j(self) -> float:
        kt, kr = self.particles.kinetic_energy_j()
        return kt + kr + self.potential_energy_j() + self.elastic_energy_j()
