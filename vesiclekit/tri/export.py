"""Write triangle meshes to files that common 3D viewers open (ParaView, MeshLab, Blender).

Two formats, both written by this module: PLY (Stanford polygon format, ASCII or
binary little-endian, with optional per-vertex scalar fields such as H or the
bending traction, which ParaView and MeshLab colour by) and Wavefront OBJ
(positions and faces only, 1-based indices).
"""
from __future__ import annotations

import numpy as np

from vesiclekit.errors import ParameterError

__all__ = ["write_ply", "write_obj", "read_ply"]


def _vertex_fields(mesh, vertex_data):
    fields = {}
    for name, values in (vertex_data or {}).items():
        a = np.asarray(values, dtype=np.float64)
        if a.shape != (mesh.n_vertices,):
            raise ParameterError(f"vertex_data[{name!r}] has shape {a.shape}: must be "
                                 f"({mesh.n_vertices},), one value per vertex")
        if not str(name).isidentifier():
            raise ParameterError(f"vertex_data key {name!r} must be a plain identifier")
        fields[str(name)] = a
    return fields


def write_ply(path, mesh, vertex_data: dict | None = None, binary: bool = False) -> None:
    """Write ``mesh`` as a PLY file.

    Parameters
    ----------
    path : str or Path
        Output file.
    mesh : TriMesh
    vertex_data : dict of str -> (N,) array, optional
        Extra per-vertex scalar properties (stored as doubles), e.g. ``{"H": geom.H}``.
    binary : bool
        Binary little-endian instead of ASCII.
    """
    fields = _vertex_fields(mesh, vertex_data)
    fmt = "binary_little_endian" if binary else "ascii"
    head = ["ply", f"format {fmt} 1.0", "comment written by vesiclekit",
            f"element vertex {mesh.n_vertices}",
            "property double x", "property double y", "property double z"]
    head += [f"property double {name}" for name in fields]
    head += [f"element face {mesh.n_faces}", "property list uchar int vertex_indices",
             "end_header"]
    cols = np.column_stack([mesh.vertices] + [fields[k] for k in fields])
    with open(path, "wb") as fh:
        fh.write(("\n".join(head) + "\n").encode("ascii"))
        if binary:
            fh.write(cols.astype("<f8").tobytes())
            rec = np.zeros(mesh.n_faces, dtype=[("n", "u1"), ("i", "<i4", (3,))])
            rec["n"] = 3
            rec["i"] = mesh.faces
            fh.write(rec.tobytes())
        else:
            np.savetxt(fh, cols, fmt="%.17g")
            np.savetxt(fh, np.column_stack([np.full(mesh.n_faces, 3), mesh.faces]),
                       fmt="%d")


def write_obj(path, mesh) -> None:
    """Write ``mesh`` as a Wavefront OBJ file (``v x y z`` lines, then 1-based ``f`` lines)."""
    with open(path, "w") as fh:
        fh.write("# written by vesiclekit\n")
        np.savetxt(fh, mesh.vertices, fmt="v %.17g %.17g %.17g")
        np.savetxt(fh, mesh.faces + 1, fmt="f %d %d %d")


def read_ply(path):
    """Read back an ASCII or binary PLY written by :func:`write_ply`.

    Returns
    -------
    mesh : TriMesh
    vertex_data : dict of str -> (N,) array
    """
    from vesiclekit.tri.mesh import TriMesh
    with open(path, "rb") as fh:
        data = fh.read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode("ascii").splitlines()
    binary = any(h.startswith("format binary_little_endian") for h in header)
    nv = nf = 0
    props = []
    element = None
    for h in header:
        w = h.split()
        if w[:1] == ["element"]:
            element = w[1]
            if element == "vertex":
                nv = int(w[2])
            elif element == "face":
                nf = int(w[2])
        elif w[:1] == ["property"] and element == "vertex":
            props.append(w[-1])
    body = data[end:]
    nprop = len(props)
    if binary:
        cols = np.frombuffer(body[:nv * nprop * 8], dtype="<f8").reshape(nv, nprop)
        rec = np.frombuffer(body[nv * nprop * 8:], dtype=[("n", "u1"), ("i", "<i4", (3,))],
                            count=nf)
        faces = rec["i"].astype(np.int64)
    else:
        lines = body.decode("ascii").split("\n")
        cols = np.array([ln.split() for ln in lines[:nv]], dtype=float).reshape(nv, nprop)
        faces = np.array([ln.split()[1:4] for ln in lines[nv:nv + nf]], dtype=np.int64)
    mesh = TriMesh(cols[:, :3], faces)
    extra = {name: cols[:, k].copy() for k, name in enumerate(props) if k >= 3}
    return mesh, extra
