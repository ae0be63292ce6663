"""Lab scenes of the DEM engine (``cases/lab/*.toml``): schema and loader.

A lab case is a TOML file whose top-level ``[scene]`` table has ``kind = "pile"`` or
``kind = "bed"``; nothing else marks it (the process cases have no ``[scene]`` table).
It gives the particle material, the contact model keywords of ``charging.dem.PairModel``,
the geometry of its kind (``[pile]`` or ``[bed]``), the number of particles, the seed, the
steps and the output folder.  Validation is that of the process cases (``cases.spec``,
``cases.loader``): unknown keys are refused with a "did you mean", each value is checked
against its range, and every error is a CaseError naming the file, key, value and rule.

    [scene]     kind, name, seed, description
    [material]  diameter_m, density_kg_m3, youngs_modulus_pa, poisson_ratio
    [contact]   normal, damping, tangential, rolling, restitution, friction, ...
    [pile]      (kind "pile") column, base and measurement       see PileGeometry
    [bed]       (kind "bed")  cylinder and lattice of bench.in   see BedGeometry
    (kind "delivery": [material] is a size distribution, plus [wall], [chute], [charge],
    [delivery]; see cases/delivery_schema.py)
    [run]       dt_s (0: Δt = T_Rayleigh/10), overlap_guard, skin_m
    [output]    dir
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .loader import _build
from .spec import CaseError, Num, Str, Table, key

POS = dict(lo=0.0, lo_open=True)
KINDS = ("pile", "bed", "delivery")
# what a lab scene may build before it runs (refused at load above these: a 0.1 mm sphere on a
# 0.35 m base would be 44 million base spheres, a 0.2 mm lattice in the bed's cylinder 4·10⁹
# grid points, and memory runs out before the first step)
MAX_BASE_SPHERES = 2_000_000
MAX_LATTICE_POINTS = 10_000_000


@dataclass(frozen=True, kw_only=True)
class Scene:
    kind: str = key(Str(choices=KINDS, doc="lab scene: 'pile' (angle of repose), 'bed' (bench.in's settled bed) or "
                               "'delivery' (seed 003's delivery plane under the rotating chute)"))
    name: str = key(Str(doc="scene name, used for the default output folder"))
    seed: int = key(Num(0, 2**63 - 1, integer=True, doc="RNG seed of the start, recorded in every output"), 1)
    description: str = key(Str(doc="free text"), "")


@dataclass(frozen=True, kw_only=True)
class LabMaterial:
    name: str = key(Str(doc="material name (walls and base are of the same material)"), "bead")
    diameter_m: float = key(Num(1e-4, 0.5, unit="m", doc="sphere diameter (monodisperse)"))
    density_kg_m3: float = key(Num(100.0, 20_000.0, unit="kg/m3", doc="particle density"))
    youngs_modulus_pa: float = key(Num(1e5, 1e12, unit="Pa", doc="Young's modulus E"))
    poisson_ratio: float = key(Num(0.0, 0.5, hi_open=True, unit="-", doc="Poisson ratio ν"))


@dataclass(frozen=True, kw_only=True)
class Contact:
    """The keywords of charging.dem.PairModel (LAMMPS ``pair granular`` parts)."""

    normal: str = key(Str(choices=("hertz", "hooke"), doc="normal elastic force"), "hertz")
    damping: str = key(Str(choices=("tsuji", "linear", "none"), doc="normal dashpot"), "tsuji")
    tangential: str = key(Str(choices=("mindlin", "linear_history", "none"), doc="tangential spring"), "mindlin")
    rolling: str = key(Str(choices=("none", "constant_torque", "sds"), doc="rolling resistance"), "none")
    twisting: str = key(Str(choices=("none", "constant_torque"),
                            doc="twisting resistance: a couple -mu_tw (R_i + R_j)/2 F_n against the spin about the normal"),
                        "none")
    restitution: float = key(Num(0.0, 1.0, lo_open=True, unit="-", doc="normal coefficient of restitution e"), 0.5)
    friction: float = key(Num(0.0, 10.0, unit="-", doc="sliding friction coefficient μ"), 0.5)
    rolling_friction: float = key(Num(0.0, 10.0, unit="-", doc="rolling friction coefficient μ_r"), 0.0)
    twisting_friction: float = key(Num(0.0, 10.0, unit="-", doc="twisting friction coefficient μ_tw (twisting 'constant_torque')"), 0.0)
    k_roll_n_m: float = key(Num(0.0, 1e12, unit="N/m", doc="SDS rolling spring k_r (rolling 'sds')"), 0.0)
    gamma_roll_n_s_m: float = key(Num(0.0, 1e9, unit="N s/m", doc="SDS rolling dashpot γ_r (rolling 'sds')"), 0.0)
    tangential_damping: float = key(Num(0.0, 10.0, unit="-", doc="scale of the tangential dashpot (1: Tsuji form)"),
                                    1.0)
    kn_n_m: float = key(Num(0.0, 1e12, lo_open=True, unit="N/m", doc="normal stiffness (normal 'hooke')"), None)
    kt_n_m: float = key(Num(0.0, 1e12, lo_open=True, unit="N/m", doc="tangential stiffness (linear_history)"), None)


@dataclass(frozen=True, kw_only=True)
class PileGeometry:
    """Column collapse on a rough base: see charging.dem.lab for the scene, charging.dem.repose
    for the measurement."""

    particles: int = key(Num(10, 200_000, integer=True, doc="mobile spheres in the column"))
    column_radius_m: float = key(Num(0.005, 5.0, unit="m", doc="radius of the cylinder holding the column"))
    base_radius_m: float = key(Num(0.01, 20.0, unit="m", doc="radius of the rough base (a layer of frozen spheres)"))
    lattice_spacing_m: float = key(Num(1e-4, 1.0, unit="m",
                                       doc="simple-cubic start lattice spacing (> the diameter)"))
    jitter_m: float = key(Num(0.0, 0.1, unit="m", doc="uniform random offset of each start position, ± this"), 1e-4)
    settle_steps: int = key(Num(0, 10_000_000, integer=True, doc="steps with the cylinder (the column settles)"))
    collapse_steps: int = key(Num(1, 10_000_000, integer=True, doc="steps after the cylinder is removed"))
    bin_width_m: float = key(Num(1e-4, 1.0, unit="m", doc="radial bin of the surface profile"), 0.01)
    sectors: int = key(Num(1, 360, integer=True, doc="angular sectors: bin height = median of the sector maxima"), 8)
    flank_low: float = key(Num(0.0, 1.0, unit="-", doc="lower end of the fitted flank, fraction of the heap height"),
                           0.2)
    flank_high: float = key(Num(0.0, 1.0, unit="-", doc="upper end of the fitted flank, fraction of the heap height"),
                            0.8)


@dataclass(frozen=True, kw_only=True)
class BedGeometry:
    """bench.in's prep stage: a jittered, vacancy-thinned simple-cubic lattice in a cylinder."""

    particles: int = key(Num(10, 1_000_000, integer=True, doc="spheres on the start lattice"), 20_000)
    cylinder_radius_m: float = key(Num(0.005, 10.0, unit="m", doc="radius of the container"), 0.15)
    lattice_spacing_m: float = key(Num(1e-4, 1.0, unit="m", doc="simple-cubic start lattice spacing"), 0.0102)
    lattice_radius_m: float = key(Num(0.001, 10.0, unit="m", doc="lattice sites within this radius"), 0.144)
    lattice_z_min_m: float = key(Num(0.0, 10.0, unit="m", doc="lowest lattice site"), 0.0051)
    lattice_z_max_m: float = key(Num(0.0, 100.0, unit="m", doc="highest lattice site"), 0.41)
    jitter_m: float = key(Num(0.0, 0.1, unit="m", doc="uniform random offset of each start position, ± this"), 1e-4)
    damped_steps: int = key(Num(0, 10_000_000, integer=True, doc="steps with the global viscous damping"), 10_000)
    free_steps: int = key(Num(0, 10_000_000, integer=True, doc="steps without it"), 2_000)
    viscous_kg_s: float = key(Num(0.0, 1e3, unit="kg/s", doc="global viscous damping (LAMMPS fix viscous)"), 0.002)


