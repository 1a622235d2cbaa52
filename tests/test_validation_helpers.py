import pytest

from porofilm.errors import InputError
from porofilm.params import MonodParams
from porofilm.validation import check_int_range, check_positive, check_range


def test_positive_rejects_zero_and_names_field():
    with pytest.raises(InputError, match=r"box\.lx_m = 0 is invalid: must be a finite number > 0 m"):
        check_positive("box.lx_m", 0, "m")


def test_range_and_int_range():
    assert check_range("d_bar", 0.5, 0.1, 0.9) == 0.5
    with pytest.raises(InputError, match=r"\[0\.1, 0\.9\]"):
        check_range("d_bar", 0.95, 0.1, 0.9)
    with pytest.raises(InputError, match="integer"):
        check_int_range("n_unit", 2.5, 1, 15)
    with pytest.raises(InputError, match="integer"):
        check_int_range("n_unit", True, 1, 15)


def test_monod_yields_must_leave_room_for_respiration():
    with pytest.raises(InputError, match="growth.yield_eps"):
        MonodParams(yield_het=0.9, yield_eps=0.2)
    params = MonodParams()
    assert params.oxygen_per_growth == pytest.approx((1 - 0.61 - 0.18) / 0.61)
