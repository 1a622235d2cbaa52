"""The scaffold family registry: what an entry accepts, and that every layer reads it."""

import dataclasses

import pytest

from porofilm.errors import InputError
from porofilm.families import (
    CODE_GRID,
    ScaffoldFamily,
    d_bar_help,
    family,
    family_names,
    register_family,
)
from porofilm.scenario import ScaffoldSpec


def test_the_paper_families_are_registered_with_their_ranges():
    assert family_names()[:3] == ("membrane", "lattice", "spheres")
    assert [family(n).d_bar_range for n in ("membrane", "lattice", "spheres")] == [(0.1, 0.9), (0.1, 0.5), (0.5, 1.2)]
    assert all(family(n).n_unit_range == (1, 15) for n in ("membrane", "lattice", "spheres"))
    assert "membrane 0.1..0.9 (hole diameter / unit cell)" in d_bar_help()


@pytest.mark.parametrize("name", ["membrane", "lattice", "spheres"])
def test_a_built_scaffold_uses_its_entry(name):
    entry = family(name)
    low, high = entry.d_bar_range
    scaffold = entry.build(3, 0.5 * (low + high), box_m=(50e-6,) * 3, material_z_m=(12.5e-6, 37.5e-6))
    assert isinstance(scaffold, entry.load_class())
    assert scaffold.kernel_spec().code == entry.kernel_code
    with pytest.raises(InputError, match=rf"d_bar .*\[{low:g}, {high:g}\]"):
        entry.build(3, high + 0.01, box_m=(50e-6,) * 3, material_z_m=(12.5e-6, 37.5e-6))


def test_bad_entries_and_a_second_entry_under_a_name_are_refused():
    good = dict(name="slab", scaffold_class=object, kernel_code=CODE_GRID, d_bar_range=(0.1, 0.5),
                d_bar_meaning="width", default_scenario="quick")
    for change, field in (({"name": "none"}, "family.name"), ({"name": "a b"}, "family.name"),
                          ({"kernel_code": 9}, "slab.kernel_code"), ({"d_bar_range": (0.5, 0.1)}, "slab.d_bar_range"),
                          ({"n_unit_range": (4, 2)}, "slab.n_unit_range")):
        with pytest.raises(InputError, match=field):
            ScaffoldFamily(**{**good, **change})
    with pytest.raises(InputError, match="already registered"):
        register_family(dataclasses.replace(family("membrane"), d_bar_range=(0.1, 0.8)))
    assert register_family(family("membrane")) is family("membrane")


def test_a_scenario_names_a_registered_family_with_a_design_in_its_ranges():
    with pytest.raises(InputError, match="scaffold.family .*membrane, lattice, spheres"):
        ScaffoldSpec(family="foam")
    with pytest.raises(InputError, match=r"scaffold.d_bar .*\[0.1, 0.5\]"):
        ScaffoldSpec(family="lattice", n_unit=3, d_bar=0.8)
    with pytest.raises(InputError, match="scaffold.n_unit"):
        ScaffoldSpec(family="spheres", n_unit=16, d_bar=0.8)
    assert ScaffoldSpec(family="file", file="x.npy").family == "file"
