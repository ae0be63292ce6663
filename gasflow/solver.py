"""Steady axisymmetric Ergun gas flow through the burden, solved with FiPy.

Equations (vectorial Ergun, e.g. Ergun 1952; continuity; ideal gas)::

    −∇p = (f1 + f2|u|)·u,    ∇·(ρu) = 0,    ρ = p·M/(R·T)  (or a fixed ρ)

In mass-flux form m = ρu (ergun.py):  −ρ∇p = (a + b|m|)·m  with a = f1, b = f2/ρ,
so  m = −K_m·ρ∇p,  K_m = 1/(a + b|m|), and ρ∇p = s·∇w with the potential

    w = p − p_top,                      s = ρ         (fixed density)
    w = (p² − p_top²)/(2·p_top),        s = ρ(p_top)  (ideal gas, T uniform)

because ρ∇p = (M/RT)·∇(p²/2).  Then  ∇·(s·K_m·∇w) = 0  is a diffusion equation with a
face coefficient s·K_m that depends on the flux only: the density nonlinearity is
gone exactly.  (Discretely, s·(w_N − w_P) = ρ(p̄)·(p_N − p_P) with p̄ the mean of the
two cell pressures: it is the ρK∇p form with ρ at the face's mean pressure.)

Discretisation: finite volumes on a FiPy ``CylindricalGrid2D`` with a
``DiffusionTermNoCorrection`` whose face coefficient is set per face; the face
resistance combines its two half cells in series (resistance.py).  A per-face
coefficient that differs between r- and z-faces is the grid-aligned diagonal
tensor diag(D_rr, D_zz) – what FiPy does with a rank-2 tensor FaceVariable on an
orthogonal grid (tested in tests/test_gasflow_solver.py).

Boundaries: bottom faces carry the given mass flux G_i (times the cell's interior
fraction), as a source in the bottom cells; top faces hold p_top (w = 0); axis and
wall faces carry nothing.  Cells outside the wall (and islands with no path to the
top) are removed from the system by pinning w = 0 there with all their faces closed.

Iteration ("newton", default): Newton's method on the face law F(m) = m·R(m) + s∂w = 0
with the tangential flux lagged.  Linearising about the last fluxes m°,

    m = m°·(1 − R/R') − (s/R')·∂w,      R' = d(m R)/dm

and continuity make each step ONE linear diffusion solve with coefficient s/R' and an
explicit source −∇·(m°(1 − R/R')).  The fluxes are updated from that same linear
system, so mass is conserved to the linear solver's precision at every step.
"picard" uses R' = R (the classic lagged coefficient), accelerated by Anderson mixing
or, with ``anderson_memory=0``, under-relaxed (θ = 0.5: the plain θ = 1 loop
oscillates with factor −b|m|/(a + b|m|), close to −1 in the inertial regime).

Newton's tangential lag limits it to linear convergence (rate ~0.1 per step on
layered beds): 7–10 solves to 1e-8 where under-relaxed Picard needs ~20 and plain
Picard more than 200.  Anderson acceleration (Walker & Ni 2011) of the face fluxes
is applied on top (memory 4).  If Newton stalls (residual growing 3 times in a row)
the loop falls back to under-relaxed Picard.  Once the relative pressure change is below
``CHORD_BELOW`` (0.1, i.e. from the third step on), R' is kept (chord steps): any positive
R' has the same fixed point (m = m° gives m°R = −s∂w) and the same conservation, the
convergence rate is unchanged (the tangential lag dominates it), and the step matrix no
longer changes, so each later step is one back-substitution with one factor.

Linear solves: the matrix is the one FiPy builds for the equation below; by default
(``assembly="scipy"``) it is assembled directly from cached sparsity (assembly.py, tested
against FiPy's to rounding, and the solutions to 1e-10); ``assembly="fipy"`` builds it with
FiPy's terms (the reference).  ``ReusedLU`` / ``ReusedLUSolver`` (linear.py) solves it,
reusing one factorisation over several iterations.  ``linear_solver="fipy"`` uses FiPy's
``LinearLUSolver(tolerance=1e-14)`` instead (never the default tolerance: TOOLCHAIN trap 2).
"""