@dataclass(frozen=True, kw_only=True)
class Run:
    dt_s: float = key(Num(0.0, 1.0, unit="s", doc="time step; 0: T_Rayleigh/10 (the peer's choice)"), 0.0)
    skin_m: float = key(Num(0.0, 1.0, unit="m", doc="neighbour skin; 0: 0.4 × the radius"), 0.0)
    overlap_guard: float = key(Num(0.0, 1.0, lo_open=True, hi_open=True, unit="-",
                                   doc="stop when an overlap exceeds this fraction of the radius"), 0.3)
    max_impact_speed_m_s: float = key(Num(0.0, 100.0, lo_open=True, unit="m/s",
                                          doc="speed for the contact-time limit of Δt"), 3.0)


@dataclass(frozen=True, kw_only=True)
class Output:
    dir: str = key(Str(doc="output folder (default results/lab/<scene name>)"), "")


@dataclass(frozen=True, kw_only=True)
class PileCase:
    scene: Scene = key(Table(Scene))
    material: LabMaterial = key(Table(LabMaterial))
    contact: Contact = key(Table(Contact), Contact())
    pile: PileGeometry = key(Table(PileGeometry))
    run: Run = key(Table(Run), Run())
    output: Output = key(Table(Output), Output())
    path: str = ""
    text: str = ""


