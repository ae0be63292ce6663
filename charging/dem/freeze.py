"""Freezing particles that have come to rest under the burden surface (a cost control).

A particle is frozen when both hold:

* its speed |v| + R·|ω| has stayed below ``speed_m_s`` at every check for at least
  ``rest_s`` (checks every ``check_every`` steps; the rest time counts check intervals,
  so a particle that exceeds the threshold at a check starts again from zero);
* its centre lies at least ``depth_m`` below the local burden surface z_s(x, y).

Frozen particles are not integrated, and frozen–frozen pairs are left out of the
neighbour list (neighbours.py), so a bed that has settled costs only its contacts with
the moving particles above it; those contacts are computed as usual (a frozen particle is
an immobile sphere with its own material).  A frozen particle is unfrozen when

* a moving particle touches it with a speed above ``wake_speed_m_s`` (the stream has dug
  down to it), or
* the surface above it has come down to less than ``wake_depth_m`` (erosion, a slide), or
* the scene asks for it (``Engine.unfreeze``; e.g. before the burden descends).

Surface map z_s(x, y): the bed is binned into square columns of side ``cell_m`` (default
two largest diameters); the surface of a column is the highest top z + R of a particle in
it *that touches something* (flying particles of the stream do not count), and the local
surface of a particle is the highest of its own and the 8 neighbouring columns (a bed
that is not flat is then judged by its highest nearby point: conservative).  Columns with
no particle have no surface (−inf): a particle there is never deep.

What it changes (measured in docs/dem-costs.md): a frozen bed is rigid: it does not
compact any further under the load that comes on top, it does not transmit a slide, and
its frozen–frozen contacts lose their tangential history.  Hence the depth criterion:
the layers that still move are those within ``depth_m`` of the surface.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def contact_counts(eng) -> np.ndarray:
    """Contacts (pairs, seam pairs and walls) of every slot at the engine's last force evaluation."""
    p, nl = eng.particles, eng.nlist
    n = len(p)
    own = np.repeat(np.arange(n), np.diff(nl.start))
    t = nl.touch.astype(bool)
    c = np.bincount(own[t], minlength=n) + np.bincount(nl.partner[t], minlength=n)
    sl = eng.seam                      # periodic sector: contacts through the seam
    if len(sl.i):
        ts = sl.touch.astype(bool)
        c = c + np.bincount(sl.i[ts], minlength=n) + np.bincount(sl.j[ts], minlength=n)
    nw = len(eng.walls)
    if nw:
        c = c + eng.wall_touch.reshape(n, nw).sum(axis=1)
    return c


