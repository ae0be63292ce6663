"""The case schema: frozen dataclasses, one per TOML table, SI units inside.

Keys carry their unit in the name.  Angles of the chute are from the vertical,
as operators state them; the shaft angle is from the horizontal, as furnace
drawings give it.  z is height, positive up, from the zero level.
"""

from __future__ import annotations

from dataclasses import dataclass

from .spec import Bool, Num, NumList, Str, Table, TableDict, TableList, key

# ribs on a DEM chute (dem.chute = "walls", and a delivery scene's): each is a plate wall with a
# history slot per parcel.  The shipped rock boxes have 14; a delivery scene at a 5 um spacing
# (its range's end) made 700,000 and ran 0.02 s in 20 s of wall time
MAX_RIBS = 200

POS = dict(lo=0.0, lo_open=True)


@dataclass(frozen=True, kw_only=True)
class CaseMeta:
    name: str = key(Str(doc="case name, used for the default output folder"))
    seed: int = key(Num(0, 2**63 - 1, integer=True, doc="RNG seed, recorded in every output"), 1)
    cycles: int = key(Num(1, 10_000, integer=True, doc="passes through the charging program"), 1)
    description: str = key(Str(doc="free text"), "")
    source: str = key(Str(doc="where the case's numbers come from"), "")


@dataclass(frozen=True, kw_only=True)
class Furnace:
    throat_radius_m: float = key(Num(0.1, 20.0, unit="m", doc="radius of the vertical throat wall"))
    throat_top_m: float = key(Num(-50, 50, unit="m", doc="z of the top of the throat wall"), 0.0)
    throat_height_m: float = key(Num(0.1, 50, unit="m", doc="height of the vertical throat wall"))
    shaft_angle_deg: float = key(
        Num(45, 90, unit="deg", doc="wall angle below the throat, from the horizontal (90 = vertical)"), 90.0
    )
    stockline_setpoint_m: float = key(Num(-100, 100, unit="m", doc="z of the stock line at the rod when a dump starts"))
    domain_bottom_m: float = key(Num(-200, 100, unit="m", doc="z of the bottom of the modelled burden"))


@dataclass(frozen=True, kw_only=True)
class Chute:
    length_m: float = key(Num(0.2, 10.0, unit="m", doc="chute length from the pivot to the tip"))
    pivot_height_m: float = key(Num(-50, 100, unit="m", doc="z of the chute pivot (on the furnace axis)"))
    rpm: float = key(Num(0.0, 30.0, unit="rpm", doc="rotation speed of the chute"))
    notch_angles_deg: tuple = key(NumList(Num(0.0, 70.0, unit="deg"), 1, 100, doc="tilt of notch 1..n from the vertical"))
    tilt_rate_deg_s: float = key(Num(0.01, 100.0, unit="deg/s", doc="tilt speed between notches (material flows meanwhile)"), 1.5)
    liner: str = key(Str(choices=("straight", "rockbox", "hybrid"), doc="liner: steel, ribs holding burden, ribs on the upper part"), "straight")
    hybrid_rib_fraction: float = key(Num(0.0, 1.0, unit="-", doc="share of the chute length with ribs (hybrid liner)"), 2.0 / 3.0)
    width_m: float = key(Num(0.05, 3.0, unit="m", doc="width of the stream on the chute, sets the stream thickness"), 0.8)
    spout_height_m: float = key(Num(0.0, 20.0, unit="m", doc="height of the feeder spout above the chute (seed 000 Eq. 1)"), 3.0)
    spout_correction: float = key(Num(0.0, 1.0, lo_open=True, unit="-", doc="collision factor K_f of seed 000 Eq. 1"), 0.8)
    hopper_exit_speed_m_s: float = key(Num(0.0, 20.0, unit="m/s", doc="speed at the feeder spout entrance"), 0.5)


