import numpy as np
import pytest

from porofilm.errors import InputError
from porofilm.optimize.space import DesignSpace, FloatParam, IntParam, family_space


def test_unit_round_trip_and_integer_grid():
    space = DesignSpace((IntParam("n_unit", 1, 15), FloatParam("d_bar", 0.1, 0.9)))
    design = {"n_unit": 7, "d_bar": 0.3}
    u = space.to_unit(design)
    np.testing.assert_allclose(u, [6 / 14, 0.25])
    back = space.from_unit(u)
    assert back["n_unit"] == 7 and back["d_bar"] == pytest.approx(0.3)
    grid = space.integer_grid_unit()
    assert grid.shape == (15, 1)
    assert [space.params[0].from_unit(g) for g in grid[:, 0]] == list(range(1, 16))


def test_uniform_draws_give_every_integer_equally_often():
    p = IntParam("n_unit", 1, 15)
    u = (np.arange(15000) + 0.5) / 15000
    counts = np.bincount([p.from_uniform(x) for x in u], minlength=16)[1:]
    assert counts.min() == counts.max() == 1000


def test_family_spaces_follow_the_spec():
    assert family_space("membrane").params[1] == FloatParam("d_bar", 0.1, 0.9)
    assert family_space("lattice").params[1] == FloatParam("d_bar", 0.1, 0.5)
    assert family_space("spheres").params[1] == FloatParam("d_bar", 0.5, 1.2)
    assert family_space("spheres").params[0] == IntParam("n_unit", 1, 15)
    with pytest.raises(InputError, match="family"):
        family_space("foam")


@pytest.mark.parametrize(
    "make",
    [
        lambda: IntParam("n", 3, 2),
        lambda: FloatParam("x", 1.0, 1.0),
        lambda: DesignSpace((FloatParam("x", 0, 1), FloatParam("x", 0, 2))),
        lambda: DesignSpace(()),
        lambda: family_space("membrane").check({"n_unit": 16, "d_bar": 0.5}),
        lambda: family_space("membrane").check({"n_unit": 2.5, "d_bar": 0.5}),
        lambda: family_space("membrane").check({"n_unit": 2}),
    ],
)
def test_bad_spaces_and_designs_raise_input_error(make):
    with pytest.raises(InputError):
        make()
