"""The jitted step loop: many steps per call, returning to Python only to rebuild or stop.

``run_*`` performs up to ``nsteps`` steps.  It returns (steps completed, status, slot):

* ``OK``: all steps done;
* ``REBUILD``: a particle moved beyond skin/2 during the drift of the next step; the
  drift is done, the forces are not: the caller rebuilds the list and calls again with
  ``resume=True`` (which starts that step at the force evaluation);
* ``OVERLAP``: after the last completed step some contact overlapped more than
  ``guard`` × the smaller radius; ``slot`` is the particle (the caller names it).

``drag`` is the gas-drag table of the parcels in free flight (gas_drag.py; no rows: none): its
second half kick comes after all contacts, the seam's too, have been summed.
``sm`` is the seam list of a periodic sector (sector.py; empty arrays without one) and
(cs, sn) = (cos Θ, sin Θ): its contacts are added after the ordinary forces and kick.
"""

from __future__ import annotations

from ._jit import jit
from .forces import forces_parallel, forces_serial
from .integrate import drag_kick_parallel, drag_kick_serial, kick_drift_parallel, kick_drift_serial
from .sector import seam_forces

OK, REBUILD, OVERLAP = 0, 1, 2


@jit
def _worst(worst):
    k = 0
    m = -1.0
    for i in range(worst.shape[0]):
        if worst[i] > m:
            m = worst[i]
            k = i
    return m, k


@jit
def run_serial(nsteps, resume, pt, nb, wl, md, dt, gx, gy, gz, viscous_kg_s, drag, half_skin2, guard, worst, sm,
               cs, sn, peak):
    for s in range(nsteps):
        if not (resume and s == 0):
            if kick_drift_serial(pt, dt, gx, gy, gz, viscous_kg_s, drag, half_skin2) > 0:
                return s, REBUILD, 0
        forces_serial(pt, nb, wl, md, dt, gx, gy, gz, viscous_kg_s, worst)
        if sm[0].shape[0] > 0:
            seam_forces(pt, sm, md, dt, cs, sn, worst)
        if drag.shape[0] > 0:
            drag_kick_serial(pt, dt, drag, gx, gy, gz)
        m, k = _worst(worst)
        if m > peak[0]:
            peak[0] = m
        if m > guard:
            return s + 1, OVERLAP, k
    return nsteps, OK, 0


@jit
def run_parallel(nsteps, resume, pt, nb, wl, md, dt, gx, gy, gz, viscous_kg_s, drag, half_skin2, guard, worst,
                 sm, cs, sn, peak):
    for s in range(nsteps):
        if not (resume and s == 0):
            if kick_drift_parallel(pt, dt, gx, gy, gz, viscous_kg_s, drag, half_skin2) > 0:
                return s, REBUILD, 0
        forces_parallel(pt, nb, wl, md, dt, gx, gy, gz, viscous_kg_s, worst)
        if sm[0].shape[0] > 0:
            seam_forces(pt, sm, md, dt, cs, sn, worst)
        if drag.shape[0] > 0:
            drag_kick_parallel(pt, dt, drag, gx, gy, gz)
        m, k = _worst(worst)
        if m > peak[0]:
            peak[0] = m
        if m > guard:
            return s + 1, OVERLAP, k
    return nsteps, OK, 0