@dataclass(frozen=True, kw_only=True)
class Material:
    kind: str = key(Str(choices=("coke", "ore"), doc="coke or ore (iron-bearing): decides Lo/Lc and O/C"))
    particle_density_kg_m3: float = key(Num(100, 10_000, unit="kg/m3", doc="apparent density of one particle"))
    bulk_density_kg_m3: float = key(Num(50, 9_500, unit="kg/m3", doc="density of the bed (mass over bed volume); below the particle density, so at most 9500 (10000 x (1 - 0.05))"))
    sizes_mm: tuple = key(NumList(Num(0.1, 500, unit="mm"), 1, 200, doc="size classes (diameters)"))
    mass_fractions: tuple = key(NumList(Num(0.0, 1.0, unit="-"), 1, 200, doc="mass fraction of each size class (sum 1)"))
    shape_factor: float = key(Num(0.05, 1.0, lo_open=False, unit="-", doc="sphericity"))
    porosity: float | None = key(Num(0.05, 0.95, unit="-", doc="bed porosity; defaults to 1 - bulk/particle density"), None)
    repose_model: str = key(Str(choices=("constant", "park"), doc="constant angles, or seed 000 Eqs. 8-9"), "constant")
    repose_inner_deg: float = key(Num(1.0, 60.0, unit="deg", doc="repose angle on the centre side of a pile"), 35.0)
    repose_outer_deg: float = key(Num(1.0, 60.0, unit="deg", doc="repose angle on the wall side of a pile"), 30.0)
    repose_max_deg: float = key(Num(1.0, 60.0, unit="deg", doc="A_max of seed 000 Eq. 8"), 35.3)
    repose_constant: float = key(Num(0.01, 100.0, unit="-", doc="C of seed 000 Eq. 8"), 4.5)
    chute_friction: float = key(Num(0.0, 1.5, unit="-", doc="Coulomb friction of the burden on the steel liner"), 0.35)
    burden_friction: float = key(Num(0.0, 1.5, unit="-", doc="friction of burden sliding on burden (ribs, upper stream)"), 0.55)
    # DEM contact properties (model.charging = "dem"); softened values as usual in charging DEM
    youngs_modulus_pa: float = key(Num(1e4, 1e12, unit="Pa", doc="DEM: Young's modulus of a particle (dem.youngs_modulus_pa softens all)"), 1e7)
    poisson_ratio: float = key(Num(0.0, 0.49, unit="-", doc="DEM: Poisson's ratio"), 0.25)
    restitution: float = key(Num(0.01, 1.0, unit="-", doc="DEM: coefficient of restitution (particle-particle and wall)"), 0.3)
    rolling_friction: float = key(Num(0.0, 1.0, unit="-", doc="DEM: rolling friction mu_r (torque mu_r R F_n, seeds/README item 4)"), 0.1)
    twisting_friction: float = key(Num(0.0, 1.0, unit="-", doc="DEM, dem.twisting = 'constant_torque': twisting friction mu_tw (couple mu_tw (R_i + R_j)/2 F_n against the spin about the contact normal)"), 0.0)
    coarse_grain: float | None = key(Num(1.0, 50.0, unit="-", doc="DEM: parcel/particle diameter ratio of this material (default dem.coarse_grain)"), None)
    rolling_alpha_mean: float = key(Num(0.0, 100.0, unit="-", doc="DEM, dem.rolling = 'area_torque': mean of the per-parcel rolling coefficient alpha_i of M_r = -(3/8) alpha_i b F_n (seed 002)"), 0.0)
    rolling_alpha_spread: float = key(Num(0.0, 1.0, unit="-", doc="DEM, dem.rolling = 'area_torque': alpha_i uniform in mean*(1 -/+ spread)"), 0.0)
    size_drift: float = key(Num(0.0, 1.0, unit="-", doc="DEM: hopper segregation s: class fractions drift linearly over a dump from f_k(1 - s x_k) to f_k(1 + s x_k), x_k the centred cumulative mass share of class k (fines first)"), 0.0)
    heap_segregation: float = key(Num(0.0, 1.0, unit="-", doc="profile path: segregation index s of each ring's pile, between mixed as charged (0) and sorted by size along the run-out from the crest (1, fines under the crest, coarse at the toes): local class fractions (1 - s) f_k + s [the class at the point's share of the ring's mass nearer the crest]; each ring keeps its mean size and specific surface"), 0.0)


@dataclass(frozen=True, kw_only=True)
class Ring:
    notch: int = key(Num(1, 100, integer=True, doc="notch number (1 = first of chute.notch_angles_deg)"))
    revolutions: float = key(Num(0.0, 100.0, lo_open=True, unit="rev", doc="chute revolutions at this notch"))


@dataclass(frozen=True, kw_only=True)
class Dump:
    material: str = key(Str(doc="a material name from [materials]"))
    mass_t: float = key(Num(0.0, 1000.0, lo_open=True, unit="t", doc="dump mass"))
    rings: tuple = key(TableList(Ring, 1, 200, doc="rings in charging order"))


