"""A changing population: particles added to and removed from a running engine."""

import numpy as np
import pytest

from charging.dem import ContactRegistry, Cylinder, Engine, Material, PairModel, Plane
from charging.dem.particles import Particles
from charging.dem.timestep import UnsafeTimestepError

BEAD = Material("bead", 1e7, 0.25, 2500.0)
REG = ContactRegistry([BEAD], default=PairModel(rolling="none", restitution=0.5, friction=0.5))
R = 0.005


def _walls():
    return [Plane((0, 0, 0), (0, 0, 1), material="bead"), Cylinder(0.03, material="bead")]


def _column(n, z0=0.006):
    return np.column_stack([np.zeros(n), np.zeros(n), z0 + 2.02 * R * np.arange(n)])


def test_engine_starts_empty_and_takes_insertions():
    eng = Engine(Particles.empty(), REG, walls=_walls(), template=Particles.create(np.zeros((1, 3)), R, 2500.0))
    eng.run(10)                      # nothing to integrate; time passes
    assert eng.time_s == pytest.approx(10 * eng.dt_s)
    pids = eng.add_particles(Particles.create(_column(3), R, 2500.0))
    more = eng.add_particles(Particles.create(_column(2, z0=0.1), R, 2500.0))
    assert list(pids) == [0, 1, 2] and list(more) == [3, 4]
    eng.run(2000)
    assert len(eng.particles) == 5 and np.all(np.isfinite(eng.particles.position_m))
    assert sorted(eng.particles.pid) == [0, 1, 2, 3, 4]


def test_removing_a_far_particle_leaves_the_rest_unchanged():
    """A resting column with and without a remote particle: same trajectories (1e-12 m)."""
    base = _column(4)
    lone = np.array([[0.0, 0.0, 0.5]])
    a = Engine(Particles.create(np.vstack([base, lone]), R, 2500.0), REG, walls=_walls())
    b = Engine(Particles.create(base, R, 2500.0), REG, walls=_walls(), dt_s=a.dt_s)
    a.run(500)
    b.run(500)
    a.remove(a.particles.pid == 4)
    a.run(1500)
    b.run(1500)
    assert len(a.particles) == 4
    np.testing.assert_allclose(a.particles.by_pid("position_m"), b.particles.by_pid("position_m"), atol=1e-12)


def test_contact_history_survives_add_and_remove():
    """The tangential spring of a resting contact is carried through add/remove rebuilds."""
    eng = Engine(Particles.create(_column(3), R, 2500.0), REG, walls=_walls())
    eng.run(3000)
    touching = eng.contacts()
    eng.add_particles(Particles.create(np.array([[0.02, 0.0, 0.2]]), R, 2500.0))
    assert eng.contacts() == touching
    eng.remove(eng.particles.pid == 3)
    assert eng.contacts() == touching


def test_an_insertion_that_makes_the_time_step_unsafe_is_refused():
    eng = Engine(Particles.create(_column(2), R, 2500.0), REG, walls=_walls())
    with pytest.raises(UnsafeTimestepError, match="limit"):
        eng.add_particles(Particles.create(np.array([[0.0, 0.0, 0.3]]), 0.1 * R, 2500.0))


def test_removing_everything_then_adding_again():
    eng = Engine(Particles.create(_column(2), R, 2500.0), REG, walls=_walls())
    gone = eng.remove(np.ones(2, bool))
    assert len(gone) == 2 and len(eng.particles) == 0
    eng.run(5)
    eng.add_particles(Particles.create(_column(1), R, 2500.0))
    eng.run(100)
    assert len(eng.particles) == 1 and eng.particles.pid[0] == 2
