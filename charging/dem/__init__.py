"""Discrete-element engine for the charging stage (numba; see docs/dem.md).

Small modules, read in this order: registry (materials and pair models), contact_normal,
contact_tangential, contact_rolling (the stateless model functions), particles
(structure of arrays), neighbours (cell list, half list, history carry-over), walls,
forces (the composed law, walls, sums without atomics), pairs (pair contacts in
vectorised chunks), integrate (velocity Verlet), stepper (the jitted step loop), timestep
(Δt from the Rayleigh time or the contact duration), engine, scenes (the LAMMPS peer bed).
"""

from .engine import Engine, OverlapError
from .particles import Particles, draw_rolling_coefficients
from .registry import ContactRegistry, Material, PairModel
from .timestep import UnsafeTimestepError
from .walls import Cone, Cylinder, Plane, Plate

__all__ = ["Engine", "OverlapError", "Particles", "draw_rolling_coefficients", "ContactRegistry",
           "Material", "PairModel", "UnsafeTimestepError", "Cone", "Cylinder", "Plane", "Plate"]