from __future__ import annotations

import dataclasses
import math
import threading

import numpy as np

from .medium import (FREEBOARD_DIAMETER_M, FREEBOARD_POROSITY, MIN_INTERIOR_FRACTION, _array, build_medium,
                     check_edges)
from .assembly import fv_system
from .mesh import Grid, fipy_mesh
from .properties import GasProperties
from .resistance import ResistanceModel
from .solution import GasSolution, flow_indices, fluidised_cells, probe_profile, surface_from_burden

LINEAR_TOLERANCE = 1e-14
LINEAR_ITERATIONS = 3
REUSE_TOLERANCE = 1e-13
_PICARD_RELAXATION = 0.5
#: Newton keeps its step matrix fixed (chord method) once the relative pressure change is below this
CHORD_BELOW = 0.1


def _linear_solver(kind="reuse", fipy_terms=True):
    # TRAP 2: FiPy's default tolerance (1e-5 of the RHS) lets the LU solve be skipped:
    # both solvers get an explicit tight tolerance.
    if kind == "fipy":
        from fipy.solvers.scipy import LinearLUSolver
        return LinearLUSolver(tolerance=LINEAR_TOLERANCE, iterations=LINEAR_ITERATIONS)
    if not fipy_terms:          # the fast path calls the solver itself: no FiPy needed
        from .linear import ReusedLU
        return ReusedLU(tolerance=REUSE_TOLERANCE)
    from .linear import ReusedLUSolver
    return ReusedLUSolver(tolerance=REUSE_TOLERANCE)


def _inflow(inlet_mass_flux_kg_m2_s, nr):
    g = _array("inlet_mass_flux_kg_m2_s", inlet_mass_flux_kg_m2_s)
    if g.ndim == 0:
        g = np.full(nr, float(g))
    elif g.shape != (nr,):
        raise ValueError(f"inlet_mass_flux_kg_m2_s: expected a scalar or shape ({nr},), got {g.shape}")
    if np.any(g < 0):
        i = int(np.argmax(g < 0))
        raise ValueError(f"inlet_mass_flux_kg_m2_s: must be >= 0 (inflow), got {g[i]!r} at index {i}")
    return g


