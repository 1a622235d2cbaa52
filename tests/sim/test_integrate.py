"""The integrator's passes against a NumPy statement of LAMMPS fix nve/limit (SPEC section 6)."""

import numpy as np
import pytest

from porofilm.sim.kernels import integrate

BOX = np.array([25e-6, 25e-6, 50e-6])
PERIODIC = np.array([True, True])
HALF_DT, DT, LIMIT = 5.0, 10.0, 1e-9


def _particles(n, seed=0):
    rng = np.random.default_rng(seed)
    positions = rng.uniform(-0.02, 1.02, (n, 3)) * BOX
    velocities = rng.normal(0.0, 1e-9, (n, 3))
    forces = rng.normal(0.0, 1e-13, (n, 3))
    forces[: n // 10] *= 1e-6  # some kicks stay under the cap
    velocities[:3] = 0.0
    forces[:3] = 0.0  # at rest: |v| = 0 must not give NaN
    mass = rng.uniform(2e-17, 9e-17, n)
    reference = positions + rng.normal(0.0, 1e-7, (n, 3))
    return positions, velocities, forces, mass, reference


def _expected(positions, velocities, forces, mass, reference, stale_distance):
    v = velocities + HALF_DT * forces / mass[:, None]
    speed = np.linalg.norm(v, axis=1)
    capped = speed > LIMIT
    v[capped] *= (LIMIT / speed[capped])[:, None]
    x = positions + DT * v
    for axis in (0, 1):
        x[:, axis] = np.where(x[:, axis] >= BOX[axis], x[:, axis] - BOX[axis], x[:, axis])
        x[:, axis] = np.where(x[:, axis] < 0.0, x[:, axis] + BOX[axis], x[:, axis])
    bad = int((~((x >= 0.0) & (x <= BOX)).all(axis=1)).sum())
    d = x - reference
    d[:, :2] -= BOX[:2] * np.round(d[:, :2] / BOX[:2])
    stale = int((np.einsum("ij,ij->i", d, d) > stale_distance**2).sum())
    return x, v, bad, stale


@pytest.mark.parametrize("kernel", [integrate.kick_drift, integrate.kick_drift.one_thread])
def test_kick_drift_caps_wraps_and_counts_like_the_reference(kernel):
    n = 3 * integrate.CHUNK + 17  # several chunks of the parallel pass
    positions, velocities, forces, mass, reference = _particles(n)
    x, v, bad, stale = _expected(positions, velocities, forces, mass, reference, 1.2e-7)
    got_bad, got_stale = kernel(positions, velocities, forces, mass, reference, n, HALF_DT, DT, LIMIT, BOX,
                                PERIODIC, True, 1.2e-7)
    np.testing.assert_allclose(velocities, v, rtol=1e-12, atol=0.0)
    np.testing.assert_allclose(positions, x, rtol=1e-12, atol=1e-20)
    assert np.isfinite(velocities).all() and (np.linalg.norm(velocities, axis=1) <= LIMIT * (1 + 1e-12)).all()
    assert (got_bad, got_stale) == (bad, stale)
    assert 0 < stale < n and bad > 0


def test_kick_drift_reports_no_stale_particle_unless_asked_and_all_without_a_reference():
    n = 500
    positions, velocities, forces, mass, reference = _particles(n, seed=1)
    args = (forces, mass)
    _, stale = integrate.kick_drift.one_thread(positions, velocities, *args, reference, n, HALF_DT, DT, LIMIT, BOX,
                                               PERIODIC, False, 0.0)
    assert stale == 0
    _, stale = integrate.kick_drift(positions, velocities, *args, reference[:10], n, HALF_DT, DT, LIMIT, BOX,
                                    PERIODIC, True, 1.0)
    assert stale == n


def test_the_parallel_passes_give_the_one_thread_values_bit_for_bit():
    n = 2 * integrate.CHUNK + 5
    one = _particles(n, seed=2)
    many = tuple(a.copy() for a in one)
    assert integrate.kick_drift(*many, n, HALF_DT, DT, LIMIT, BOX, PERIODIC, True, 1e-7) == \
        integrate.kick_drift.one_thread(*one, n, HALF_DT, DT, LIMIT, BOX, PERIODIC, True, 1e-7)
    integrate.half_kick(many[1], many[2], many[3], n, HALF_DT, LIMIT)
    integrate.half_kick.one_thread(one[1], one[2], one[3], n, HALF_DT, LIMIT)
    assert all(np.array_equal(a, b) for a, b in zip(one, many))
