"""Every jitted DEM kernel against its plain-numpy twin (charging/dem/reference.py) on tiny
inputs, plus the invariants of the parallel/serial pair and of the neighbour list."""

import numpy as np
import pytest

from charging.dem import Cone, ContactRegistry, Cylinder, Engine, Material, PairModel, Particles, Plane, Plate
from charging.dem import neighbours as nbm
from charging.dem import reference as ref
from charging.dem.forces import contact, forces_parallel, forces_serial
from charging.dem.integrate import kick_drift_serial
from charging.dem.walls import geometry_tuple, pack_walls, wall_geometry

RNG = np.random.default_rng(np.random.SeedSequence(20261214))
STEEL = Material("steel", 2.0e8, 0.3, 7800.0)
BEAD = Material("bead", 1.0e7, 0.25, 2500.0)
COKE = Material("coke", 5.0e6, 0.22, 1050.0)

MODELS = [
    PairModel("hertz", "tsuji", "mindlin", "none", restitution=0.5, friction=0.5),
    PairModel("hertz", "tsuji", "mindlin", "sds", restitution=0.3, friction=0.4, rolling_friction=0.1,
              k_roll_n_m=1000.0, gamma_roll_n_s_m=0.5),
    PairModel("hertz", "tsuji", "mindlin", "constant_torque", restitution=0.7, friction=0.6, rolling_friction=0.05),
    PairModel("hooke", "linear", "linear_history", "area_torque", restitution=0.4, friction=0.3, kn_n_m=2.0e4),
    PairModel("hooke", "none", "none", "none", restitution=1.0, friction=0.0, kn_n_m=5.0e3),
    PairModel("hertz", "tsuji", "mindlin", "constant_torque", twisting="constant_torque", restitution=0.5,
              friction=0.8, rolling_friction=0.3, twisting_friction=0.3),
    PairModel("hertz", "tsuji", "mindlin", "sds", twisting="constant_torque", restitution=0.3, friction=0.4,
              rolling_friction=0.1, k_roll_n_m=1000.0, gamma_roll_n_s_m=0.5, twisting_friction=2.0),
]


def _registry(model_pp, model_pw=None):
    pw = model_pw or model_pp
    pairs = {("bead", "bead"): model_pp, ("coke", "coke"): model_pp, ("bead", "coke"): model_pp,
             ("bead", "steel"): pw, ("coke", "steel"): pw, ("steel", "steel"): pw}
    return ContactRegistry([BEAD, COKE, STEEL], pairs)


def _model_id(m):
    return f"{m.normal}-{m.tangential}-{m.rolling}" + ("" if m.twisting == "none" else f"-twist-{m.twisting}")


@pytest.mark.parametrize("model", MODELS, ids=_model_id)
def test_contact_matches_reference(model):
    reg = _registry(model)
    k = 40
    delta = RNG.uniform(1e-7, 3e-4, k)
    n = RNG.normal(size=(k, 3))
    n /= np.linalg.norm(n, axis=1)[:, None]
    v = RNG.normal(scale=0.05, size=(k, 3))
    w = RNG.normal(scale=5.0, size=(k, 3))
    ri, rj = RNG.uniform(0.003, 0.01, k), RNG.uniform(0.003, 0.01, k)
    rstar = ri * rj / (ri + rj)
    mstar = RNG.uniform(1e-4, 1e-3, k)
    ii, ij = RNG.uniform(1e-10, 1e-8, k), RNG.uniform(1e-10, 1e-8, k)
    ired = 1.0 / (1.0 / ii + 1.0 / ij)
    ai, aj = RNG.uniform(0.0, 0.5, k), RNG.uniform(0.0, 0.5, k)
    li, lj = ri - delta / 2, rj - delta / 2
    hist = RNG.normal(scale=1e-5, size=(k, 6))
    hist[::3] *= 100.0  # some beyond the Coulomb and rolling caps
    dt = 3e-5
    code, par = reg.codes[0, 1], reg.params[0, 1]
    f_ref, ti_ref, tj_ref, h_ref = ref.contact_ref(code, par, dt, delta, n, v, w, rstar, mstar, ired,
                                                   ri, rj, li, lj, ai, aj, hist)
    for c in range(k):
        out = contact(tuple(int(x) for x in code), tuple(float(x) for x in par), dt, delta[c], tuple(n[c]),
                      tuple(v[c]), tuple(w[c]), rstar[c], mstar[c], (ii[c], ij[c]), ri[c], rj[c], li[c], lj[c],
                      ai[c], aj[c], tuple(hist[c]))
        got = np.array(out)
        np.testing.assert_allclose(got[0:3], f_ref[c], rtol=1e-10, atol=1e-16)
        np.testing.assert_allclose(got[3:6], ti_ref[c], rtol=1e-10, atol=1e-19)
        np.testing.assert_allclose(got[6:9], tj_ref[c], rtol=1e-10, atol=1e-19)
        if model.tangential != "none":
            np.testing.assert_allclose(got[9:12], h_ref[c, 0:3], rtol=1e-10, atol=1e-18)
        if model.rolling == "sds":
            np.testing.assert_allclose(got[12:15], h_ref[c, 3:6], rtol=1e-10, atol=1e-18)


