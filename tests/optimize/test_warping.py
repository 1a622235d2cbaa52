"""Warpings of the observed values: order kept, good designs spread, the model fits the warped values."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.stats import skew

from porofilm.errors import InputError
from porofilm.optimize.sampler import BayesianSampler, SamplerSettings
from porofilm.optimize.benchmark_problems import objective_space
from porofilm.optimize.warping import WARPINGS, warp_values

finite_values = st.lists(st.floats(-1e6, 1e6, allow_nan=False), min_size=3, max_size=40)


@pytest.mark.parametrize("warping", WARPINGS)
@settings(max_examples=60, deadline=None)
@given(values=finite_values)
def test_every_warping_keeps_the_order_of_the_designs(warping, values):
    values = np.array(values)
    warped = warp_values(values, warping)
    assert warped.shape == values.shape and np.all(np.isfinite(warped))
    i, j = np.triu_indices(values.size, 1)
    strictly = values[i] < values[j]
    assert np.all(warped[i][strictly] <= warped[j][strictly])
    ties = values[i] == values[j]
    assert np.all(warped[i][ties] == warped[j][ties])


def test_copula_spreads_the_good_designs_evenly_whatever_their_scale():
    # Negated Rosenbrock-like values: two huge losses set the standardized scale.
    values = -np.array([1e5, 3e4, 10.0, 2.0, 1.0, 0.5])
    standardized = (values - values.mean()) / values.std()
    warped = warp_values(values, "copula")
    assert np.ptp(standardized[2:]) < 1e-3 * np.ptp(standardized)
    assert np.ptp(warped[2:]) > 0.4 * np.ptp(warped)
    np.testing.assert_allclose(np.sort(warped), -np.sort(warped)[::-1])


def test_power_makes_a_skewed_sample_more_symmetric():
    rng = np.random.default_rng(4)
    values = -np.exp(rng.normal(0.0, 2.0, 200))  # long tail of bad values
    assert abs(skew(warp_values(values, "power"))) < abs(skew(values)) / 3


def test_values_too_wide_to_standardize_are_ranked_or_left_as_they_are():
    values = np.array([0.0, 0.0, 1e308, -1e308])
    np.testing.assert_array_equal(warp_values(values, "power"), values)
    np.testing.assert_array_equal(np.argsort(warp_values(values, "copula"), kind="stable"), [3, 0, 1, 2])


def test_none_and_constant_values_are_left_as_they_are():
    values = np.array([3.0, -1.0, 2.0])
    np.testing.assert_array_equal(warp_values(values, "none"), values)
    for warping in WARPINGS:
        np.testing.assert_array_equal(warp_values(np.full(5, 7.0), warping), np.full(5, 7.0))


def test_an_unknown_warping_is_refused_with_the_allowed_ones():
    with pytest.raises(InputError, match="output_warping.*none, power, copula"):
        SamplerSettings(output_warping="log")


@pytest.mark.parametrize("warping", ["power", "copula"])
def test_a_warped_sampler_is_deterministic_and_proposes_inside_the_space(warping):
    space = objective_space("branin-mi")
    rng = np.random.default_rng(0)
    units = rng.random((12, space.dim))
    values = -np.exp(5 * units[:, 1]) + units[:, 0]
    proposals = [
        BayesianSampler(space, SamplerSettings(n_init=4, noisy=False, output_warping=warping), seed=2)
        .propose(12, units, values).design
        for _ in range(2)
    ]
    assert proposals[0] == proposals[1]
    assert 1 <= proposals[0]["n_unit"] <= 15 and 0.0 <= proposals[0]["d_bar"] <= 15.0


def test_a_study_records_its_warping_and_refuses_to_resume_with_another(tmp_path):
    from porofilm.optimize import optimize
    from porofilm.optimize.benchmark_problems import BenchmarkObjective

    storage = f"sqlite:///{tmp_path / 'study.db'}"
    space = objective_space("branin")
    study = dict(seed=1, storage=storage, study_name="s", direction="minimize", noisy=False, n_init=10)
    result = optimize(BenchmarkObjective("branin"), space, 12, output_warping="copula", **study)
    assert result.study.user_attrs["output_warping"] == "copula"
    with pytest.raises(InputError, match="output_warping.*copula"):
        optimize(BenchmarkObjective("branin"), space, 13, output_warping="power", **study)


def test_the_seed_recipe_and_several_objectives_take_no_warping():
    from porofilm.optimize import optimize
    from porofilm.optimize.benchmark_problems import BenchmarkObjective

    with pytest.raises(InputError, match="seed recipe"):
        SamplerSettings(acquisition="paper-ei", output_warping="copula")
    assert SamplerSettings(acquisition="paper-ei").output_warping == "none"
    with pytest.raises(InputError, match="output_warping.*one objective"):
        optimize(BenchmarkObjective("branin-currin"), objective_space("branin-currin"), 3,
                 objectives={"branin": "minimize", "currin": "minimize"}, output_warping="power")
