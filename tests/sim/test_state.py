"""The particle state's re-sort and growth."""

import inspect

import numpy as np
import pytest

from porofilm.sim.kernels.permute import gather_particles
from porofilm.sim.state import _ARRAY_FIELDS, EPS, ParticleState


def _random_state(n, rng, capacity=None):
    state = ParticleState.empty(capacity or n)
    state.add(rng.uniform(0, 1e-5, (n, 3)), radius=rng.uniform(4e-7, 7e-7, n), mass=rng.uniform(1e-17, 1e-16, n),
              species=rng.integers(0, 2, n).astype(np.int8), eps_mass=rng.uniform(0, 1e-17, n))
    for name in ("velocities", "forces", "wall_shear", "outer_radius"):
        getattr(state, name)[:n] = rng.normal(size=getattr(state, name)[:n].shape)
    return state


def test_gather_kernel_takes_the_fields_in_state_order():
    names = list(inspect.signature(gather_particles.py_func).parameters)
    assert names[1:11] == list(_ARRAY_FIELDS)
    assert names[11:] == ["to_" + name for name in _ARRAY_FIELDS]


def test_reorder_permutes_every_live_row_and_reuses_its_spares(rng=np.random.default_rng(3)):
    n = 500
    state = _random_state(n, rng, capacity=700)
    arrays_in_use = []
    for _ in range(3):
        before = state.to_arrays()
        order = rng.permutation(n)
        state.reorder(order)
        for name in _ARRAY_FIELDS:
            np.testing.assert_array_equal(state.live(name), before[name][order], err_msg=name)
        arrays_in_use.append({id(getattr(state, name)) for name in _ARRAY_FIELDS} | set(map(id, state._spare.values())))
    # the state's arrays and the spares take turns: no new arrays after the first re-sort
    assert len(arrays_in_use[0]) == 2 * len(_ARRAY_FIELDS)
    assert arrays_in_use[0] == arrays_in_use[1] == arrays_in_use[2]


def test_reorder_after_growth_keeps_the_live_rows(rng=np.random.default_rng(5)):
    state = _random_state(40, rng, capacity=40)
    state.reorder(rng.permutation(40))
    kept = state.to_arrays()
    state.ensure_capacity(100)
    state.add(np.full((1, 3), 5e-6), radius=5e-7, mass=1e-16, species=EPS)
    order = np.arange(41)[::-1]
    state.reorder(order)
    for name in _ARRAY_FIELDS:
        assert getattr(state, name).shape[0] == state.capacity
        np.testing.assert_array_equal(state.live(name)[1:], kept[name][::-1], err_msg=name)
    assert state.species[0] == EPS


def test_reorder_rejects_an_order_of_the_wrong_length():
    state = _random_state(10, np.random.default_rng(0))
    with pytest.raises(ValueError, match=r"shape \(10,\)"):
        state.reorder(np.arange(9))