def _connected_to_top(active):
    """Cells connected through open faces to an open top face."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    nr, nz = active.shape
    n = nr * nz
    ids = np.arange(n).reshape((nr, nz), order="F")
    rows, cols = [], []
    vz = active[:, 1:] & active[:, :-1]
    rows.append(ids[:, :-1][vz]); cols.append(ids[:, 1:][vz])
    vr = active[1:] & active[:-1]
    rows.append(ids[:-1][vr]); cols.append(ids[1:][vr])
    top = ids[:, -1][active[:, -1]]
    rows.append(top); cols.append(np.full(top.size, n))
    r = np.concatenate(rows); c = np.concatenate(cols)
    graph = coo_matrix((np.ones(r.size), (r, c)), shape=(n + 1, n + 1))
    _, labels = connected_components(graph, directed=False)
    lab = labels[:n].reshape((nr, nz), order="F")
    return active & (lab == labels[n])


def solve_gas(r_edges_m, z_edges_m, porosity, diameter_m, shape_factor, burden_fraction, interior_fraction,
              inlet_mass_flux_kg_m2_s, top_pressure_pa, gas: GasProperties, *, layer_fractions=None,
              layer_porosity=None, layer_diameter_m=None, layer_shape_factor=None, anisotropic=True,
              tol=1e-8, max_iter=200, probe_depth_m=0.5, surface_z_m=None, particle_density_kg_m3=None,
              method="newton", freeboard_porosity=FREEBOARD_POROSITY,
              freeboard_diameter_m=FREEBOARD_DIAMETER_M, min_interior_fraction=MIN_INTERIOR_FRACTION,
              initial: GasSolution | None = None, anderson_memory=4, linear_solver="reuse",
              keep_linear_system=False, assembly="scipy") -> GasSolution:
    """Solve the steady Ergun gas flow on the (r, z) cell grid; see the module docstring.

    Parameters (SI; cell arrays shaped (nr, nz), r first):
      r_edges_m (nr+1,) from 0 at the axis; z_edges_m (nz+1,), z up.
      porosity, diameter_m (Sauter), shape_factor: the burden in each cell (free-board cells
        may hold anything finite, e.g. ε = 1, d = φ = 0 as coupling.grid writes them).
      burden_fraction: share of the cell volume holding burden (0 in the free board).
      interior_fraction: share of the cell inside the wall (0 outside: no flow).
      inlet_mass_flux_kg_m2_s: gas mass flux into the bottom faces, scalar or (nr,).
      top_pressure_pa: pressure on the top faces.
      gas: GasProperties (ideal gas unless fixed_density_kg_m3 is set).
      layer_fractions (G, nr, nz) with layer_porosity, layer_shape_factor (G,) and layer_diameter_m (G,) or (G, nr, nz):
        optional layer stack, shares of each cell's burden volume (the rest of the burden has
        the cell's own properties).  anisotropic=True (default): vertical flow crosses the
        layers in series, radial flow runs in parallel; False: series in both directions.
      tol: relative pressure change (max |Δp| / max |p − p_top|) to stop at; max_iter: cap.
      probe_depth_m, surface_z_m (nr,): where to sample u_z under the surface (default
        surface: the burden height in each column).
      particle_density_kg_m3 (nr, nz): optional; enables the ``fluidised`` flags.
      method: "newton" (default) or "picard".
      initial: a previous GasSolution on the same grid to start from (ignored if the grid differs).
      anderson_memory: Anderson acceleration depth (0: off); linear_solver: "reuse" or "fipy";
      keep_linear_system: store (A, b, w) of the last linear solve in the solution.
      assembly: "scipy" (default) builds each step's matrix directly from cached sparsity
        (assembly.py); "fipy" builds it with FiPy's terms (the reference: same system, slower).
      freeboard_porosity, freeboard_diameter_m: the free board's Ergun stand-in;
      min_interior_fraction: cells with less interior carry no flow.
    Raises ValueError naming the argument for bad input.  Never returns NaN; when max_iter is
    reached the solution has converged=False and the last residual.
    """
    r_e, z_e = check_edges(r_edges_m, z_edges_m)
    grid = Grid(r_e, z_e)
    nr, nz = grid.shape
    if not isinstance(gas, GasProperties):
        raise ValueError(f"gas must be a GasProperties, got {type(gas).__name__}")
    p_top = float(_array("top_pressure_pa", top_pressure_pa))
    if not p_top > 0:
        raise ValueError(f"top_pressure_pa must be > 0, got {p_top!r}")
    if not (isinstance(tol, (int, float)) and math.isfinite(tol) and tol > 0):
        raise ValueError(f"tol must be a positive number, got {tol!r}")
    if isinstance(max_iter, bool) or not isinstance(max_iter, (int, np.integer)) or max_iter < 1:
        raise ValueError(f"max_iter must be a positive integer, got {max_iter!r}")
    if not (isinstance(probe_depth_m, (int, float)) and math.isfinite(probe_depth_m) and probe_depth_m >= 0):
        raise ValueError(f"probe_depth_m must be >= 0, got {probe_depth_m!r}")
    if method not in ("newton", "picard"):
        raise ValueError(f"method must be 'newton' or 'picard', got {method!r}")
    if linear_solver not in ("reuse", "fipy"):
        raise ValueError(f"linear_solver must be 'reuse' or 'fipy', got {linear_solver!r}")
    if assembly not in ("scipy", "fipy"):
        raise ValueError(f"assembly must be 'scipy' or 'fipy', got {assembly!r}")
    if isinstance(anderson_memory, bool) or not isinstance(anderson_memory, (int, np.integer)) \
            or anderson_memory < 0:
        raise ValueError(f"anderson_memory must be an integer >= 0, got {anderson_memory!r}")
    if initial is not None and not isinstance(initial, GasSolution):
        raise ValueError(f"initial must be a GasSolution or None, got {type(initial).__name__}")
    G = _inflow(inlet_mass_flux_kg_m2_s, nr)
    mu = gas.viscosity
    med = build_medium((nr, nz), porosity, diameter_m, shape_factor, burden_fraction, interior_fraction, mu,
                       layer_fractions=layer_fractions, layer_porosity=layer_porosity,
                       layer_diameter_m=layer_diameter_m, layer_shape_factor=layer_shape_factor,
                       freeboard_porosity=freeboard_porosity, freeboard_diameter_m=freeboard_diameter_m,
                       min_interior_fraction=min_interior_fraction)
    if surface_z_m is not None:
        surface_z_m = _array("surface_z_m", surface_z_m, (nr,))
    rho_p = None
    if particle_density_kg_m3 is not None:
        rho_p = _array("particle_density_kg_m3", particle_density_kg_m3, (nr, nz))
        bad = med.active & (med.burden_share > 0) & (rho_p <= 0)
        if np.any(bad):
            raise ValueError("particle_density_kg_m3: must be > 0 in burden cells")

    # Cells that carry flow: inside the wall and connected to the top.
    connected = _connected_to_top(med.active)
    inflow_cells = G > 0
    stranded = med.active[:, 0] & ~connected[:, 0] & inflow_cells
    if np.any(stranded):
        i = int(np.argmax(stranded))
        raise ValueError(f"inlet_mass_flux_kg_m2_s: gas enters bottom cell {i} which has no open path to the top")
    if not np.any(connected[:, -1]):
        raise ValueError("interior_fraction: no top cell is inside the wall, the gas has no outlet")
    if np.any(med.active & ~connected):
        med.active = connected
        med.chi = np.where(connected, med.chi, 0.0)
        med.frac = np.where(connected[None], med.frac, 0.0)
    active = med.active

    ideal = gas.ideal
    s = gas.density_kg_m3(p_top).item() if ideal else float(gas.fixed_density_kg_m3)

    def pressure(w):
        if ideal:
            return np.sqrt(np.maximum(p_top * p_top + 2.0 * p_top * w, (1e-6 * p_top) ** 2))
        return p_top + w

    g_in = np.where(active[:, 0], G * med.chi[:, 0], 0.0)     # per full bottom-face area
    mass_in = 2.0 * math.pi * float(np.sum(g_in * grid.area_z))
    # Work in fluxes normalised by the largest inflow, m̂ = m/g_ref (and ŵ = w/g_ref): the law
    # m̂·(a + b·g_ref·|m̂|) = −s∂ŵ keeps its form, and tiny or huge fluxes cannot under/overflow.
    g_ref = float(g_in.max()) if mass_in > 0 else 1.0
    scaled = dataclasses.replace(med, b=med.b * g_ref)
    model = ResistanceModel(scaled, grid.dr, grid.dz, anisotropic, flux_floor=1e-10)

    # Initial fluxes: the previous solution, or plug flow up each column.
    mz = np.zeros((nr, nz + 1))
    mr = np.zeros((nr + 1, nz))
    warm = initial is not None and initial.mass_flux_z_kg_m2_s.shape == mz.shape \
        and initial.mass_flux_r_kg_m2_s.shape == mr.shape
    if warm:
        scale = (mass_in / initial.mass_in_kg_s if initial.mass_in_kg_s > 0 else 1.0) / g_ref
        mz[:] = initial.mass_flux_z_kg_m2_s * scale
        mr[:] = initial.mass_flux_r_kg_m2_s * scale
    else:
        open_z = np.zeros((nr, nz + 1), dtype=bool)
        open_z[:, 1:-1] = active[:, 1:] & active[:, :-1]
        open_z[:, -1] = active[:, -1]
        mz[:] = np.where(open_z, G[:, None] * np.maximum(med.chi[:, list(range(nz)) + [nz - 1]], 0), 0.0) / g_ref
    mz[:, 0] = g_in / g_ref

    if mass_in == 0.0:
        w = np.zeros((nr, nz))
        return _finish(grid, med, gas, p_top, s, w, pressure(w), np.zeros_like(mz), np.zeros_like(mr), model,
                       g_in, 1.0, 0.0, 0, 0.0, True, method, [], probe_depth_m, surface_z_m, rho_p, None)

    pinned = ~active
    if assembly == "scipy":
        system = _ScipySystem(fv_system(grid))
    else:
        system = _acquire_system(fipy_mesh(grid), bool(np.any(pinned)), keep_linear_system)
    try:
        return _iterate(system, grid, med, gas, p_top, s, ideal, pressure, model, g_ref, g_in, mass_in, mz, mr,
                        pinned, method, tol, max_iter, anderson_memory, linear_solver, keep_linear_system,
                        probe_depth_m, surface_z_m, rho_p, warm)
    finally:
        system.release()


class _ScipySystem:
    """One Newton step's linear system assembled directly (assembly.py), solved by the given solver."""

    def __init__(self, fv):
        self.fv = fv
        self.pin = None
        self.last = None

    def set_pin(self, values):
        self.pin = values

    def solve(self, dz_face, dr_face, src, solver, x0):
        mat, b = self.fv.assemble(dz_face, dr_face, src, self.pin)
        x = solver._solve_(mat, np.array(x0.ravel(order="F"), dtype=float), b)
        self.last = (mat, b)
        return np.asarray(x, dtype=float).reshape(self.fv.shape, order="F").copy()

    def linear_system(self, w_hat):
        mat, b = self.last
        return mat.tocsr(), np.array(b, dtype=float), w_hat.ravel(order="F").copy()

    def release(self):
        pass


