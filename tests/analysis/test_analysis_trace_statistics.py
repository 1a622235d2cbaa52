import numpy as np
import pytest

from porofilm.analysis.design_space import default_target
from porofilm.analysis.figure_data import normalized_design_strip, sampling_density
from porofilm.analysis.statistics import (
    compare_studies,
    sample_statistics,
    sampling_batches,
    target_efficiency,
)
from porofilm.analysis.trace import load_trace_csv
from porofilm.errors import InputError


@pytest.fixture
def seed_trace(seed_trace_path):
    return load_trace_csv(seed_trace_path, "spheres", acquisition="ei")


def test_seed_trace_target_region_matches_the_paper(seed_trace):
    result = target_efficiency(seed_trace.n_unit, seed_trace.d_bar, default_target("spheres"),
                               seed_trace.bounds)
    assert seed_trace.size == 500
    assert result.observed == 89
    assert round(result.expected, 2) == 27.55
    assert round(result.improvement_percent, 2) == 223.04


def test_seed_trace_best_design_matches_the_paper(seed_trace):
    best = sample_statistics(seed_trace)["best_trial"]
    assert best["objective"] == 31152
    assert best["n_unit"] == 7
    assert round(best["d_bar"], 3) == 1.108


def test_continuous_n_unit_is_floored(seed_trace):
    raw = seed_trace.n_unit_raw
    assert np.any(raw != np.floor(raw))
    assert np.array_equal(seed_trace.n_unit, np.clip(np.floor(raw), 1, 15))
    assert seed_trace.n_unit.min() >= 1 and seed_trace.n_unit.max() <= 15


def test_sample_variance_is_matlab_style(seed_trace):
    stats = sample_statistics(seed_trace)
    values = seed_trace.objective
    assert stats["variance"] == pytest.approx(((values - values.mean()) ** 2).sum() / (values.size - 1))
    assert stats["mean"] == pytest.approx(values.sum() / values.size)


def test_density_is_a_percentage_of_all_samples(seed_trace):
    density = sampling_density(seed_trace)
    assert density.percent.shape == (20, 20)
    assert density.percent.sum() == pytest.approx(100.0)
    # The densest cell holds the sphere optimum's neighbourhood (n 5-8, D >= 1.0).
    i, j = np.unravel_index(np.argmax(density.percent), density.percent.shape)
    n_centre = 0.5 * (density.n_edges[i] + density.n_edges[i + 1])
    d_centre = 0.5 * (density.d_edges[j] + density.d_edges[j + 1])
    assert 5 <= n_centre < 9 and d_centre >= 1.0


def test_design_strip_is_scaled_to_the_bounds(seed_trace):
    strip = normalized_design_strip(seed_trace)
    assert strip.shape == (2, 500)
    assert strip.min() == pytest.approx(0.0) and strip.max() == pytest.approx(1.0)


def test_batches_follow_the_paper():
    assert sampling_batches(500) == [(0, 300), (300, 400), (400, 500)]
    assert sampling_batches(300) == [(0, 100), (100, 200), (200, 300)]
    batches = sampling_batches(61)
    assert batches[0][0] == 0 and batches[-1][1] == 61
    assert all(b[0] == a[1] for a, b in zip(batches, batches[1:]))
    assert max(b - a for a, b in batches) - min(b - a for a, b in batches) <= 1


def _sample_with(mean: float, variance: float, n: int = 500) -> np.ndarray:
    z = np.random.default_rng(3).standard_normal(n)
    z = (z - z.mean()) / z.std(ddof=1)
    return mean + np.sqrt(variance) * z


def test_relative_differences_as_the_paper_reports_them():
    from porofilm.analysis.trace import StudyTrace

    def trace(name, values):
        nan = np.full(values.size, np.nan)
        return StudyTrace(name, "membrane", name, values, nan, nan, nan, None)

    ei = sample_statistics(trace("ei", _sample_with(30502, 2.62e7)))
    ucb = sample_statistics(trace("ucb", _sample_with(30056, 3.46e7)))
    result = compare_studies(ei, ucb)
    assert result["variance_higher_percent"] == pytest.approx((3.46 / 2.62 - 1) * 100)
    assert result["mean_higher_percent"] == pytest.approx((30056 / 30502 - 1) * 100)
    reverse = compare_studies(ucb, ei)
    assert reverse["mean_higher_percent"] == pytest.approx(1.4839, abs=1e-3)


def test_trace_errors_name_the_problem(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("n_bio,n,d_bar\n1,2,3\n")
    with pytest.raises(InputError, match="n_unit_raw"):
        load_trace_csv(bad, "spheres")
    with pytest.raises(InputError, match="family"):
        load_trace_csv(bad, "foam")
    with pytest.raises(InputError, match="existing CSV"):
        load_trace_csv(tmp_path / "missing.csv", "spheres")
    text = tmp_path / "text.csv"
    text.write_text("objective,n_unit,d_bar\n1,x,3\n")
    with pytest.raises(InputError, match="numbers"):
        load_trace_csv(text, "spheres")