WALLS = [Plane((0.0, 0.0, -0.01), (0.1, 0.0, 1.0), material="steel"),
         Cylinder(0.05, material="steel", omega_rad_s=2.0),
         Cylinder(0.01, material="steel", inside=False, z_min_m=-0.05, z_max_m=0.05),
         Cone(0.0, 0.02, 0.06, -0.01, material="steel", omega_rad_s=-1.0),
         Cone(0.03, -0.02, 0.03, 0.02, material="steel"),
         Plate((0.005, -0.01, 0.002), (1.0, 0.2, 0.1), (0.0, 1.0, -0.3), 0.03, 0.015, material="steel",
               velocity_m_s=(0.1, -0.2, 0.05), omega_rad_s=(0.5, -1.5, 2.0), origin_m=(0.0, 0.0, 0.3)),
         Plate((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), (0.6, 0.8, 0.0), 0.01, 0.04, material="steel", two_sided=False,
               omega_rad_s=(0.0, 0.0, 1.4), origin_m=(0.02, 0.0, 0.0))]


@pytest.mark.parametrize("w", range(len(WALLS)))
def test_wall_geometry_matches_reference(w):
    kind, _mat, geom = pack_walls([WALLS[w]], lambda name: 0)
    x = RNG.uniform(-0.06, 0.06, size=(60, 3))
    x[0] = [0.0, 0.0, 0.03]  # on the axis
    radius = np.full(60, 0.004)
    if isinstance(WALLS[w], Plate):   # points near the plate, its edges and corners
        x[1:] = RNG.uniform(-0.045, 0.045, size=(59, 3)) * [1.0, 1.0, 0.2] + geom[0][0:3]
        radius[:] = 0.012
    d_ref, n_ref, u_ref, om_ref = ref.wall_ref(kind[0], geom[0], x, radius)
    g = geometry_tuple(geom[0])
    contacts = 0
    for i in range(len(x)):
        got = wall_geometry(kind[0], g, *x[i], radius[i])
        if d_ref[i] <= -0.5:
            assert got[0] <= 0.0
            continue
        if isinstance(WALLS[w], Plate):  # plates: δ outside contact is only "≤ 0"
            assert (got[0] > 0.0) == (d_ref[i] > 0.0)
            if d_ref[i] <= 0.0:
                if WALLS[w].two_sided:
                    assert got[0] == pytest.approx(d_ref[i], rel=1e-12, abs=1e-15)
                continue
            contacts += 1
        assert got[0] == pytest.approx(d_ref[i], rel=1e-12, abs=1e-15)
        np.testing.assert_allclose(got[1:4], n_ref[i], atol=1e-12)
        np.testing.assert_allclose(got[4:7], u_ref[i], atol=1e-12)
        np.testing.assert_allclose(got[7:10], om_ref[i], atol=0.0)
    if isinstance(WALLS[w], Plate):
        assert contacts >= 10