class _FipySystem:
    """The FiPy variables and equation for one mesh, reused across calls (saves the first-build cost)."""

    def __init__(self, mesh, with_pin, keep):
        from fipy import CellVariable, DiffusionTermNoCorrection, FaceVariable, ImplicitSourceTerm
        self.wvar = CellVariable(mesh=mesh, value=0.0)
        self.wvar.constrain(0.0, where=mesh.facesTop)        # the top pressure, as a face value
        self.dvar = FaceVariable(mesh=mesh, value=0.0)
        self.svar = CellVariable(mesh=mesh, value=0.0)
        self.eq = DiffusionTermNoCorrection(coeff=self.dvar) + self.svar
        self.pin = None
        if with_pin:
            self.pin = CellVariable(mesh=mesh, value=0.0)
            self.eq = self.eq - ImplicitSourceTerm(coeff=self.pin)
        if keep:
            self.eq.cacheMatrix()
            self.eq.cacheRHSvector()
        self.lock = threading.Lock()
        self.cached = True

    def set_pin(self, values):
        self.pin.setValue(values.ravel(order="F"))

    def solve(self, dz_face, dr_face, src, solver, x0):
        # x0 is the previous step's potential, which wvar still holds (FiPy starts the solver there)
        nr, nz = src.shape
        self.dvar.setValue(np.concatenate([dz_face.ravel(order="F"), dr_face.ravel(order="F")]))
        self.svar.setValue(src.ravel(order="F"))
        self.eq.solve(var=self.wvar, solver=solver)
        return np.asarray(self.wvar.value).reshape((nr, nz), order="F").copy()

    def linear_system(self, w_hat):
        eq = self.eq
        return eq.matrix.matrix.tocsr(), np.array(eq.RHSvector, dtype=float), w_hat.ravel(order="F").copy()

    def release(self):
        if self.cached:
            self.lock.release()