@dataclass(frozen=True, kw_only=True)
class Program:
    dumps: tuple = key(TableList(Dump, 0, 100, doc="dumps of one cycle, in order"))


@dataclass(frozen=True, kw_only=True)
class InitialLayer:
    material: str = key(Str(doc="a material name from [materials]"))
    thickness_m: float = key(Num(0.0, 100.0, lo_open=True, unit="m", doc="vertical thickness"))


@dataclass(frozen=True, kw_only=True)
class InitialBurden:
    surface_m: float | None = key(Num(-200, 100, unit="m", doc="z of a flat initial surface"), None)
    surface_r_m: tuple = key(NumList(Num(0.0, 50.0, unit="m"), 2, 10_000, increasing=True, doc="radii of a given stock line"), ())
    surface_z_m: tuple = key(NumList(Num(-200, 100, unit="m"), 2, 10_000, doc="heights of a given stock line"), ())
    layers: tuple = key(TableList(InitialLayer, 0, 1000, doc="layers from the surface down (they follow its shape)"), ())
    fill_material: str = key(Str(doc="material below the listed layers, down to the domain bottom"), "")
    spin_up_cycles: int = key(Num(0, 10_000, integer=True, doc="cycles of the program charged on the fast profile path "
                                  "before the run, unrecorded: the run starts from the bed they leave (0: from the "
                                  "bed above)"), 0)
    from_run: str = key(Str(doc="output folder of an earlier bfsim run (relative to this case file) whose bed, at its "
                            "last checkpoint at a cycle's end, the run starts from: the same throat, radial nodes "
                            "and materials; the program and the rest may differ ('': none)"), "")


@dataclass(frozen=True, kw_only=True)
class Descent:
    stockrod_radius_m: float = key(Num(0.0, 20.0, unit="m", doc="radius of the stockrod (sounding) reading"))
    rod_speed_mm_s: float | None = key(Num(0.0, 100.0, lo_open=True, unit="mm/s", doc="descent speed read by the rod; default: the mean speed"), None)
    production_t_hm_per_day: float | None = key(Num(1.0, 50_000, unit="t/d", doc="hot-metal production, sets the charging volume rate"), None)
    ore_t_per_t_hm: float = key(Num(0.5, 5.0, unit="t/t", doc="ore burden per tonne of hot metal"), 1.6)
    charges_per_day: float | None = key(Num(1.0, 1000.0, unit="1/d", doc="cycles a day (instead of the production rate)"), None)


@dataclass(frozen=True, kw_only=True)
class MixedLayer:
    kajiwara_a_mm_per_j: float = key(Num(0.0, 1.0, unit="mm/J", doc="slope of seed 001 Eq. 6"), 3.49e-4)
    kajiwara_b_mm: float = key(Num(-10_000, 10_000, unit="mm", doc="intercept of seed 001 Eq. 6"), -136.0)
    ore_volume_fraction: float = key(Num(0.05, 0.95, unit="-", doc="ore share of the mixed layer's solids (seed 000: 0.456)"), 0.46)
    porosity: float = key(Num(0.05, 0.95, unit="-", doc="porosity of the mixed layer (0.30-0.35)"), 0.32)
    max_thickness_m: float = key(Num(0.0, 10.0, unit="m", doc="cap on the mixed-layer thickness at the axis"), 1.0)
    pool_radius_fraction: float = key(Num(0.02, 1.0, unit="-", doc="the mixed layer collects within this share of the throat radius"), 0.3)


