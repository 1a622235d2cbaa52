"""Interface pieces shared by every mode: validation, fixed fields, checkpoints, VTK."""

import numpy as np
import pytest

from porofilm.errors import InputError
from porofilm.nutrients import NutrientGrid, NutrientParams, make_nutrient_field
from porofilm.params import MonodParams


def test_params_reject_bad_values_naming_the_field():
    with pytest.raises(InputError, match="nutrients.mode"):
        NutrientParams(mode="jacobi")
    with pytest.raises(InputError, match="nutrients.diffusion_oxygen_m2_s"):
        NutrientParams(diffusion_oxygen_m2_s=-1.0)
    with pytest.raises(InputError, match="nutrients.max_iterations"):
        NutrientParams(max_iterations=0)
    with pytest.raises(InputError, match="nutrients.grid.spacing_m"):
        NutrientGrid((4, 4, 4), 0.0)


def test_solid_mask_must_match_the_grid():
    grid = NutrientGrid((4, 4, 4), 1e-6)
    with pytest.raises(InputError, match="nutrients.solid"):
        make_nutrient_field(NutrientParams(), grid, MonodParams(), np.zeros((4, 4, 3), bool))


def test_linear_and_uniform_fields_are_fixed_and_report_implied_uptake():
    grid = NutrientGrid((2, 2, 10), 5e-6)
    monod = MonodParams()
    het = np.full(grid.shape, 10.0)
    linear = make_nutrient_field(NutrientParams(mode="linear", linear_bottom_ratio=0.2), grid, monod)
    z = (np.arange(10) + 0.5) / 10
    np.testing.assert_allclose(linear.substrate[1, 1], 1e-4 * (0.2 + 0.8 * z))
    before = linear.substrate.copy()
    report = linear.update(het, het > 0)
    np.testing.assert_array_equal(linear.substrate, before)
    s = linear.substrate
    expected = (monod.mu_max_per_s * s / (monod.ks_substrate_kg_m3 + s) * het).sum() / monod.yield_het
    assert report.substrate_consumption_kg_s == pytest.approx(expected * grid.cell_volume_m3, rel=1e-12)
    uniform = make_nutrient_field(NutrientParams(mode="uniform"), grid, monod)
    assert uniform.update(het, het > 0).mean_substrate == pytest.approx(1e-4)


@pytest.mark.parametrize("mode", ["nufeb", "steady"])
def test_restore_resumes_the_run(mode):
    grid = NutrientGrid((5, 5, 8), 50e-6 / 8)
    rng = np.random.default_rng(11)
    het = np.zeros(grid.shape)
    het[:, :, :3] = 30 * rng.random((5, 5, 3))
    params = NutrientParams(mode=mode)
    field = make_nutrient_field(params, grid, MonodParams())
    field.update(het, het > 0)
    saved = field.state()
    field.update(1.1 * het, het > 0)
    resumed = make_nutrient_field(params, grid, MonodParams())
    resumed.restore(saved)
    resumed.update(1.1 * het, het > 0)
    for name, values in field.state().items():  # the solvers keep no state besides the fields
        np.testing.assert_array_equal(resumed.state()[name], values)


def test_vtk_image_holds_both_fields_in_vtk_order(tmp_path):
    vtk = pytest.importorskip("vtk")
    from vtk.util.numpy_support import vtk_to_numpy

    grid = NutrientGrid((3, 4, 5), 2e-6)
    solid = np.zeros(grid.shape, bool)
    solid[1, 2, 3] = True
    field = make_nutrient_field(NutrientParams(mode="linear"), grid, MonodParams(), solid)
    field.oxygen[...] = np.arange(60.0).reshape(grid.shape)
    path = field.write_vtk(tmp_path / "nutrients.vti")
    reader = vtk.vtkXMLImageDataReader()
    reader.SetFileName(str(path))
    reader.Update()
    image = reader.GetOutput()
    assert image.GetDimensions() == (4, 5, 6)
    assert image.GetSpacing() == pytest.approx((2e-6,) * 3)
    cells = image.GetCellData()
    oxygen = vtk_to_numpy(cells.GetArray("oxygen")).reshape(5, 4, 3).transpose(2, 1, 0)
    np.testing.assert_array_equal(oxygen, field.oxygen)
    substrate = vtk_to_numpy(cells.GetArray("substrate")).reshape(5, 4, 3).transpose(2, 1, 0)
    np.testing.assert_array_equal(substrate, field.substrate)
    mask = vtk_to_numpy(cells.GetArray("solid")).reshape(5, 4, 3).transpose(2, 1, 0)
    np.testing.assert_array_equal(mask.astype(bool), solid)
    # the cell holding point (x, y, z) is floor(x / h): VTK agrees
    assert image.ComputeCellId([1, 2, 3]) == 1 + 3 * 2 + 12 * 3