_SYSTEMS: dict = {}
_SYSTEMS_LOCK = threading.Lock()


def _acquire_system(mesh, with_pin, keep):
    key = (id(mesh), with_pin, keep)
    with _SYSTEMS_LOCK:
        entry = _SYSTEMS.get(key)
        if entry is not None and entry[0] is mesh and entry[1].lock.acquire(blocking=False):
            system = entry[1]
            system.wvar.setValue(0.0)
            return system
        system = _FipySystem(mesh, with_pin, keep)
        if entry is None or entry[0] is not mesh:
            if len(_SYSTEMS) > 16:
                _SYSTEMS.pop(next(iter(_SYSTEMS)))
            system.lock.acquire()
            _SYSTEMS[key] = (mesh, system)
        else:
            system.cached = False                              # busy in another thread: a private one
        return system


def _iterate(system, grid, med, gas, p_top, s, ideal, pressure, model, g_ref, g_in, mass_in, mz, mr, pinned,
             method, tol, max_iter, anderson_memory, linear_solver, keep_linear_system, probe_depth_m,
             surface_z_m, rho_p, warm=False):
    nr, nz = grid.shape
    active = med.active
    solver = _linear_solver(linear_solver, fipy_terms=isinstance(system, _FipySystem))

    inflow_src = np.zeros((nr, nz))
    g_hat = g_in / g_ref
    inflow_src[:, 0] = g_hat * grid.area_z
    w = np.zeros((nr, nz))
    w_hat_prev = np.zeros((nr, nz))
    p_old = None
    history = []
    converged = False
    mode = method
    growth = 0
    it = 0
    residual = float("inf")
    anderson = Anderson(anderson_memory) if anderson_memory else None
    last = None
    frozen = None          # the tangents kept by the chord steps
    chord_ok = True
    for it in range(1, max_iter + 1):
        res = model.evaluate(mr, mz, iters=3, burden=False)
        with np.errstate(divide="ignore", invalid="ignore"):
            if mode == "newton":
                # Chord steps: once the pressure change is below CHORD_BELOW, the tangent
                # resistances (the step's matrix) are kept; the solver factorises that matrix
                # once and every later step is a back-substitution with the same factor.
                if frozen is None and chord_ok and history and history[-1] < CHORD_BELOW:
                    frozen = (res.rz_t, res.rr_t)
                    if hasattr(solver, "reset"):
                        solver.reset()
                elif it == 2 and not warm and hasattr(solver, "reset"):
                    solver.reset()     # the plug-flow step's factor is too far off to precondition this one
                rz_t, rr_t = frozen if frozen is not None else (res.rz_t, res.rr_t)
                ez = np.where(np.isfinite(res.rz), mz * (1.0 - res.rz / rz_t), 0.0)
                er = np.where(np.isfinite(res.rr), mr * (1.0 - res.rr / rr_t), 0.0)
            else:
                rz_t, rr_t = res.rz, res.rr
                ez = np.zeros_like(mz)
                er = np.zeros_like(mr)
            ez[:, 0] = 0.0
            dz_face = s / rz_t
            dr_face = s / rr_t
        dz_face[:, 0] = 0.0
        if it == 1 and np.any(pinned):
            coupl = np.concatenate([(dz_face[:, 1:] * grid.area_z[:, None] / grid.dist_z[1:]).ravel(),
                                    (dr_face[1:-1] * grid.area_r[1:-1] / grid.dist_r[1:-1, None]).ravel()])
            coupl = coupl[coupl > 0]
            c0 = float(np.median(coupl)) if coupl.size else 1.0
            system.set_pin(np.where(pinned, c0 / grid.volume, 0.0))
        src = (inflow_src - grid.divergence(ez, er)) / grid.volume
        w_hat = system.solve(dz_face, dr_face, src, solver, w_hat_prev)
        w_hat_prev = w_hat if np.all(np.isfinite(w_hat)) else np.zeros_like(w_hat)
        gz, gr = grid.gradients(w_hat)
        mz_new = ez - dz_face * gz
        mz_new[:, 0] = g_hat
        mr_new = er - dr_face * gr
        w = g_ref * w_hat
        p_new = pressure(w)
        if p_old is None:
            base = p_new - p_top if ideal else w
            change = np.max(np.abs(np.where(active, base, 0.0)))
        else:
            change = np.max(np.abs(np.where(active, p_new - p_old, 0.0)))
        scale = max(float(np.max(np.abs(np.where(active, p_new - p_top, 0.0)))), 1e-300)
        residual = float(change / scale) if np.isfinite(change) else float("inf")
        if not np.isfinite(residual) or not np.all(np.isfinite(mz_new)) or not np.all(np.isfinite(mr_new)):
            residual = float("inf")
            if mode == "newton":
                mode = "picard"
                history.append(residual)
                continue
            break
        history.append(residual)
        if mode == "newton" and len(history) >= 2 and residual > history[-2]:
            growth += 1
            if frozen is not None:         # a chord step that did not contract: back to full Newton
                frozen, chord_ok = None, False
            if growth >= 3:
                mode = "picard"
        else:
            growth = 0
        if mode == "picard" and (anderson is None or method == "newton"):
            # Under-relaxed Picard: the plain one (θ = 1) oscillates with factor −b|m|/(a + b|m|).
            mz = _PICARD_RELAXATION * mz_new + (1 - _PICARD_RELAXATION) * mz
            mr = _PICARD_RELAXATION * mr_new + (1 - _PICARD_RELAXATION) * mr
            if anderson is not None:
                anderson.reset()
        elif anderson is not None:
            x = anderson.step(_pack(mz, mr), _pack(mz_new, mr_new))
            mz, mr = _unpack(x, mz_new, mr_new)
        else:
            mz, mr = mz_new, mr_new
        last = (w_hat, p_new, mz_new, mr_new)
        p_old = p_new
        if residual <= tol:
            converged = True
            break
    if last is None:
        # Not one finite step (not seen in the tests): report p_top and the plug-flow guess,
        # flagged as not converged with an infinite residual.
        w_hat = np.zeros((nr, nz))
        last = (w_hat, pressure(w_hat), mz, mr)
    w_hat, p, mz_out, mr_out = last
    lin_sys = None
    if keep_linear_system:       # the system FiPy built, in the normalised potential ŵ = w/g_ref
        lin_sys = system.linear_system(w_hat)
    if method == "newton" and mode == "picard":
        mode = "newton->picard"
    return _finish(grid, med, gas, p_top, s, g_ref * w_hat, p, g_ref * mz_out, g_ref * mr_out, model, g_in,
                   g_ref, mass_in, it, residual,
                   converged, mode, history, probe_depth_m, surface_z_m, rho_p, lin_sys)


