"""Analytic walls: plane, vertical cylinder, cone (a revolved segment), finite plate.

A wall contact uses the same contact models as a particle pair, with the wall's material
(registry pair (particle material, wall material)), the wall taken as locally flat and
rigidly heavy: R* = R_i, m* = m_i.  (LAMMPS ``fix wall/gran`` does the same for planes;
for the concave throat cylinder, R = 0.15 m against R_i = 5 mm, the curvature would change
the Hertz stiffness by 1.7 %; it is neglected.)

Geometry kernels return the overlap δ = R_i − (distance of the centre to the surface), the
unit normal n from the particle centre towards the wall, and the velocity of the wall's
material point at the contact (translation plus rotation Ω about the wall's vertical axis;
for a plate, a general rigid-body motion), and the wall's angular velocity vector (it enters
the rolling resistance through the relative angular velocity ω_i − Ω_wall).

* ``Plane``: one-sided, particles on the side its normal points to.
* ``Cylinder``: vertical, one-sided (particles ``inside`` or outside), optional z range.
* ``Cone``: the surface swept by the segment (r0, z0)–(r1, z1) of the meridian half-plane
  rotated about the vertical axis; two-sided, with its rim circles as edges.  The distance
  is exact (the nearest point of a circle about the axis lies in the particle's meridian
  plane).  With r0 = r1 it is a finite cylinder, with z0 = z1 an annulus.
* ``Plate``: a finite rectangle (centre c, in-plane unit axes u, w, half-lengths a, b),
  two-sided by default (a sheet: both faces and its rounded edges and corners act), or
  one-sided (only particles whose centre lies on the side of n = u × w).  Exact distance:
  with p = x − c, the nearest point of the rectangle is q = c + clamp(p·u, −a, a)·u +
  clamp(p·w, −b, b)·w (the rectangle is convex and u ⟂ w, so clamping each in-plane
  coordinate is the Euclidean projection), d = |x − q|, n = (q − x)/d.  Its material
  moves as a rigid body, v(q) = v0 + ω × (q − o), with a full angular-velocity vector ω
  about the point o (the chute rotates about the furnace axis and tilts about its pivot:
  charging/dem/chute.py).  Plates are the building blocks of the chute and its liner ribs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import exact
from ._jit import jit_inline as jit

WALL_PLANE, WALL_CYLINDER, WALL_CONE, WALL_PLATE = 0, 1, 2, 3
NGEOM = 24
G_VEL = 9      # slots 9..11: translation velocity of the wall [m/s]
G_OMEGA = 12   # rotation rate about the wall's vertical axis [rad/s] (cylinder, cone);
#                plate: slots 12..14 the angular-velocity vector ω [rad/s]
G_ORIGIN = 15  # plate: slots 15..17 the point o that ω turns about [m]
G_HALF = 18    # plate: slots 18, 19 the half-lengths along u and w [m]
G_SIDED = 20   # plate: 0 two-sided, 1 one-sided (particles on the side of n = u × w)


@dataclass(frozen=True)
class Plane:
    point_m: tuple[float, float, float]
    normal: tuple[float, float, float]          # towards the particles
    material: str = "wall"
    velocity_m_s: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def pack(self) -> tuple[int, np.ndarray]:
        g = np.zeros(NGEOM)
        nrm = np.asarray(self.normal, float)
        ln = exact.norm(nrm)
        if not ln > 0.0:
            raise ValueError(f"Plane normal {self.normal} has zero length")
        g[0:3] = self.point_m
        g[3:6] = nrm / ln
        g[G_VEL:G_VEL + 3] = self.velocity_m_s
        return WALL_PLANE, g


@dataclass(frozen=True)
class Cylinder:
    radius_m: float
    material: str = "wall"
    axis_xy_m: tuple[float, float] = (0.0, 0.0)
    z_min_m: float = -math.inf
    z_max_m: float = math.inf
    inside: bool = True
    omega_rad_s: float = 0.0
    velocity_m_s: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def pack(self) -> tuple[int, np.ndarray]:
        if not self.radius_m > 0.0:
            raise ValueError(f"Cylinder radius_m = {self.radius_m} must be > 0")
        g = np.zeros(NGEOM)
        g[0:2] = self.axis_xy_m
        g[2] = self.radius_m
        g[3], g[4] = self.z_min_m, self.z_max_m
        g[5] = 1.0 if self.inside else -1.0
        g[G_VEL:G_VEL + 3] = self.velocity_m_s
        g[G_OMEGA] = self.omega_rad_s
        return WALL_CYLINDER, g


@dataclass(frozen=True)
class Cone:
    """Revolved segment from ring (r0, z0) to ring (r1, z1) about the vertical axis."""

    r0_m: float
    z0_m: float
    r1_m: float
    z1_m: float
    material: str = "wall"
    axis_xy_m: tuple[float, float] = (0.0, 0.0)
    omega_rad_s: float = 0.0
    velocity_m_s: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @classmethod
    def surface(cls, z_centre_m: float, slope_deg: float, r_outer_m: float, **kw) -> "Cone":
        """A conical burden surface z(r) = z_centre + r·tan(slope), 0 ≤ r ≤ r_outer."""
        return cls(0.0, z_centre_m, r_outer_m, z_centre_m + r_outer_m * math.tan(math.radians(slope_deg)), **kw)

    def pack(self) -> tuple[int, np.ndarray]:
        if self.r0_m < 0.0 or self.r1_m < 0.0:
            raise ValueError("Cone radii must be >= 0")
        if self.r0_m == self.r1_m and self.z0_m == self.z1_m:
            raise ValueError("Cone segment has zero length")
        g = np.zeros(NGEOM)
        g[0:2] = self.axis_xy_m
        g[2:6] = self.r0_m, self.z0_m, self.r1_m, self.z1_m
        g[G_VEL:G_VEL + 3] = self.velocity_m_s
        g[G_OMEGA] = self.omega_rad_s
        return WALL_CONE, g


@dataclass(frozen=True)
class Plate:
    """A finite rectangle: centre, in-plane axes u and w (made orthonormal), half-lengths.

    Its material point q moves with v(q) = velocity_m_s + omega_rad_s × (q − origin_m).
    ``two_sided=False``: contact only for particle centres on the side of n = u × w.
    """

    centre_m: tuple[float, float, float]
    axis_u: tuple[float, float, float]
    axis_w: tuple[float, float, float]
    half_u_m: float
    half_w_m: float
    material: str = "wall"
    two_sided: bool = True
    velocity_m_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    omega_rad_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    origin_m: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def pack(self) -> tuple[int, np.ndarray]:
        u = np.asarray(self.axis_u, float)
        w = np.asarray(self.axis_w, float)
        lu = exact.norm(u)
        if not lu > 0.0:
            raise ValueError(f"Plate axis_u {self.axis_u} has zero length")
        u = u / lu
        w = w - exact.dot(w, u) * u   # Gram–Schmidt: w ⟂ u
        lw = exact.norm(w)
        if not lw > 1e-12 * max(1.0, exact.norm(self.axis_w)):
            raise ValueError(f"Plate axes {self.axis_u}, {self.axis_w} are parallel or zero")
        if not (self.half_u_m > 0.0 and self.half_w_m > 0.0):
            raise ValueError(f"Plate half-lengths {self.half_u_m}, {self.half_w_m} must be > 0")
        g = np.zeros(NGEOM)
        g[0:3] = self.centre_m
        g[3:6] = u
        g[6:9] = w / lw
        g[G_VEL:G_VEL + 3] = self.velocity_m_s
        g[G_OMEGA:G_OMEGA + 3] = self.omega_rad_s
        g[G_ORIGIN:G_ORIGIN + 3] = self.origin_m
        g[G_HALF], g[G_HALF + 1] = self.half_u_m, self.half_w_m
        g[G_SIDED] = 0.0 if self.two_sided else 1.0
        if not np.all(np.isfinite(g)):
            raise ValueError("Plate: all geometry and motion values must be finite")
        return WALL_PLATE, g


def plate_geometry(centre_m, axis_u, axis_w, half_u_m, half_w_m, velocity_m_s, omega_rad_s, origin_m,
                   two_sided=True, out=None) -> np.ndarray:
    """The packed row of a Plate without building the dataclass (the chute's hot path).

    The axes must already be orthonormal (not checked: the chute builds them so)."""
    g = np.zeros(NGEOM) if out is None else out
    g[0:3] = centre_m
    g[3:6] = axis_u
    g[6:9] = axis_w
    g[G_VEL:G_VEL + 3] = velocity_m_s
    g[G_OMEGA:G_OMEGA + 3] = omega_rad_s
    g[G_ORIGIN:G_ORIGIN + 3] = origin_m
    g[G_HALF], g[G_HALF + 1] = half_u_m, half_w_m
    g[G_SIDED] = 0.0 if two_sided else 1.0
    return g


def pack_walls(walls, material_index) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(kind int32[W], material int32[W], geometry float64[W, NGEOM]) for the kernels."""
    w = len(walls)
    kind = np.zeros(w, np.int32)
    mat = np.zeros(w, np.int32)
    geom = np.zeros((max(w, 1), NGEOM))[:w]
    for k, wall in enumerate(walls):
        kind[k], geom[k] = wall.pack()
        mat[k] = material_index(wall.material)
    return kind, mat, np.ascontiguousarray(geom)


def geometry_tuple(g) -> tuple:
    """A packed geometry row as the tuple ``wall_geometry`` takes (Python callers, tests)."""
    return tuple(float(x) for x in g[:NGEOM])


@jit
def wall_geometry(kind, g, x, y, z, radius):
    """(δ, n_x, n_y, n_z, v_x, v_y, v_z, Ω_x, Ω_y, Ω_z) of the particle at (x, y, z) against a wall.

    g is the wall's packed geometry row as a tuple of NGEOM floats (see the classes'
    ``pack``): slots 0..8 the shape, G_VEL.. the translation velocity, G_OMEGA the rotation
    rate about the vertical axis (Ω = (0, 0, g[G_OMEGA]); plate: the vector ω in slots
    12..14).  δ ≤ 0 means no contact (the rest is then meaningless).  Scalars and tuples
    only (inlined into the contact loop).
    """
    vx, vy, vz = g[9], g[10], g[11]
    if kind == WALL_PLANE:
        d = (x - g[0]) * g[3] + (y - g[1]) * g[4] + (z - g[2]) * g[5]
        return radius - d, -g[3], -g[4], -g[5], vx, vy, vz, 0.0, 0.0, 0.0
    if kind == WALL_PLATE:
        px, py, pz = x - g[0], y - g[1], z - g[2]
        ux, uy, uz = g[3], g[4], g[5]
        wx, wy, wz = g[6], g[7], g[8]
        a = px * ux + py * uy + pz * uz
        b = px * wx + py * wy + pz * wz
        a = min(max(a, -g[18]), g[18])
        b = min(max(b, -g[19]), g[19])
        dx = px - a * ux - b * wx      # x − q, q the nearest point of the rectangle
        dy = py - a * uy - b * wy
        dz = pz - a * uz - b * wz
        d2 = dx * dx + dy * dy + dz * dz
        if d2 >= radius * radius:
            return radius - math.sqrt(d2), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
        mx = uy * wz - uz * wy         # plate normal u × w
        my = uz * wx - ux * wz
        mz = ux * wy - uy * wx
        s = px * mx + py * my + pz * mz
        if g[20] > 0.0 and s < 0.0:    # one-sided: centre behind the plate
            return -1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
        d = math.sqrt(d2)
        if d > 0.0:
            nx, ny, nz = -dx / d, -dy / d, -dz / d
        elif s < 0.0:
            nx, ny, nz = mx, my, mz
        else:
            nx, ny, nz = -mx, -my, -mz
        # material velocity at q = x − (x − q): v0 + ω × (q − o)
        rx = x - dx - g[15]
        ry = y - dy - g[16]
        rz = z - dz - g[17]
        ox, oy, oz = g[12], g[13], g[14]
        return (radius - d, nx, ny, nz, vx + oy * rz - oz * ry, vy + oz * rx - ox * rz,
                vz + ox * ry - oy * rx, ox, oy, oz)
    om = g[12]
    g0, g1, g2, g3, g4, g5 = g[0], g[1], g[2], g[3], g[4], g[5]
    rx = x - g0
    ry = y - g1
    r = math.sqrt(rx * rx + ry * ry)
    if r > 0.0:
        ex, ey = rx / r, ry / r
    else:
        ex, ey = 1.0, 0.0
    if kind == WALL_CYLINDER:
        if z < g3 or z > g4:
            return -1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
        if g5 > 0.0:
            d = g2 - r
            nx, ny, nz = ex, ey, 0.0
        else:
            d = r - g2
            nx, ny, nz = -ex, -ey, 0.0
    else:
        dr = g4 - g2
        dz = g5 - g3
        t = ((r - g2) * dr + (z - g3) * dz) / (dr * dr + dz * dz)
        t = min(max(t, 0.0), 1.0)
        pr = r - (g2 + t * dr)
        pz = z - (g3 + t * dz)
        d = math.sqrt(pr * pr + pz * pz)
        if d > 0.0:
            nx, ny, nz = -pr / d * ex, -pr / d * ey, -pz / d
        else:
            nx, ny, nz = 0.0, 0.0, -1.0
    # wall velocity at the contact point c = x + d·n (rotation about the wall's axis)
    cx = rx + d * nx
    cy = ry + d * ny
    return radius - d, nx, ny, nz, vx - om * cy, vy + om * cx, vz, 0.0, 0.0, om