@dataclass(frozen=True, kw_only=True)
class Model:
    charging: str = key(Str(choices=("profile", "dem"), doc="charging model: the fast stock-line model or the DEM ([dem] cost controls)"),
                        "profile")
    coke_collapse: bool = key(Bool(doc="ore on coke pushes coke to the centre and forms a mixed layer (profile model; the DEM path ignores it, its parcels push what they push)"), True)
    mixed_layer: MixedLayer = key(Table(MixedLayer), MixedLayer())
    radial_nodes: int = key(Num(11, 5001, integer=True, doc="nodes of the stock-line grid from axis to wall"), 201)
    tilt_step_deg: float = key(Num(0.1, 10.0, unit="deg", doc="sub-ring angle step while the chute tilts between notches"), 1.0)
    volume_rtol: float = key(Num(1e-14, 1e-3, unit="-", doc="relative tolerance of the ring volume match"), 1e-10)
    flight_drag: bool = key(Bool(doc="the rising top gas drags the burden in its free flight from the chute tip: "
                                     "lumps of each material's Sauter diameter and shape factor (flight_drag_law), "
                                     "in the gas of [gas] at its top pressure (charging/flight_drag.py); on the DEM "
                                     "path every parcel in free flight at its own size (charging/dem/gas_drag.py), "
                                     "whose slower impact then runs out less down the heap, which the fast path's "
                                     "landing does not have (docs/physics.md, 'Why the sinter disagrees')"),
                            False)
    flight_drag_law: str = key(Str(choices=("haider_levenspiel", "sphere"), doc="model.flight_drag: Haider-Levenspiel's "
                                   "drag of a lump of the material's shape factor as sphericity, or Schiller-Naumann's "
                                   "of a sphere (a lower bound)"), "haider_levenspiel")
    flight_gas_velocity_m_s: float | None = key(Num(0.0, 30.0, unit="m/s", doc="model.flight_drag: the gas's upward "
                                                    "velocity over the stock line; default: [gas] flow_nm3_min over "
                                                    "the throat area at the top pressure and temperature"), None)


@dataclass(frozen=True, kw_only=True)
class Grid:
    nr: int = key(Num(2, 2000, integer=True, doc="cells from the axis to the widest wall radius"), 40)
    nz: int = key(Num(2, 5000, integer=True, doc="cells from the domain bottom to the throat top"), 100)
    map_every: str = key(Str(choices=("dump", "cycle"), doc="when the cell grid is rebuilt and written"), "dump")


@dataclass(frozen=True, kw_only=True)
class Gas:
    enabled: bool = key(Bool(doc="solve the gas flow through the burden (FiPy vectorial Ergun)"), False)
    flow_nm3_min: float = key(Num(0.0, 50_000, lo_open=True, unit="Nm3/min", doc="gas flow through the burden (bosh gas)"), 7500.0)
    top_pressure_bar_abs: float = key(Num(0.5, 10.0, unit="bar", doc="absolute pressure at the top of the modelled region"), 2.5)
    temperature_k: float = key(Num(250.0, 1500.0, unit="K", doc="gas temperature in the throat"), 420.0)
    n2_mole_fraction: float = key(Num(0.0, 1.0, unit="-", doc="top-gas composition (mole fractions, sum 1)"), 0.50)
    co_mole_fraction: float = key(Num(0.0, 1.0, unit="-", doc="top-gas composition"), 0.22)
    co2_mole_fraction: float = key(Num(0.0, 1.0, unit="-", doc="top-gas composition"), 0.22)
    h2_mole_fraction: float = key(Num(0.0, 1.0, unit="-", doc="top-gas composition"), 0.06)
    viscosity_pa_s: float | None = key(Num(1e-6, 1e-3, unit="Pa s", doc="constant viscosity; default: the composition by Wilke's rule over Sutherland species"), None)
    sutherland_mu0_pa_s: float | None = key(Num(1e-6, 1e-3, unit="Pa s", doc="Sutherland law mu0 (with sutherland_t0_k, sutherland_s_k) instead of the composition"), None)
    sutherland_t0_k: float = key(Num(1.0, 2000.0, unit="K", doc="Sutherland reference temperature"), 273.0)
    sutherland_s_k: float = key(Num(0.0, 2000.0, lo_open=True, unit="K", doc="Sutherland constant"), 110.4)
    molar_mass_kg_mol: float | None = key(Num(0.002, 0.1, unit="kg/mol", doc="molar mass; default: from the composition"), None)
    fixed_density_kg_m3: float | None = key(Num(0.01, 100.0, unit="kg/m3", doc="fix the gas density (default: ideal gas)"), None)
    inlet_profile_r_m: tuple = key(NumList(Num(0.0, 50.0, unit="m"), 2, 1000, increasing=True, doc="radii of a radial inlet-flux profile"), ())
    inlet_profile_weight: tuple = key(NumList(Num(0.0, 1e6, unit="-"), 2, 1000, doc="relative inlet flux at those radii (scaled to the flow)"), ())
    probe_depth_m: float = key(Num(0.0, 5.0, unit="m", doc="depth under the local surface of the reported gas velocity"), 0.5)
    solve_every: str = key(Str(choices=("cycle", "dump"), doc="solve after every cycle or after every dump"), "cycle")
    anisotropic: bool = key(Bool(doc="layers thinner than cells: series across, parallel along"), True)
    tolerance: float = key(Num(1e-14, 1e-2, unit="-", doc="relative pressure change to stop the iteration at"), 1e-8)
    max_iterations: int = key(Num(1, 10_000, integer=True, doc="cap on the nonlinear iterations"), 200)