def _pack(mz, mr):
    return np.concatenate([mz[:, 1:].ravel(), mr[1:-1].ravel()])


def _unpack(x, mz_like, mr_like):
    mz = mz_like.copy()
    mr = mr_like.copy()
    n = mz[:, 1:].size
    mz[:, 1:] = x[:n].reshape(mz[:, 1:].shape)
    mr[1:-1] = x[n:].reshape(mr[1:-1].shape)
    return mz, mr


class Anderson:
    """Anderson acceleration (type II, Walker & Ni, SIAM J. Numer. Anal. 49 (2011) 1715) of x ← Φ(x).

    x_{k+1} = Φ(x_k) − ΔG·γ,  γ = argmin ‖f_k − ΔF·γ‖,  f = Φ(x) − x.  Every Φ(x_j) is a
    conservative flux field and the weights sum to one, so the mix stays conservative.
    """

    def __init__(self, memory):
        self.memory = int(memory)
        self.reset()

    def reset(self):
        self.fs, self.gs, self.dfs, self.dgs = [], [], [], []

    def step(self, x, g):
        f_new = g - x
        if self.fs:                     # the differences are kept, not recomputed every step
            self.dfs.append(f_new - self.fs[-1])
            self.dgs.append(g - self.gs[-1])
        self.fs.append(f_new)
        self.gs.append(g)
        if len(self.fs) > self.memory + 1:
            self.fs.pop(0)
            self.gs.pop(0)
            self.dfs.pop(0)
            self.dgs.pop(0)
        if len(self.fs) < 2:
            return g
        f = self.fs
        df = np.stack(self.dfs, axis=1)
        dg = np.stack(self.dgs, axis=1)
        gamma, *_ = np.linalg.lstsq(df, f[-1], rcond=1e-12)
        if not np.all(np.isfinite(gamma)) or np.max(np.abs(gamma)) > 1e3:
            self.reset()
            return g
        return g - dg @ gamma


