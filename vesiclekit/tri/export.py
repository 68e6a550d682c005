"""Write triangle meshes to files that common 3D viewers open (ParaView, MeshLab, Blender).

Three formats, all written by this module: PLY (Stanford polygon format, ASCII or
binary little-endian, with optional per-vertex scalar fields such as H or the
bending traction, which ParaView and MeshLab colour by), Wavefront OBJ
(positions and faces only, 1-based indices) and legacy VTK (``.vtk``, an unstructured
grid of triangles, which ParaView and meshio read, with per-vertex scalars).
:func:`write_run_meshes` writes the membrane of a 3D run at each saved time as ``.vtk``
files, a ParaView collection (``.pvd``, the time series) and a table of mesh statistics
(node count, smallest angle, smallest edge)::

    python -m vesiclekit.tri.export RUN_DIR      # -> RUN_DIR/meshes/
"""
from __future__ import annotations

import numpy as np

from vesiclekit.errors import ParameterError

__all__ = ["write_ply", "write_obj", "read_ply", "write_vtk", "write_run_meshes"]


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


def write_vtk(path, mesh, vertex_data: dict | None = None, title: str = "vesiclekit membrane"):
    """Write ``mesh`` as a legacy ASCII VTK file: an unstructured grid of triangles
    (``POINTS``, ``CELLS``, ``CELL_TYPES`` 5) with ``POINT_DATA`` scalars, which ParaView,
    VisIt and meshio read."""
    fields = _vertex_fields(mesh, vertex_data)
    with open(path, "w") as fh:
        fh.write(f"# vtk DataFile Version 3.0\n{title}\nASCII\nDATASET UNSTRUCTURED_GRID\n")
        fh.write(f"POINTS {mesh.n_vertices} double\n")
        np.savetxt(fh, mesh.vertices, fmt="%.17g")
        fh.write(f"CELLS {mesh.n_faces} {4 * mesh.n_faces}\n")
        np.savetxt(fh, np.column_stack([np.full(mesh.n_faces, 3), mesh.faces]), fmt="%d")
        fh.write(f"CELL_TYPES {mesh.n_faces}\n")      # 5: VTK_TRIANGLE
        np.savetxt(fh, np.full(mesh.n_faces, 5), fmt="%d")
        if fields:
            fh.write(f"POINT_DATA {mesh.n_vertices}\n")
            for name, a in fields.items():
                fh.write(f"SCALARS {name} double 1\nLOOKUP_TABLE default\n")
                np.savetxt(fh, a, fmt="%.17g")


def shape_faces(traj) -> list:
    """The faces of each saved shape of a 3D trajectory.

    A run that remeshes with a new node count saves every mesh it used
    (``mesh_faces``, ``mesh_offsets``, in order); a shape belongs to the first mesh,
    from that of the shape before, whose node count it has.  Without them every shape
    has the run's ``faces``."""
    faces = np.asarray(traj.extra["faces"], dtype=np.int64)
    if "mesh_faces" not in traj.extra or "mesh_offsets" not in traj.extra:
        return [faces] * len(traj.shape_times)
    f = np.asarray(traj.extra["mesh_faces"], dtype=np.int64)
    o = np.asarray(traj.extra["mesh_offsets"], dtype=np.int64)
    history = [f[o[k]:o[k + 1]] for k in range(len(o) - 1)]
    out, v = [], 0
    for n in traj.shape_sizes:
        while v < len(history) and int(history[v].max()) + 1 != int(n):
            v += 1
        if v == len(history):
            raise ParameterError(f"a saved shape of {int(n)} nodes fits none of the run's "
                                 "meshes: the trajectory is damaged")
        out.append(history[v])
    return out


def write_run_meshes(run, out=None) -> list:
    """The membrane of a 3D run at its saved times, for ParaView or meshio.

    Parameters
    ----------
    run : path
        A run folder (holding ``trajectory.npz``) or the trajectory file itself.
    out : path, optional
        Folder for the files (default ``meshes/`` beside the trajectory).

    Writes ``mesh_0000.vtk``, ... (vertices, faces, and the height above the wall as a
    scalar), ``membrane.pvd`` (the collection, with the times) and
    ``mesh_statistics.csv`` (time, node count, smallest angle, smallest and largest edge,
    edge ratio).  Returns the statistics, one dict per saved time.

    Raises
    ------
    ValueError
        The trajectory holds no 3D mesh (no ``faces``).
    """
    from pathlib import Path

    from vesiclekit.dynamics.trajectory import Trajectory
    from vesiclekit.tri.mesh import TriMesh
    run = Path(run)
    path = run / "trajectory.npz" if run.is_dir() else run
    traj = Trajectory.load(path)
    if "faces" not in traj.extra:
        raise ParameterError(f"{path} holds no 3D mesh (no faces): write_run_meshes needs "
                             "a run of the 3D solver")
    meshes = shape_faces(traj)
    out = Path(out) if out is not None else path.parent / "meshes"
    out.mkdir(parents=True, exist_ok=True)
    shapes, times, sizes = traj.shapes, traj.shape_times, traj.shape_sizes
    stats, entries = [], []
    for k, (t, x) in enumerate(zip(times, shapes)):
        x = x[:sizes[k]]
        mesh = TriMesh(x, meshes[k])
        q = mesh.quality()
        name = f"mesh_{k:04d}.vtk"
        write_vtk(out / name, mesh, {"height": x[:, 2]}, title=f"vesiclekit membrane t = {t:.9g}")
        stats.append({"t": float(t), "n_nodes": mesh.n_vertices,
                      "min_angle_deg": q["min_angle_deg"], "min_edge": q["min_edge"],
                      "max_edge": float(mesh.edge_lengths().max()),
                      "edge_ratio": q["edge_ratio"]})
        entries.append(f'    <DataSet timestep="{t:.9g}" group="" part="0" file="{name}"/>')
    (out / "membrane.pvd").write_text(
        '<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n  <Collection>\n'
        + "\n".join(entries) + "\n  </Collection>\n</VTKFile>\n")
    keys = ["t", "n_nodes", "min_angle_deg", "min_edge", "max_edge", "edge_ratio"]
    with open(out / "mesh_statistics.csv", "w") as fh:
        fh.write(",".join(keys) + "\n")
        for row in stats:
            fh.write(",".join(f"{row[k]:.9g}" for k in keys) + "\n")
    return stats


def _main(argv=None) -> int:
    import argparse
    import sys
    ap = argparse.ArgumentParser(prog="python -m vesiclekit.tri.export",
                                 description="write the membrane of a 3D run at its saved "
                                             "times as VTK files (ParaView, meshio)")
    ap.add_argument("run", help="run folder or trajectory.npz")
    ap.add_argument("--out", default=None, help="output folder (default RUN/meshes)")
    a = ap.parse_args(argv)
    try:
        stats = write_run_meshes(a.run, a.out)
    except (ValueError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    last = stats[-1] if stats else {}
    print(f"{len(stats)} meshes written; last: " + ", ".join(f"{k} {v:.6g}"
                                                                for k, v in last.items()))
    return 0


if __name__ == "__main__":
    raise SystemExit(_main())