@dataclass(frozen=True, kw_only=True)
class Output:
    dir: str = key(Str(doc="output folder (default results/<case name>)"), "")
    vtk: bool = key(Bool(doc="write VTK files for ParaView"), True)
    vtk_revolve_segments: int = key(Num(0, 720, integer=True, doc="revolve the cell grid to 3D in this many segments (0 = half plane)"), 0)
    plots: bool = key(Bool(doc="write PNG plots"), True)
    radial_stations: int = key(Num(2, 1001, integer=True, doc="radial stations (axis to wall) for Lo/Lc, O/C, surfaces"), 11)
    division_width_m: float = key(Num(0.001, 20.0, unit="m", doc="width of the radial divisions of the per-dump O/C and d_norm (seed 002: 0.262 m)"), 0.262)
    division_count: int | None = key(Num(1, 200, integer=True, doc="radial divisions from the axis, their outer edge inside the throat wall (default: 7, or as many as fit)"), None)
    # a cycle repeats the one before when each change is within these (coupling/periodic.py; docs/physics.md, "The periodic state")
    periodic_stock_line_m: float = key(Num(0.0, 10.0, unit="m", doc="periodic state: the largest change of the stock line from the cycle before"), 0.01)
    periodic_lo_lc: float = key(Num(0.0, 100.0, unit="-", doc="periodic state: the largest change of Lo/Lc from the cycle before"), 0.02)
    periodic_bed_gain: float = key(Num(0.0, 1.0, unit="-", doc="periodic state: the largest share of a cycle's charge the domain may keep or lose"), 1e-3)
    periodic_pressure_drop_rel: float = key(Num(0.0, 10.0, unit="-", doc="periodic state: the largest relative change of the pressure drop from the cycle before"), 0.005)


