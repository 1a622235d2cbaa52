import numpy as np
import pytest

from porofilm.analysis.design_space import (
    TargetRegion,
    default_target,
    family_bounds,
    parse_target,
)
from porofilm.analysis.statistics import target_efficiency
from porofilm.errors import InputError
from porofilm.families import family


def test_uniform_expectation_reproduces_both_published_values():
    spheres = default_target("spheres").area_share(family_bounds("spheres")) * 100
    lattice = default_target("lattice").area_share(family_bounds("lattice")) * 100
    assert round(spheres, 2) == 27.55
    assert round(lattice, 2) == 32.14


def test_integer_counting_would_not_give_the_published_values():
    # 10 of 15 integer values: the rule the paper did not use.
    integer_rule = 10 / 15 * (1.2 - 0.9) / (1.2 - 0.5) * 100
    assert round(integer_rule, 2) != 27.55
    assert abs(integer_rule - 28.57) < 0.01


def test_lattice_improvement_matches_the_paper():
    # 62 of the last 100 in the target region (paper, section 3.3): +92.89 %.
    bounds = family_bounds("lattice")
    n_unit = np.r_[np.full(38, 1.0), np.full(62, 5.0)]
    d_bar = np.r_[np.full(38, 0.15), np.full(62, 0.45)]
    result = target_efficiency(n_unit, d_bar, default_target("lattice"), bounds)
    assert result.observed == 62
    assert round(result.expected, 2) == 32.14
    assert round(result.improvement_percent, 2) == 92.89


def test_window_uses_only_the_last_samples():
    bounds = family_bounds("spheres")
    n_unit = np.r_[np.full(50, 5.0), np.full(100, 14.0)]
    d_bar = np.full(150, 1.0)
    assert target_efficiency(n_unit, d_bar, default_target("spheres"), bounds).observed == 0
    short = target_efficiency(n_unit[:40], d_bar[:40], default_target("spheres"), bounds, window=100)
    assert short.window == 40 and short.observed == 40
    assert short.expected == pytest.approx(40 * 9 / 14 * 0.3 / 0.7)


def test_region_bounds_are_closed():
    region = TargetRegion(1, 10, 0.9, 1.2)
    inside = region.contains(np.array([1, 10, 11, 10, 1]), np.array([0.9, 1.2, 1.0, 1.2000001, 0.8999]))
    assert inside.tolist() == [True, True, False, False, False]


def test_parse_target_and_errors():
    assert parse_target("n_unit=1:10,d_bar=0.9:1.2") == TargetRegion(1, 10, 0.9, 1.2)
    assert parse_target(" d_bar=0.3:0.5 , n_unit=2:4") == TargetRegion(2, 4, 0.3, 0.5)
    with pytest.raises(InputError, match="missing d_bar"):
        parse_target("n_unit=1:10")
    with pytest.raises(InputError, match="target variable"):
        parse_target("n=1:10,d_bar=0.9:1.2")
    with pytest.raises(InputError, match="hi > lo"):
        parse_target("n_unit=10:1,d_bar=0.9:1.2")


def test_membrane_default_target_contains_the_published_optimum():
    region = default_target("membrane")
    assert region.contains(np.array([10, 11]), np.array([0.1, 0.1])).all()
    share = region.area_share(family_bounds("membrane"))
    assert 0 < share < 0.2


def test_check_design_rejects_out_of_range():
    lattice = family("lattice")
    assert lattice.check_design(15, 0.5) == (15, 0.5)
    with pytest.raises(InputError, match=r"d_bar = 0.6 .*\[0.1, 0.5\]"):
        lattice.check_design(3, 0.6)
    with pytest.raises(InputError, match="n_unit"):
        lattice.check_design(2.5, 0.3)
    with pytest.raises(InputError, match="family"):
        family_bounds("foam")
