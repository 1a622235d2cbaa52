"""Reading and writing STL triangle meshes (binary; ASCII is read too)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from porofilm.errors import InputError

_RECORD = np.dtype([("normal", "<f4", 3), ("vertices", "<f4", (3, 3)), ("attr", "<u2")])


def write_stl(path, vertices: np.ndarray, faces: np.ndarray, name: str = "porofilm") -> None:
    """Write a binary STL: ``vertices`` (v, 3) in the file's length unit, ``faces`` (f, 3) int."""
    tri = np.asarray(vertices, dtype=np.float64)[np.asarray(faces)]
    normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    norm = np.linalg.norm(normals, axis=1)
    normals[norm > 0] /= norm[norm > 0, None]
    records = np.zeros(len(tri), dtype=_RECORD)
    records["normal"] = normals
    records["vertices"] = tri
    header = name.encode("ascii", "replace")[:80].ljust(80, b" ")
    with open(path, "wb") as handle:
        handle.write(header)
        handle.write(np.uint32(len(tri)).tobytes())
        handle.write(records.tobytes())


def read_stl(path) -> np.ndarray:
    """Triangles (m, 3, 3) float64 from a binary or ASCII STL file."""
    path = Path(path)
    if not path.is_file():
        raise InputError("path", str(path), "must be an existing STL file")
    data = path.read_bytes()
    if len(data) >= 84:
        count = int(np.frombuffer(data[80:84], dtype="<u4")[0])
        if len(data) == 84 + count * _RECORD.itemsize:
            records = np.frombuffer(data[84:], dtype=_RECORD, count=count)
            return records["vertices"].astype(np.float64)
    text = data.decode("ascii", errors="replace")
    coords = [line.split()[1:4] for line in text.splitlines() if line.strip().startswith("vertex")]
    if not coords or len(coords) % 3:
        raise InputError("path", str(path), "must be a binary or ASCII STL with whole triangles")
    return np.asarray(coords, dtype=np.float64).reshape(-1, 3, 3)


def open_edge_count(triangles: np.ndarray) -> int:
    """Edges of the mesh (m, 3, 3) used by an odd number of triangles, vertices matched by
    their exact coordinates: 0 for a closed (watertight) surface."""
    tri = np.asarray(triangles, dtype=np.float64).reshape(-1, 3, 3)
    if len(tri) == 0:
        return 0
    _, vertex = np.unique(tri.reshape(-1, 3), axis=0, return_inverse=True)
    vertex = vertex.reshape(-1, 3)
    edges = np.concatenate([vertex[:, [0, 1]], vertex[:, [1, 2]], vertex[:, [2, 0]]])
    edges = np.sort(edges, axis=1)
    _, uses = np.unique(edges, axis=0, return_counts=True)
    return int(np.count_nonzero(uses % 2))