@dataclass(frozen=True, kw_only=True)
class Dem:
    """Cost controls and numerics of the DEM charging model (model.charging = "dem")."""

    coarse_grain: float = key(Num(1.0, 50.0, unit="-", doc="parcel diameter / particle diameter (l; a parcel stands for l^3 particles)"), 1.0)
    youngs_modulus_pa: float | None = key(Num(1e4, 1e12, unit="Pa", doc="softened Young's modulus for every burden material (default: the materials' own)"), None)
    sector_deg: float = key(Num(1.0, 360.0, unit="deg", doc="simulate a periodic sector of this angle instead of 360 deg"), 360.0)
    sector_stream: str = key(Str(choices=("spread", "gated"), doc="how a sector is fed: gated, the full rate only while the chute is over the sector (each pass as in the furnace), or spread, the chute's azimuth modulo the sector and the rate x sector/360 (every pass lays sector/360 of a furnace pass; the default before 2026-12-24, it shifts a full-scale coke ring inward: docs/physics.md)"), "gated")
    chute: str = key(Str(choices=("walls", "trajectory"), doc="walls: the burden falls from the spout and slides down the DEM chute (its liner); trajectory: parcels start at the chute tip with the chute-exit velocity of the profile model's ODE"), "trajectory")
    chute_side_height_m: float = key(Num(0.01, 5.0, unit="m", doc="walls: height of the U-chute's side walls"), 0.4)
    rib_height_m: float = key(Num(0.005, 1.0, unit="m", doc="walls: height of the rock-box ribs (rockbox, hybrid liners)"), 0.1)
    rib_spacing_m: float = key(Num(0.01, 5.0, unit="m", doc="walls: spacing of the ribs along the chute"), 0.3)
    spout_radius_m: float = key(Num(0.01, 5.0, unit="m", doc="walls: radius of the stream leaving the feeder spout above the pivot"), 0.3)
    spout_gap_m: float = key(Num(0.0, 10.0, unit="m", doc="walls: height of the spout exit above the chute pivot"), 0.3)
    freeze: bool = key(Bool(doc="freeze parcels at rest below the surface (frozen-frozen pairs cost nothing)"), True)
    freeze_speed_m_s: float = key(Num(1e-6, 1.0, unit="m/s", doc="a parcel slower than this ... (at most 1 m/s: a faster bound freezes parcels still rolling down the heap where they are, and the frozen heap grows up to the throat top)"), 0.05)
    freeze_time_s: float = key(Num(0.0, 100.0, unit="s", doc="... for this long ..."), 0.2)
    freeze_depth_m: float | None = key(Num(0.0, 100.0, unit="m", doc="... and this far below the local surface is frozen (default: 2 x the largest parcel diameter)"), None)
    settle_time_s: float = key(Num(0.0, 600.0, unit="s", doc="simulated time after the stream ends before the surface is taken"), 2.0)
    support_diameter_ratio: float | None = key(Num(0.5, 4.0, unit="-", doc="diameter of the initial bed's frozen support parcels / the smallest parcel diameter (default: 2.2, at most the smallest of the materials' largest parcels); at 4 the seal's openings are 0.24 of the smallest parcel's radius"), None)
    initial_bed_depth_m: float | None = key(Num(0.01, 100.0, unit="m", doc="depth of the initial bed (below its surface) turned into frozen parcels (default: the freeze depth + 3 support parcels)"), None)
    time_step_fraction: float = key(Num(0.01, 1.0, unit="-", doc="time step as a fraction of the recommended one (0.1 Rayleigh time)"), 1.0)
    overlap_guard: float = key(Num(0.01, 0.9, unit="-", doc="stop when a contact overlaps more than this fraction of the smaller radius"), 0.3)
    max_impact_speed_m_s: float = key(Num(0.1, 100.0, unit="m/s", doc="impact speed the Hertz contact-time limit of the time step is taken at"), 10.0)
    surface_bins: int = key(Num(4, 2000, integer=True, doc="radial bins of the surface taken from the parcels"), 24)
    lo_lc_min_coke_parcels: float = key(Num(0.0, 10.0, unit="-", doc="Lo/Lc(r) and O/C(r) are reported where the cycle's coke is at least this many coke parcel diameters thick (the smallest of the coke materials' mass-mean parcel diameters), and 1 mm as on the fast path: a thinner coke layer is a few parcels' gaps, and its ratios their noise (docs/physics.md)"), 0.5)
    bed_porosity: str = key(Str(choices=("parcels", "materials"), doc="porosity the gas sees in the cells filled from parcels: the parcels' packing (coarse spheres pack to about 0.40), or the materials' bed porosity blended by the cells' solid shares (docs/physics.md)"), "parcels")
    max_particles: int = key(Num(1, 100_000_000, integer=True, doc="refuse a case whose estimated parcel count exceeds this"), 2_000_000)
    particle_output: bool = key(Bool(doc="write the parcels as .vtp after every dump"), True)
    checkpoint_every_min: float = key(Num(0.0, 1440.0, unit="min", doc="wall time between checkpoints inside a dump (0: only after each dump)"), 10.0)
    contact: str = key(Str(choices=("hertz-mindlin", "linear"), doc="contact law: Hertz-Mindlin with Tsuji damping, or the linear spring-dashpot (Voigt) normal and tangential with a Coulomb slider (seed 002)"), "hertz-mindlin")
    normal_stiffness_n_m: float | None = key(Num(1.0, 1e10, unit="N/m", doc="contact = 'linear': normal spring k_n of every pair (tangential k_t = k_n/(2(1+nu)), seed 004)"), None)
    rolling: str = key(Str(choices=("constant_torque", "area_torque"), doc="rolling resistance: -mu_r R F_n w (materials' rolling_friction) or seed 002's -(3/8) alpha_i b F_n w with alpha_i per parcel (materials' rolling_alpha_mean/spread)"), "constant_torque")
    twisting: str = key(Str(choices=("none", "constant_torque"), doc="twisting resistance: none, or a couple -mu_tw (R_i + R_j)/2 F_n against the spin about the contact normal (materials' twisting_friction)"), "none")


@dataclass(frozen=True, kw_only=True)
class Case:
    case: CaseMeta = key(Table(CaseMeta))
    furnace: Furnace = key(Table(Furnace))
    chute: Chute = key(Table(Chute))
    materials: dict = key(TableDict(Material))
    program: Program = key(Table(Program))
    descent: Descent = key(Table(Descent))
    initial_burden: InitialBurden = key(Table(InitialBurden), InitialBurden())
    model: Model = key(Table(Model), Model())
    grid: Grid = key(Table(Grid), Grid())
    gas: Gas = key(Table(Gas), Gas())
    dem: Dem = key(Table(Dem), Dem())
    output: Output = key(Table(Output), Output())
    # filled by the loader, not by the user
    path: str = ""
    text: str = ""