def surface_height_m(position_m: np.ndarray, radius_m: np.ndarray, cell_m: float,
                     use: np.ndarray | None = None, origin_m=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(local surface z_s of each particle, column tops [nx, ny], origin) on a square grid.

    Column top = max(z + R) over the particles with ``use`` true in the column; local
    surface = max over the 3×3 columns around the particle's.  −inf where no column has a
    particle.
    """
    n = len(position_m)
    use = np.ones(n, bool) if use is None else np.asarray(use, bool)
    lo = position_m[:, :2].min(axis=0) - 1e-9 if origin_m is None else np.asarray(origin_m, float)
    ij = np.floor((position_m[:, :2] - lo) / cell_m).astype(np.int64)
    dims = ij.max(axis=0) + 1 if n else np.ones(2, np.int64)
    top = np.full((dims[0] + 2, dims[1] + 2), -np.inf)   # padded by one column each side
    np.maximum.at(top, (ij[use, 0] + 1, ij[use, 1] + 1), position_m[use, 2] + radius_m[use])
    local = np.full(top.shape, -np.inf)
    for a in (-1, 0, 1):
        for b in (-1, 0, 1):
            local[1:-1, 1:-1] = np.maximum(local[1:-1, 1:-1],
                                           top[1 + a:top.shape[0] - 1 + a, 1 + b:top.shape[1] - 1 + b])
    return local[ij[:, 0] + 1, ij[:, 1] + 1], top[1:-1, 1:-1], lo


@dataclass
class Freezer:
    speed_m_s: float
    rest_s: float
    depth_m: float
    wake_speed_m_s: float = 0.1
    wake_depth_m: float | None = None   # default depth_m / 2
    cell_m: float | None = None         # default 2·(2 R_max)

    def __post_init__(self) -> None:
        if not self.speed_m_s > 0.0 or self.rest_s < 0.0 or self.depth_m < 0.0:
            raise ValueError("Freezer: speed_m_s > 0, rest_s >= 0 and depth_m >= 0 are needed")
        if self.wake_depth_m is None:
            self.wake_depth_m = 0.5 * self.depth_m
        self._rest = np.zeros(0)          # rest time per pid [s]
        self.frozen_total = 0
        self.woken_total = 0

    def _timers(self, eng) -> np.ndarray:
        if len(self._rest) < eng.next_pid:
            self._rest = np.concatenate([self._rest, np.zeros(eng.next_pid - len(self._rest))])
        return self._rest

    def update(self, eng, interval_s: float) -> tuple[int, int]:
        """One check after ``interval_s`` of simulated time; returns (frozen now, woken now)."""
        p = eng.particles
        if len(p) == 0:
            return 0, 0
        rest = self._timers(eng)
        speed = (np.sqrt(np.einsum("ij,ij->i", p.velocity_m_s, p.velocity_m_s))
                 + p.radius_m * np.sqrt(np.einsum("ij,ij->i", p.omega_rad_s, p.omega_rad_s)))
        moving = p.frozen == 0
        slow = speed < self.speed_m_s
        rest[p.pid[moving & slow]] += interval_s
        rest[p.pid[moving & ~slow]] = 0.0
        cell = self.cell_m if self.cell_m is not None else 4.0 * float(p.radius_m.max())
        touching = contact_counts(eng) > 0
        zs, _, _ = surface_height_m(p.position_m, p.radius_m, cell, use=touching | (p.frozen != 0))
        depth = zs - p.position_m[:, 2]
        freeze_pid = p.pid[moving & (rest[p.pid] >= self.rest_s) & (depth >= self.depth_m)]
        wake_pid = p.pid[(p.frozen != 0) & ((depth < self.wake_depth_m) | self._hit(eng))]
        n_wake = eng.unfreeze(np.isin(eng.particles.pid, wake_pid)) if len(wake_pid) else 0
        rest[wake_pid] = 0.0
        # unfreeze rebuilt the list and permuted the slots: masks are taken by pid
        n_freeze = eng.freeze(np.isin(eng.particles.pid, freeze_pid)) if len(freeze_pid) else 0
        self.frozen_total += n_freeze
        self.woken_total += n_wake
        return n_freeze, n_wake

    def _hit(self, eng) -> np.ndarray:
        """Frozen slots touched by a moving particle faster than wake_speed_m_s."""
        p, nl = eng.particles, eng.nlist
        n = len(p)
        own = np.repeat(np.arange(n), np.diff(nl.start))
        t = nl.touch.astype(bool)
        a, b = own[t], nl.partner[t].astype(np.int64)
        sl = eng.seam
        if len(sl.i):   # seam pairs (periodic sector); |v| is the same in either frame
            ts = sl.touch.astype(bool)
            a = np.concatenate([a, sl.i[ts].astype(np.int64)])
            b = np.concatenate([b, sl.j[ts].astype(np.int64)])
        fa, fb = p.frozen[a] != 0, p.frozen[b] != 0
        sp = np.sqrt(np.einsum("ij,ij->i", p.velocity_m_s, p.velocity_m_s))
        hit = np.zeros(n, bool)
        sel = fa & ~fb & (sp[b] > self.wake_speed_m_s)
        hit[a[sel]] = True
        sel = fb & ~fa & (sp[a] > self.wake_speed_m_s)
        hit[b[sel]] = True
        return hit

    def run(self, eng, steps: int, check_every: int = 200) -> None:
        """Advance ``steps`` steps, checking every ``check_every`` steps."""
        left = int(steps)
        while left > 0:
            k = min(check_every, left)
            eng.run(k)
            left -= k
            self.update(eng, k * eng.dt_s)
