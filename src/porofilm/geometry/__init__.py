"""Scaffold geometry: exact signed distance functions, metrics, voxel and mesh scaffolds, export."""

from porofilm.geometry.base import NO_SCAFFOLD, Scaffold, ScaffoldKernelSpec, ScaffoldMetrics
from porofilm.geometry.custom import GridScaffold, MeshScaffold, VoxelScaffold
from porofilm.geometry.export import export_stl, export_vtk
from porofilm.geometry.families import Lattice, Membrane, Spherepacking, make_scaffold

__all__ = [
    "GridScaffold",
    "MeshScaffold",
    "VoxelScaffold",
    "export_stl",
    "export_vtk",
    "NO_SCAFFOLD",
    "Lattice",
    "Membrane",
    "Scaffold",
    "ScaffoldKernelSpec",
    "ScaffoldMetrics",
    "Spherepacking",
    "make_scaffold",
]
