"""Triangle meshes of URDF ``<mesh>`` visuals: STL (binary or ASCII) and Wavefront OBJ.

A small reader, so that the animation needs no mesh library: it returns vertices [m, in the
mesh file's own units times the URDF ``scale``] and triangle indices, which the page turns into a
three.js ``BufferGeometry``. Polygons of more than three vertices (OBJ) are fanned into
triangles. Other formats (COLLADA .dae) are refused with a one-line error: convert them.
"""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np

from reactionless.errors import ReactionlessError

__all__ = ["MeshError", "read_mesh"]


class MeshError(ReactionlessError):
    """A mesh file cannot be read."""


def _stl(data: bytes) -> tuple[np.ndarray, np.ndarray]:
    if len(data) >= 84:
        (n,) = struct.unpack_from("<I", data, 80)
        if 84 + 50 * n == len(data):  # binary: 80-byte header, count, 50 bytes per facet
            rec = np.frombuffer(data, dtype=np.uint8, count=50 * n, offset=84).reshape(n, 50)
            tri = rec[:, 12:48].copy().view("<f4").reshape(n * 3, 3).astype(float)
            return tri, np.arange(3 * n).reshape(n, 3)
    text = data.decode("ascii", errors="replace")
    pts = [line.split()[1:4] for line in text.splitlines() if line.strip().startswith("vertex")]
    if not pts or len(pts) % 3:
        raise MeshError("not a binary or ASCII STL file")
    v = np.array(pts, dtype=float)
    return v, np.arange(len(v)).reshape(-1, 3)


def _obj(data: bytes) -> tuple[np.ndarray, np.ndarray]:
    verts: list[list[float]] = []
    faces: list[list[int]] = []
    for line in data.decode("utf-8", errors="replace").splitlines():
        parts = line.split()
        if not parts:
            continue
        if parts[0] == "v":
            verts.append([float(x) for x in parts[1:4]])
        elif parts[0] == "f":
            idx = [int(p.split("/")[0]) for p in parts[1:]]
            idx = [i - 1 if i > 0 else len(verts) + i for i in idx]  # 1-based or relative
            faces += [[idx[0], idx[k], idx[k + 1]] for k in range(1, len(idx) - 1)]
    if not verts or not faces:
        raise MeshError("no vertices or faces in the OBJ file")
    return np.array(verts, dtype=float), np.array(faces, dtype=int)


def read_mesh(path: str | Path, scale=(1.0, 1.0, 1.0)) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (k, 3) and triangles (t, 3) of a mesh file, vertices multiplied by ``scale``."""
    p = Path(path)
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise MeshError(f"cannot read mesh {str(p)!r}: {exc.strerror or exc}") from exc
    suffix = p.suffix.lower()
    try:
        if suffix == ".stl":
            v, f = _stl(data)
        elif suffix == ".obj":
            v, f = _obj(data)
        else:
            raise MeshError(f"{p.name}: only STL and OBJ meshes are read; convert it to STL")
    except (ValueError, IndexError) as exc:
        raise MeshError(f"{p.name}: {exc}") from exc
    if f.size and (f.min() < 0 or f.max() >= len(v)):
        raise MeshError(f"{p.name}: a face refers to a missing vertex")
    return v * np.asarray(scale, float), f
