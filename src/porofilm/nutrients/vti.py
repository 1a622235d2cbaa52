"""Write cell fields on the nutrient grid as a VTK ImageData file (.vti) for ParaView."""

from __future__ import annotations

import base64
from pathlib import Path

import numpy as np

_VTK_TYPES = {np.dtype(np.float64): "Float64", np.dtype(np.float32): "Float32",
              np.dtype(np.uint8): "UInt8", np.dtype(np.int32): "Int32"}


def write_image_data(path: str | Path, spacing_m: float, cell_arrays: dict[str, np.ndarray]) -> Path:
    """Write ``cell_arrays`` (name -> (nx, ny, nz) array, axis 0 = x) as VTK XML ImageData.

    Cells span [i h, (i+1) h] from the origin (0, 0, 0); values are stored as CellData in
    VTK's x-fastest order, base64-encoded binary with a UInt64 size header. Returns the path.
    """
    path = Path(path)
    shapes = {a.shape for a in cell_arrays.values()}
    if len(shapes) != 1:
        raise ValueError(f"all cell arrays must share one shape, got {sorted(shapes)}")
    nx, ny, nz = shapes.pop()
    pieces = []
    for name, values in cell_arrays.items():
        values = np.asarray(values)
        if values.dtype == np.bool_:
            values = values.astype(np.uint8)
        vtk_type = _VTK_TYPES[values.dtype]
        raw = np.ascontiguousarray(values.transpose(2, 1, 0)).astype(values.dtype.newbyteorder("<")).tobytes()
        header = np.array([len(raw)], dtype="<u8").tobytes()
        encoded = base64.b64encode(header + raw).decode("ascii")
        pieces.append(
            f'        <DataArray type="{vtk_type}" Name="{name}" format="binary">\n'
            f"          {encoded}\n        </DataArray>\n"
        )
    h = repr(float(spacing_m))
    extent = f"0 {nx} 0 {ny} 0 {nz}"
    text = (
        '<?xml version="1.0"?>\n'
        '<VTKFile type="ImageData" version="1.0" byte_order="LittleEndian" header_type="UInt64">\n'
        f'  <ImageData WholeExtent="{extent}" Origin="0 0 0" Spacing="{h} {h} {h}">\n'
        f'    <Piece Extent="{extent}">\n'
        "      <PointData>\n      </PointData>\n"
        f'      <CellData Scalars="{next(iter(cell_arrays))}">\n'
        + "".join(pieces)
        + "      </CellData>\n    </Piece>\n  </ImageData>\n</VTKFile>\n"
    )
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path
