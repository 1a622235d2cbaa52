import pytest

from porofilm.errors import InputError
from porofilm.optimize.constraints import Constraint, all_hold, parse_constraint


@pytest.mark.parametrize("text, quantity, comparison, bound", [
    ("throat_diameter_m >= 1e-6", "throat_diameter_m", ">=", 1e-6),
    ("  solid_fraction_material<0.4 ", "solid_fraction_material", "<", 0.4),
    ("n_bio > -3", "n_bio", ">", -3.0),
])
def test_constraints_parse_as_written(text, quantity, comparison, bound):
    assert parse_constraint(text) == Constraint(quantity, comparison, bound)


@pytest.mark.parametrize("text", ["", "throat >= ", ">= 1", "a == 1", "a >= 1 2", "1a >= 2", "a >= nan", "a >= 1e999"])
def test_bad_constraints_name_what_is_allowed(text):
    with pytest.raises(InputError, match="constraint"):
        parse_constraint(text)


def test_constraints_hold_on_their_side_only():
    wide = parse_constraint("throat_diameter_m >= 1e-6")
    light = parse_constraint("solid_fraction_material <= 0.5")
    assert wide.holds({"throat_diameter_m": 1e-6}) and not wide.holds({"throat_diameter_m": 0.9e-6})
    assert wide.slack({"throat_diameter_m": 1.5e-6}) == pytest.approx(0.5e-6)
    assert light.slack({"solid_fraction_material": 0.6}) == pytest.approx(-0.1)
    assert all_hold((wide, light), {"throat_diameter_m": 2e-6, "solid_fraction_material": 0.3})
    assert not all_hold((wide, light), {"throat_diameter_m": 2e-6, "solid_fraction_material": 0.7})
    with pytest.raises(InputError, match="known quantity: throat_diameter_m"):
        light.holds({"throat_diameter_m": 1e-6})