@dataclass(frozen=True, kw_only=True)
class BedCase:
    scene: Scene = key(Table(Scene))
    material: LabMaterial = key(Table(LabMaterial))
    contact: Contact = key(Table(Contact), Contact())
    bed: BedGeometry = key(Table(BedGeometry), BedGeometry())
    run: Run = key(Table(Run), Run())
    output: Output = key(Table(Output), Output())
    path: str = ""
    text: str = ""


from .delivery_schema import DeliveryCase, delivery_checks  # noqa: E402  (it uses the tables above)

CASE_CLASSES = {"pile": PileCase, "bed": BedCase, "delivery": DeliveryCase}


def is_lab_text(raw: dict) -> bool:
    """A parsed TOML document is a lab case when it has a top-level [scene] table."""
    return isinstance(raw.get("scene"), dict)


def is_lab_file(path: str | Path) -> bool:
    """True for a readable TOML file with a [scene] table (anything else goes to the process loader)."""
    try:
        return is_lab_text(tomllib.loads(Path(path).read_text(encoding="utf-8-sig")))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return False


def load_lab_case(path: str | Path) -> PileCase | BedCase | DeliveryCase:
    """Read, parse and validate a lab case file; raise CaseError on any user error."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise CaseError("case file not found", file=str(path)) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise CaseError(f"cannot read the case file ({exc})", file=str(path)) from None
    return loads_lab_case(text, str(path))


def loads_lab_case(text: str, fname: str = "<string>") -> PileCase | BedCase | DeliveryCase:
    """Parse and validate lab case text (the file name is used in messages)."""
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise CaseError(f"not valid TOML: {exc}", file=fname) from None
    scene = raw.get("scene")
    if not isinstance(scene, dict):
        raise CaseError("missing required table [scene] (a lab case names its kind there)", file=fname,
                        key="scene", value=None)
    kind = _build(Scene, scene, "scene.", fname).kind
    cls = CASE_CLASSES[kind]
    other = [k for k in CASE_CLASSES if k != kind and k in raw]
    if other:
        raise CaseError(f"is a table of scene kind {other[0]!r}, not of {kind!r}", file=fname,
                        key=other[0], value=raw[other[0]])
    case = _build(cls, raw, "", fname, skip=("path", "text"))
    case = dataclasses.replace(case, path=fname, text=text)
    _cross_checks(case, fname)
    return case


def _err(msg: str, fname: str, key_: str, value: Any) -> CaseError:
    return CaseError(msg, file=fname, key=key_, value=value)


def _cross_checks(case, f: str) -> None:
    m, c = case.material, case.contact
    if c.normal == "hooke" and c.kn_n_m is None:
        raise _err("is required with contact.normal = 'hooke'", f, "contact.kn_n_m", None)
    if c.damping == "tsuji" and c.normal != "hertz":
        raise _err("needs contact.normal = 'hertz' ('linear' goes with 'hooke')", f, "contact.damping", c.damping)
    if c.damping == "linear" and c.normal != "hooke":
        raise _err("needs contact.normal = 'hooke' ('tsuji' goes with 'hertz')", f, "contact.damping", c.damping)
    if c.tangential == "linear_history" and c.normal == "hertz" and c.kt_n_m is None:
        raise _err("is required with contact.tangential = 'linear_history' and normal 'hertz'", f,
                   "contact.kt_n_m", None)
    if c.rolling == "sds" and not c.k_roll_n_m > 0.0:
        raise _err("must be > 0 with contact.rolling = 'sds'", f, "contact.k_roll_n_m", c.k_roll_n_m)
    if case.scene.kind == "delivery":
        delivery_checks(case, f)
        return
    d = m.diameter_m
    if case.scene.kind == "pile":
        p = case.pile
        if not p.lattice_spacing_m > d:
            raise _err(f"must exceed material.diameter_m ({d:g} m): the start positions may not overlap", f,
                       "pile.lattice_spacing_m", p.lattice_spacing_m)
        if p.jitter_m >= 0.5 * (p.lattice_spacing_m - d):
            raise _err(f"must be below (lattice_spacing_m - diameter_m)/2 = {0.5 * (p.lattice_spacing_m - d):g} m",
                       f, "pile.jitter_m", p.jitter_m)
        if p.column_radius_m < 2.0 * d:
            raise _err(f"must be at least two diameters ({2 * d:g} m)", f, "pile.column_radius_m", p.column_radius_m)
        if p.base_radius_m < 1.5 * p.column_radius_m:
            raise _err(f"must be at least 1.5 × pile.column_radius_m ({1.5 * p.column_radius_m:g} m): "
                       "the heap spreads beyond the column", f, "pile.base_radius_m", p.base_radius_m)
        if p.bin_width_m < 0.5 * d:
            raise _err(f"must be at least half a diameter ({0.5 * d:g} m)", f, "pile.bin_width_m", p.bin_width_m)
        if not p.flank_low < p.flank_high:
            raise _err(f"must be below pile.flank_high ({p.flank_high:g})", f, "pile.flank_low", p.flank_low)
        n_base = math.pi * p.base_radius_m**2 / (d * d * math.sqrt(3.0) / 2.0)    # the hexagonal base layer
        if n_base > MAX_BASE_SPHERES:
            raise _err(f"makes a base of about {n_base:.3g} spheres of {d:g} m (material.diameter_m), more than "
                       f"{MAX_BASE_SPHERES:,}: a smaller base or larger spheres", f, "pile.base_radius_m",
                       p.base_radius_m)
        # (the column's start lattice, built a layer at a time, then has at most about 10⁶ points a
        # layer: the base, 1.5 × the column's radius, bounds the column's radius in diameters)
    else:
        b = case.bed
        if not b.lattice_spacing_m > d:
            raise _err(f"must exceed material.diameter_m ({d:g} m)", f, "bed.lattice_spacing_m", b.lattice_spacing_m)
        if b.lattice_radius_m + 0.5 * d > b.cylinder_radius_m:
            raise _err(f"puts spheres outside the cylinder (bed.cylinder_radius_m = {b.cylinder_radius_m:g} m)", f,
                       "bed.lattice_radius_m", b.lattice_radius_m)
        if b.lattice_z_min_m < 0.5 * d:
            raise _err(f"must be at least a radius ({0.5 * d:g} m) above the floor", f, "bed.lattice_z_min_m",
                       b.lattice_z_min_m)
        if b.jitter_m > 0.5 * (b.lattice_spacing_m - d) * (1.0 + 1e-9):   # neighbours may touch, not overlap
            raise _err(f"must be at most (lattice_spacing_m - diameter_m)/2 = {0.5 * (b.lattice_spacing_m - d):g} m: "
                       "the start positions may not overlap", f, "bed.jitter_m", b.jitter_m)
        if not b.lattice_z_max_m > b.lattice_z_min_m:
            raise _err(f"must be above bed.lattice_z_min_m ({b.lattice_z_min_m:g} m)", f, "bed.lattice_z_max_m",
                       b.lattice_z_max_m)
        a = b.lattice_spacing_m                        # charging.dem.lab.lattice_sites builds this grid
        grid = (2.0 * b.lattice_radius_m / a + 3.0) ** 2 * (b.lattice_z_max_m / a)
        if grid > MAX_LATTICE_POINTS:
            raise _err(f"makes a start lattice of {grid:.3g} grid points, more than {MAX_LATTICE_POINTS:,}: a larger "
                       "spacing or a smaller lattice (bed.lattice_radius_m, bed.lattice_z_max_m)", f,
                       "bed.lattice_spacing_m", a)
