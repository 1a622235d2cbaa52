"""Particles as a VTK XML PolyData file (.vtp) that ParaView opens directly.

Binary inline data, base64-encoded with a 32-bit byte-count header per array, as the VTK XML
format specifies ("VTK File Formats", Kitware, section on XML formats).
"""

from __future__ import annotations

import base64
from collections.abc import Mapping
from pathlib import Path

import numpy as np

_VTK_TYPES = {
    np.dtype(np.float64): "Float64",
    np.dtype(np.float32): "Float32",
    np.dtype(np.int64): "Int64",
    np.dtype(np.int32): "Int32",
    np.dtype(np.int8): "Int8",
    np.dtype(np.uint8): "UInt8",
}


def _encode(array: np.ndarray) -> str:
    raw = np.ascontiguousarray(array).tobytes()
    header = np.array([len(raw)], dtype=np.uint32).tobytes()
    return base64.b64encode(header + raw).decode("ascii")


def write_vtp(path: Path, points_m: np.ndarray, point_data: Mapping[str, np.ndarray]) -> None:
    """Write points (n, 3) in m with per-point arrays (n,) or (n, k) as vertices of a PolyData."""
    points = np.asarray(points_m, dtype=np.float64).reshape(-1, 3)
    n = points.shape[0]
    connectivity = np.arange(n, dtype=np.int64)
    offsets = np.arange(1, n + 1, dtype=np.int64)
    arrays = []
    for name, values in point_data.items():
        values = np.asarray(values)
        if values.dtype == np.bool_:
            values = values.astype(np.uint8)
        components = 1 if values.ndim == 1 else values.shape[1]
        arrays.append(
            f'<DataArray type="{_VTK_TYPES[values.dtype]}" Name="{name}" NumberOfComponents="{components}" '
            f'format="binary">{_encode(values)}</DataArray>'
        )
    text = (
        '<?xml version="1.0"?>\n'
        '<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" header_type="UInt32">\n'
        f'<PolyData><Piece NumberOfPoints="{n}" NumberOfVerts="{n}" NumberOfLines="0" '
        'NumberOfStrips="0" NumberOfPolys="0">\n'
        f'<PointData>{"".join(arrays)}</PointData>\n'
        f'<Points><DataArray type="Float64" NumberOfComponents="3" format="binary">{_encode(points)}</DataArray></Points>\n'
        f'<Verts><DataArray type="Int64" Name="connectivity" format="binary">{_encode(connectivity)}</DataArray>'
        f'<DataArray type="Int64" Name="offsets" format="binary">{_encode(offsets)}</DataArray></Verts>\n'
        "</Piece></PolyData>\n</VTKFile>\n"
    )
    Path(path).write_text(text)
