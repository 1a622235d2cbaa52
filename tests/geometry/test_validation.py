"""Bad designs are refused with messages naming the field and the range."""

from __future__ import annotations

import pytest

from porofilm.errors import InputError
from porofilm.geometry import Lattice, make_scaffold


@pytest.mark.parametrize("n_unit", [0, 16, 2.5, True, "3"])
def test_n_unit_must_be_an_integer_1_to_15(n_unit):
    with pytest.raises(InputError) as err:
        make_scaffold("membrane", n_unit, 0.5)
    assert err.value.field == "n_unit"
    assert "[1, 15]" in str(err.value)


@pytest.mark.parametrize(("family", "d_bar", "allowed"),
                         [("membrane", 0.95, "[0.1, 0.9]"), ("lattice", 0.6, "[0.1, 0.5]"),
                          ("spheres", 0.4, "[0.5, 1.2]"), ("spheres", float("nan"), "[0.5, 1.2]")])
def test_d_bar_inside_the_family_range(family, d_bar, allowed):
    with pytest.raises(InputError) as err:
        make_scaffold(family, 3, d_bar)
    assert err.value.field == "d_bar"
    assert allowed in str(err.value)


def test_unknown_family_and_bad_boxes():
    with pytest.raises(InputError, match="family"):
        make_scaffold("foam", 3, 0.5)
    with pytest.raises(InputError, match="square"):
        make_scaffold("lattice", 3, 0.3, box_m=(50e-6, 40e-6, 50e-6))
    with pytest.raises(InputError, match="material_z_m"):
        make_scaffold("lattice", 3, 0.3, material_z_m=(30e-6, 20e-6))


def test_scaffolds_are_immutable_and_describe_themselves():
    sc = Lattice(3, 0.3)
    with pytest.raises(AttributeError):
        sc.n_unit = 4
    info = sc.describe()
    assert info["family"] == "lattice" and info["n_unit"] == 3
    assert info["a_m"] == pytest.approx(50e-6 / 3)
    assert info["channel_half_width_m"] == pytest.approx(0.15 * 50e-6 / 3)
    assert sc == make_scaffold("lattice", 3, 0.3)
