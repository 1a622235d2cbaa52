import numpy as np
import pytest

from porofilm.analysis.design_space import family_bounds
from porofilm.analysis.surface import best_sampled_mean, fit_surface

from analysis_fixtures import smooth_objective


@pytest.fixture(scope="module")
def samples():
    rng = np.random.default_rng(7)
    n_unit = rng.integers(1, 16, 80).astype(float)
    d_bar = rng.uniform(0.1, 0.5, 80)
    values = np.array([smooth_objective(n, d) for n, d in zip(n_unit, d_bar)])
    return n_unit, d_bar, values + 50.0 * rng.standard_normal(80)


@pytest.fixture(scope="module")
def surface(samples):
    return fit_surface(*samples, family_bounds("lattice"), seed=0)


def test_posterior_mean_recovers_a_smooth_objective(surface):
    grid = surface.on_grid(41)
    truth = np.array([[smooth_objective(n, d) for d in grid.d_values] for n in grid.n_values])
    assert grid.mean.shape == (15, 41)
    # Within the noise level plus a small interpolation error over the whole design space,
    # against a total spread of ~19000 particles.
    assert np.sqrt(np.mean((grid.mean - truth) ** 2)) < 250.0
    best, n_best, d_best = grid.best()
    assert n_best in (3.0, 4.0, 5.0)
    assert abs(d_best - 0.4) < 0.05
    assert best == pytest.approx(30000.0, abs=300.0)


def test_uncertainty_grows_away_from_the_data(samples):
    n_unit, d_bar, values = samples
    low_d = d_bar < 0.3
    fitted = fit_surface(n_unit[low_d], d_bar[low_d], values[low_d], family_bounds("lattice"))
    _, std = fitted.predict(np.array([4.0, 4.0]), np.array([0.2, 0.5]))
    assert std[1] > 3 * std[0]


def test_best_sampled_mean_is_at_a_sampled_design(surface, samples):
    n_unit, d_bar, _ = samples
    value, index = best_sampled_mean(surface, n_unit, d_bar)
    mean, _ = surface.predict(n_unit, d_bar)
    assert value == pytest.approx(mean.max())
    assert abs(n_unit[index] - 4) <= 1


def test_same_seed_gives_the_same_fit(samples, surface):
    again = fit_surface(*samples, family_bounds("lattice"), seed=0)
    assert np.array_equal(again.on_grid(11).mean, surface.on_grid(11).mean)