def _finish(grid, med, gas, p_top, s, w, p, mz, mr, model, g_in, g_ref, mass_in, iterations, residual, converged,
            method, history, probe_depth_m, surface_z_m, rho_p, system):
    nr, nz = grid.shape
    active = med.active
    res = model.evaluate(mr / g_ref, mz / g_ref, iters=3)   # resistances R are not scaled
    # Inlet (bottom-face) pressure from the bottom half cell: w_b = w_P + h·R·m/s.
    wb = w[:, 0] + 0.5 * grid.dz[0] * np.where(active[:, 0], res.r_bottom_cell[:, 0], 0.0) * g_in / s
    wb = np.where(active[:, 0], wb, 0.0)
    ideal = gas.ideal

    def pressure(wv):
        if ideal:
            return np.sqrt(np.maximum(p_top * p_top + 2.0 * p_top * wv, (1e-6 * p_top) ** 2))
        return p_top + wv

    p_in = pressure(wb)
    open_in = active[:, 0] & (g_in >= 0)
    weights = grid.area_z * med.chi[:, 0] * open_in
    drop = float(np.sum(weights * (p_in - p_top)) / weights.sum()) if weights.sum() > 0 else 0.0
    p = np.where(active, p, np.nan)
    p = _fill_closed(p, p_top)
    rho = gas.density_kg_m3(p)
    chi = med.chi
    inv = np.where(active, 1.0 / np.where(active, chi, 1.0), 0.0)
    mr_c = 0.5 * (mr[:-1] + mr[1:])
    mz_c = 0.5 * (mz[:, :-1] + mz[:, 1:])
    u_r = mr_c * inv / rho
    u_z = mz_c * inv / rho
    rho_fz = np.empty((nr, nz + 1))
    rho_fz[:, 1:-1] = 0.5 * (rho[:, 1:] + rho[:, :-1])
    rho_fz[:, 0] = gas.density_kg_m3(p_in)
    rho_fz[:, -1] = gas.density_kg_m3(np.full(nr, p_top))
    rho_fr = np.empty((nr + 1, nz))
    rho_fr[1:-1] = 0.5 * (rho[1:] + rho[:-1])
    rho_fr[0] = rho[0]
    rho_fr[-1] = rho[-1]
    mass_out = 2.0 * math.pi * float(np.sum(mz[:, -1] * grid.area_z))
    err = abs(mass_in - mass_out) / mass_in if mass_in > 0 else abs(mass_out)
    # Surface profile and indices.
    if surface_z_m is None:
        surface_z_m = surface_from_burden(grid.z_edges_m, med.burden_share, active)
    zp, up, cp = probe_profile(grid.zc, u_z, chi, surface_z_m, probe_depth_m)
    ci, wi = flow_indices(grid.r_edges_m, up, cp)
    # Fluidisation: −dp/dz of the burden part, −∂p/∂z = R_b·(m_z/χ)/ρ.
    grad_b = np.where(active & (med.burden_share > 0), res.r_burden_z * mz_c * inv / rho, 0.0)
    fl = None
    if rho_p is not None:
        fl = fluidised_cells(grad_b, med.porosity, rho_p, rho, np.where(active, med.burden_share, 0.0))
    out = GasSolution(
        r_centres_m=grid.rc.copy(), z_centres_m=grid.zc.copy(), pressure_pa=p, density_kg_m3=rho,
        u_r_m_s=u_r, u_z_m_s=u_z, mass_flux_r_kg_m2_s=mr, mass_flux_z_kg_m2_s=mz,
        face_velocity_r_m_s=mr / rho_fr, face_velocity_z_m_s=mz / rho_fz, inlet_pressure_pa=p_in,
        top_pressure_pa=p_top, pressure_drop_pa=drop, mass_in_kg_s=mass_in, mass_out_kg_s=mass_out,
        mass_balance_rel_error=float(err), iterations=int(iterations), residual=float(residual),
        converged=bool(converged), method=method, residual_history=list(history), flow_mask=active.copy(),
        surface_z_m=np.asarray(surface_z_m, dtype=float), probe_depth_m=float(probe_depth_m), probe_z_m=zp,
        probe_u_z_m_s=up, centre_flow_index=ci, wall_flow_index=wi, fluidised=fl,
        burden_gradient_pa_m=grad_b, linear_system=system)
    return out


def _fill_closed(p, p_top):
    """Give cells that carry no flow the pressure of the nearest open cell in their row (else p_top)."""
    out = p.copy()
    nr, nz = p.shape
    for j in range(nz):
        col = out[:, j]
        ok = np.isfinite(col)
        if not ok.any():
            col[:] = p_top
            continue
        if ok.all():
            continue
        idx = np.arange(nr)
        good = idx[ok]
        nearest = good[np.abs(idx[:, None] - good[None, :]).argmin(axis=1)]
        col[~ok] = col[nearest[~ok]]
    return out