def _cluster(model, n=18, walls=True, parallel=False, seed=7):
    """n spheres on a jittered 3 × 3 × k lattice (spacing 9.8 mm, R 4.5–5.2 mm): many contacts."""
    rng = np.random.default_rng(seed)
    k = np.arange(n)
    pos = 0.0098 * np.column_stack([k % 3 - 1, (k // 3) % 3 - 1, k // 9]) + rng.uniform(-3e-4, 3e-4, (n, 3))
    rad = rng.uniform(0.0045, 0.0052, n)
    p = Particles.create(pos, rad, np.where(np.arange(n) % 2, 2500.0, 1050.0), material=np.arange(n) % 2,
                         velocity_m_s=rng.normal(scale=0.05, size=(n, 3)),
                         omega_rad_s=rng.normal(scale=3.0, size=(n, 3)),
                         rolling_coef=rng.uniform(0.0, 0.4, n))
    # a moving, rotating plate touches the y = +1 column on its face, edges and corner
    plate = Plate((0.0, 0.0145, 0.002), (1.0, 0.0, 0.1), (0.0, 0.0, 1.0), 0.008, 0.004, material="steel",
                  velocity_m_s=(0.02, 0.0, -0.01), omega_rad_s=(0.3, -2.0, 1.0), origin_m=(0.0, 0.0, 0.1))
    wl = [Plane((0, 0, -0.0045), (0, 0, 1), material="steel"), Cylinder(0.0184, material="steel"),
          plate] if walls else []
    # loose guard: the random cluster overlaps strongly, which the kernels must still get right
    return Engine(p, _registry(model), wl, parallel=parallel, overlap_guard=0.9, skin_m=0.002)


@pytest.mark.parametrize("model", MODELS, ids=_model_id)
def test_forces_match_all_pairs_reference(model):
    eng = _cluster(model)
    p, nl = eng.particles, eng.nlist
    # give every touching contact a random history (some beyond the caps)
    rng = np.random.default_rng(3)
    nl.hist[:] = rng.normal(scale=2e-5, size=nl.hist.shape) * nl.touch[:, None]
    eng.wall_hist[:] = rng.normal(scale=2e-5, size=eng.wall_hist.shape) * eng.wall_touch[:, None]
    own = np.repeat(np.arange(len(p)), np.diff(nl.start))
    pair_hist = {(int(p.pid[i]), int(p.pid[j])): nl.hist[e].copy()
                 for e, (i, j) in enumerate(zip(own, nl.partner)) if nl.touch[e]}
    nw = len(eng.walls)
    wall_hist = {(int(p.pid[k // nw]), k % nw): eng.wall_hist[k].copy() for k in range(len(eng.wall_hist))
                 if eng.wall_touch[k]}
    state = [a.copy() for a in (p.position_m, p.velocity_m_s, p.omega_rad_s)]
    dt = 2e-5
    f_ref, t_ref = ref.all_forces_ref(*state, p.radius_m, p.mass_kg, p.inertia_kg_m2, p.material,
                                      p.rolling_coef, p.pid, eng.registry.codes, eng.registry.params, dt,
                                      pair_hist, (eng.wall_kind, eng.wall_material, eng.wall_geom), wall_hist)
    p.velocity_pred_m_s[:] = p.velocity_m_s
    p.omega_pred_rad_s[:] = p.omega_rad_s
    forces_serial(eng._pt(), nl.as_tuple(), eng._wl(), eng._md(), dt, 0.0, 0.0, 0.0, 0.0, eng.worst)
    assert nl.touch.sum() >= 5, "the cluster should have contacts"
    scale = np.abs(f_ref).max()
    np.testing.assert_allclose(p.force_n, f_ref, rtol=1e-9, atol=1e-12 * scale)
    np.testing.assert_allclose(p.torque_n_m, t_ref, rtol=1e-9, atol=1e-12 * scale * 0.01)
    used = np.array([model.tangential != "none"] * 3 + [model.rolling == "sds"] * 3)
    for e, (i, j) in enumerate(zip(own, nl.partner)):
        key = (int(p.pid[i]), int(p.pid[j]))
        if nl.touch[e]:
            np.testing.assert_allclose(nl.hist[e][used], pair_hist[key][used], rtol=1e-9, atol=1e-18)
        else:
            assert key not in pair_hist and not nl.hist[e].any()
    for k in range(len(eng.wall_hist)):
        key = (int(p.pid[k // nw]), k % nw)
        if eng.wall_touch[k]:
            np.testing.assert_allclose(eng.wall_hist[k][used], wall_hist[key][used], rtol=1e-9, atol=1e-18)


@pytest.mark.parametrize("model", MODELS[:4] + MODELS[5:6], ids=_model_id)
def test_parallel_is_bit_identical_to_serial(model):
    runs = []
    for parallel in (False, True):
        eng = _cluster(model, n=60, parallel=parallel, seed=11)
        eng.gravity_m_s2 = (0.0, 0.0, -9.81)
        eng.run(40)
        p = eng.particles
        runs.append([p.by_pid(a) for a in ("position_m", "velocity_m_s", "omega_rad_s", "force_n", "torque_n_m")])
    for a, b in zip(*runs):
        assert np.array_equal(a, b)


def test_parallel_kernel_directly_equals_serial():
    eng_s = _cluster(MODELS[1], n=40, seed=5)
    eng_p = _cluster(MODELS[1], n=40, parallel=True, seed=5)
    for eng, fn in ((eng_s, forces_serial), (eng_p, forces_parallel)):
        eng.particles.velocity_pred_m_s[:] = eng.particles.velocity_m_s
        eng.particles.omega_pred_rad_s[:] = eng.particles.omega_rad_s
        fn(eng._pt(), eng.nlist.as_tuple(), eng._wl(), eng._md(), 1e-5, 0.0, 0.0, -9.81, 0.0, eng.worst)
    assert np.array_equal(eng_s.particles.force_n, eng_p.particles.force_n)
    assert np.array_equal(eng_s.particles.torque_n_m, eng_p.particles.torque_n_m)
    assert np.array_equal(eng_s.particles.velocity_m_s, eng_p.particles.velocity_m_s)


def test_newton_third_law_and_momentum():
    """Without walls and gravity the contact forces sum to zero (to rounding)."""
    eng = _cluster(MODELS[1], n=30, walls=False)
    f = eng.particles.force_n
    assert np.abs(f.sum(axis=0)).max() < 1e-12 * np.abs(f).max()
    p = eng.particles
    mom0 = (p.mass_kg[:, None] * p.velocity_m_s).sum(axis=0)
    eng.gravity_m_s2 = (0.0, 0.0, 0.0)
    eng.run(50)
    mom1 = (p.mass_kg[:, None] * p.velocity_m_s).sum(axis=0)
    np.testing.assert_allclose(mom1, mom0, atol=1e-15)


def test_neighbour_list_matches_brute_force():
    rng = np.random.default_rng(1)
    n = 120
    pos = rng.uniform(0.0, 0.1, size=(n, 3))
    rad = rng.uniform(0.002, 0.008, n)
    frozen = (rng.random(n) < 0.3).astype(np.uint8)
    q = Particles.create(pos, rad, 2500.0, frozen=frozen)
    skin = 0.003
    expected = ref.neighbour_pairs_ref(q.position_m, q.radius_m, q.pid, q.frozen, skin)
    lo, cell, dims = nbm.grid_for(q.position_m, nbm.cell_size_m(q.radius_m, skin))
    cid = nbm.cell_index(q.position_m, lo, cell, dims)
    order, cell_start = nbm.counting_sort(cid, int(np.prod(dims)))
    q.reorder(order)
    cid = cid[order]
    assert np.all(np.diff(cid) >= 0)  # sorted by cell
    start, partner = nbm.build_half_list(q.position_m, q.radius_m, q.pid, q.frozen, cid, cell_start, dims, skin)
    own = np.repeat(np.arange(n), np.diff(start))
    got = {(int(q.pid[i]), int(q.pid[j])) for i, j in zip(own, partner)}
    assert got == expected
    assert len(got) == len(partner)  # no duplicates


def test_counting_sort_and_reverse_index():
    key = np.array([3, 0, 2, 3, 0, 1, 3], np.int64)
    order, start = nbm.counting_sort(key, 5)
    np.testing.assert_array_equal(order, np.argsort(key, kind="stable"))
    np.testing.assert_array_equal(start, np.searchsorted(np.sort(key), np.arange(6)))
    start = np.array([0, 2, 3, 3, 4], np.int64)    # rows of slots 0..3
    partner = np.array([1, 3, 0, 2], np.int32)     # (0,1) (0,3) (1,0) (3,2)
    rstart, rentry = nbm.reverse_index(start, partner, 4)
    np.testing.assert_array_equal(rstart, [0, 1, 2, 3, 4])
    np.testing.assert_array_equal(rentry, [2, 0, 3, 1])  # per partner, in owner order


def test_history_carried_by_pid_across_rebuilds():
    """A loaded tangential and rolling spring survives re-sorting and rebuilding bit for bit."""
    model = MODELS[1]
    reg = ContactRegistry([BEAD], default=model)

    def make():
        # three spheres: 0 and 2 press on 1 and slide, far apart in slot order after sorting
        pos = [[0.0, 0.0, 0.0], [0.0096, 0.0, 0.0], [0.0192, 0.0001, 0.0]]
        p = Particles.create(pos, 0.005, 2500.0, velocity_m_s=[[0.03, 0.02, 0], [0, 0, 0], [-0.03, -0.02, 0.01]],
                             omega_rad_s=[[0, 0, 3.0], [1.0, 0, 0], [0, 2.0, 0]])
        return Engine(p, reg, gravity_m_s2=(0, 0, 0), skin_m=0.02)  # one cell: slots can permute

    a, b = make(), make()
    rng = np.random.default_rng(4)
    slots = set()
    loaded = 0
    for _ in range(60):
        a.run(1)
        b.run(1)
        b.rebuild(_shuffle=rng)  # new slots for the same particles, then a new list
        slots.add(tuple(b.particles.pid))
        loaded += int(b.nlist.touch.sum() == 2 and np.abs(b.nlist.hist[b.nlist.touch == 1]).min() > 0)
    assert a.rebuilds < 5 and b.rebuilds > 60 and len(slots) > 3
    assert loaded >= 15  # steps in which both contacts held tangential and rolling springs
    for name in ("position_m", "velocity_m_s", "omega_rad_s"):
        assert np.array_equal(a.particles.by_pid(name), b.particles.by_pid(name))


def test_kick_drift_matches_reference():
    rng = np.random.default_rng(2)
    n = 10
    p = Particles.create(rng.uniform(0, 1, (n, 3)), 0.01, 1000.0, velocity_m_s=rng.normal(size=(n, 3)),
                         omega_rad_s=rng.normal(size=(n, 3)), frozen=(np.arange(n) == 3))
    p.force_n[:] = rng.normal(size=(n, 3)) * 1e-3
    p.torque_n_m[:] = rng.normal(size=(n, 3)) * 1e-6
    x0, v0, w0 = p.position_m.copy(), p.velocity_m_s.copy(), p.omega_rad_s.copy()
    dt, g, gam = 1e-3, np.array([0.0, 0.0, -9.81]), 0.002
    pt = (p.position_m, p.velocity_m_s, p.omega_rad_s, p.force_n, p.torque_n_m, p.radius_m, p.mass_kg,
          p.inertia_kg_m2, p.material, p.rolling_coef, p.frozen, p.position_at_build_m, p.velocity_pred_m_s,
          p.omega_pred_rad_s)
    far = kick_drift_serial(pt, dt, *g, gam, np.zeros((0, 10)), 0.0)
    acc = (p.force_n - gam * v0) / p.mass_kg[:, None] + g
    v_half = v0 + 0.5 * dt * acc
    w_half = w0 + 0.5 * dt * p.torque_n_m / p.inertia_kg_m2[:, None]
    mob = np.arange(n) != 3
    np.testing.assert_allclose(p.velocity_m_s[mob], v_half[mob], rtol=1e-14)
    np.testing.assert_allclose(p.position_m[mob], (x0 + dt * v_half)[mob], rtol=1e-14)
    np.testing.assert_allclose(p.omega_rad_s[mob], w_half[mob], rtol=1e-14)
    np.testing.assert_allclose(p.velocity_pred_m_s[mob], (v0 + dt * acc)[mob], rtol=1e-13)
    assert np.array_equal(p.position_m[3], x0[3]) and np.array_equal(p.velocity_m_s[3], v0[3])
    assert far == mob.sum()
