"""Accuracy and speed of the discrete geometry on triangle meshes (vesiclekit.tri.geometry).

Run ``python benchmarks/tri_geometry.py`` (about a minute), or with ``--quick`` (levels
2-4, fewer shapes) or ``--timing`` (speed only).  Prints

1. errors of H, K, Lap_s H and the bending traction q_b = 2 (Lap_s H + 2 H (H^2 - K))
   against the analytic values, relative L2 (trapezoidal weights) and relative max
   norms, on a sphere, spheroids of aspect ratio c/a from 0.6 to 1.6 (equal volume) and
   a peanut with a saddle-shaped waist (negative K), at icosphere levels 2 to 5, for
   each estimator; the observed order of convergence from a log-log fit against the
   mean edge length; and where the worst node of q_b sits (its valence, polar angle);
2. the time of surface_geometry + bending traction at level 4 (2562 vertices) per
   method, with the ratio to a plain-numpy Meyer implementation measured in the same
   run, on 1 thread and on all threads.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
# On a machine shared with other jobs, GNU OpenMP's default spin-waiting makes every
# 2-thread prange cost milliseconds (measured 4-8 ms for an empty loop); passive waiting
# removes that.  It must be set before numba starts its threads.
os.environ.setdefault("OMP_WAIT_POLICY", "passive")

from vesiclekit.tri.geometry import (jittered_spheroid, revolution_curvatures,  # noqa: E402
                                     spheroid_curvatures, surface_geometry)
from vesiclekit.tri.mesh import (icosphere, peanut, peanut_meridian, sphere_angles,  # noqa: E402
                                 spheroid, spheroid_axes)

#: estimator name -> (method, options)
ESTIMATORS = {
    "meyer": ("meyer", {}),
    "jet-cotan": ("jet-cotan", {}),
    "jet (default: quartic, 2-ring)": ("jet", {}),
    "jet cubic/quadratic": ("jet", {"degree": 3, "laplacian_degree": 2}),
    "jet quartic/quadratic": ("jet", {"degree": 4, "laplacian_degree": 2}),
    "jet quartic, H fit on 3-ring": ("jet", {"laplacian_rings": 3}),
}


def shape(name: str, level: int):
    """Mesh and analytic H, K, lap_H, bending at its vertices for a named test shape."""
    t, _ = sphere_angles(icosphere(level).vertices)
    if name == "sphere":
        one = np.ones_like(t)
        return icosphere(level), {"H": one, "K": one, "lap_H": 0 * t, "bending": 0 * t}
    if name.startswith("spheroid"):
        aspect = float(name.split()[1])
        a, c = spheroid_axes(aspect)
        return spheroid(level, aspect), spheroid_curvatures(a, c, t)
    if name.startswith("peanut"):
        depth = float(name.split()[1])
        return peanut(level, depth), revolution_curvatures(peanut_meridian(depth), t)
    raise ValueError(name)


def errors(geom, exact: dict) -> dict:
    """Relative L2 (trapezoidal weights) and max errors of each field.

    Fields whose exact value vanishes (Lap_s H, q_b on a sphere) are measured in
    absolute terms instead.
    """
    w = geom.weights
    out = {}
    for key, val in (("H", geom.H), ("K", geom.K), ("lap_H", geom.lap_H),
                     ("bending", geom.bending())):
        ex = exact[key]
        e = val - ex
        ref2 = np.sum(ex ** 2 * w)
        scale2 = ref2 if ref2 > 1e-20 else np.sum(w)
        refmax = np.abs(ex).max() if np.abs(ex).max() > 1e-10 else 1.0
        v5 = geom.mesh.valence == 5
        out[key] = (np.sqrt(np.sum(e ** 2 * w) / scale2), np.abs(e).max() / refmax,
                    int(np.argmax(np.abs(e))), np.abs(e[v5]).max() / np.abs(e[~v5]).max())
    return out


def order(h, err) -> float:
    """Slope of log(err) against log(h) by least squares."""
    h, err = np.asarray(h), np.asarray(err)
    if np.any(err <= 0):
        return float("nan")
    return float(np.polyfit(np.log(h), np.log(err), 1)[0])


def accuracy(shapes, levels, estimators):
    print("## Errors against analytic curvatures (relative L2 / relative max)\n")
    print("Columns: one per level, 'L2 / max'; 'order' = log-log slope of the L2 error "
          "against the mean edge length (positive = converging).\n")
    rows = []
    for sname in shapes:
        meshes = [shape(sname, lv) for lv in levels]
        hs = [m.quality()["mean_edge"] for m, _ in meshes]
        for ename in estimators:
            method, opts = ESTIMATORS[ename]
            res = [errors(surface_geometry(m, method, **opts), ex) for m, ex in meshes]
            for key in ("H", "K", "lap_H", "bending"):
                l2 = [r[key][0] for r in res]
                mx = [r[key][1] for r in res]
                rows.append((sname, ename, key, l2, mx, order(hs, l2), order(hs, mx)))
            # where the worst node of the bending traction sits, at the finest level
            m, _ = meshes[-1]
            worst = res[-1]["bending"][2]
            tt, _ = sphere_angles(icosphere(levels[-1]).vertices)
            rows.append((sname, ename, "worst", int(m.valence[worst]),
                         float(np.degrees(tt[worst])), res[-1]["bending"][3], None))
    head = "| shape | estimator | field | " + " | ".join(f"level {lv}" for lv in levels) \
        + " | order L2 | order max |"
    print(head)
    print("|" + "---|" * (head.count("|") - 1))
    for r in rows:
        if r[2] == "worst":
            print(f"| {r[0]} | {r[1]} | worst q_b node (level {levels[-1]}) | valence {r[3]}, "
                  f"polar angle {r[4]:.1f} deg | max error on the valence-5 nodes / elsewhere "
                  f"= {r[5]:.2f} |" + " |" * (len(levels)))
            continue
        cells = " | ".join(f"{a:.2e} / {b:.2e}" for a, b in zip(r[3], r[4]))
        print(f"| {r[0]} | {r[1]} | {r[2]} | {cells} | {r[5]:.2f} | {r[6]:.2f} |")
    print()
    return rows


# ---------------------------------------------------------------------------- harmonics
def harmonics(levels):
    """Lap_s of f = z, x y, z^2 - 1/3 on the unit icosphere (eigenvalues -2, -6, -6)."""
    print("## Laplace-Beltrami of spherical harmonics (worst relative L2 error of three)\n")
    print("| operator | " + " | ".join(f"level {lv}" for lv in levels) + " |")
    print("|---|" + "---|" * len(levels))
    for name, method in (("jet stencil", "jet"), ("cotangent (Meyer)", "meyer")):
        cells = []
        for lv in levels:
            m = icosphere(lv)
            x = m.vertices
            g = surface_geometry(m, method)
            w = g.weights
            worst = 0.0
            for f, lam in ((x[:, 2], 2.0), (x[:, 0] * x[:, 1], 6.0), (x[:, 2] ** 2 - 1 / 3, 6.0)):
                e = g.laplace_beltrami(f) + lam * f
                worst = max(worst, np.sqrt(np.sum(e ** 2 * w) / np.sum((lam * f) ** 2 * w)))
            cells.append(f"{worst:.1e}")
        print(f"| {name} | " + " | ".join(cells) + " |")
    print()


# ---------------------------------------------------------------------------- irregular meshes
def irregular(levels, amplitudes=(0.1, 0.25), aspect=1.5):
    print(f"## Irregular meshes: spheroid {aspect} with tangential jitter\n")
    print("Relative L2 errors of H and q_b; 'min angle' is the smallest triangle angle.\n")
    print("| jitter / edge | level | min angle (deg) | Meyer H | Meyer q_b | jet-cotan q_b "
          "| jet H | jet q_b |")
    print("|---|---|---|---|---|---|---|---|")
    for amp in amplitudes:
        for lv in levels:
            m, ex = jittered_spheroid(lv, aspect, amp)
            cells = []
            for method in ("meyer", "jet-cotan", "jet"):
                e = errors(surface_geometry(m, method), ex)
                if method != "jet-cotan":
                    cells.append(f"{e['H'][0]:.1e}")
                cells.append(f"{e['bending'][0]:.1e}")
            print(f"| {amp} | {lv} | {m.quality()['min_angle_deg']:.1f} | " + " | ".join(cells)
                  + " |")
    print()


# ---------------------------------------------------------------------------- variational
def variational_traction(mesh, method, eps=1e-6):
    """q_i = -(dE/dx_i . n_i) / w_i with E = 2 sum H^2 w by central differences per vertex.

    The force of a variational scheme is the exact gradient of a discrete energy; here
    the gradient is taken numerically (6 N energy evaluations), which is slow but shows
    what such a force would converge to.  ``w`` is the vertex area of the method (mixed
    Voronoi areas for Meyer, trapezoidal weights for the jet).
    """
    x0 = mesh.vertices
    g0 = surface_geometry(mesh, method)
    area = g0.vertex_areas if method == "meyer" else g0.weights

    def energy(x):
        g = surface_geometry(mesh.with_vertices(x), method)
        a = g.vertex_areas if method == "meyer" else g.weights
        return 2.0 * np.sum(g.H ** 2 * a)

    grad = np.zeros_like(x0)
    x = x0.copy()
    for i in range(len(x0)):
        for d in range(3):
            x[i, d] = x0[i, d] + eps
            ep = energy(x)
            x[i, d] = x0[i, d] - eps
            em = energy(x)
            x[i, d] = x0[i, d]
            grad[i, d] = (ep - em) / (2 * eps)
    return -np.einsum("ij,ij->i", grad, g0.normals) / area


def variational(shapes, levels):
    print("## Variational forces: minus the gradient of the discrete energy 2 sum H^2 A\n")
    print("Relative L2 error of q_b against the analytic bending traction "
          "(gradient by central differences per vertex).\n")
    print("| shape | energy | " + " | ".join(f"level {lv}" for lv in levels) + " | order |")
    print("|---|---|" + "---|" * (len(levels) + 1))
    for sname in shapes:
        for method, lvls in (("meyer", levels), ("jet", levels[:2])):
            errs, hs = [], []
            for lv in lvls:
                m, ex = shape(sname, lv)
                q = variational_traction(m, method)
                w = surface_geometry(m, "meyer").weights
                errs.append(np.sqrt(np.sum((q - ex["bending"]) ** 2 * w)
                                    / np.sum(ex["bending"] ** 2 * w)))
                hs.append(m.quality()["mean_edge"])
            cells = [f"{e:.2e}" for e in errs] + ["-"] * (len(levels) - len(errs))
            print(f"| {sname} | {method} | " + " | ".join(cells) + f" | {order(hs, errs):.2f} |")
    print()


# ---------------------------------------------------------------------------- timing
def meyer_numpy(mesh):
    """Plain numpy Meyer operators (np.add.at scatters): the speed reference."""
    x, f = mesh.vertices, mesh.faces
    n = len(x)
    p = x[f]
    e = np.stack([p[:, 2] - p[:, 1], p[:, 0] - p[:, 2], p[:, 1] - p[:, 0]], axis=1)
    cr = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    dbl = np.linalg.norm(cr, axis=1)
    area = 0.5 * dbl
    dots = -np.einsum("mkd,mkd->mk", e[:, [2, 0, 1]], e[:, [1, 2, 0]])
    cot = dots / dbl[:, None]
    l2 = np.einsum("mkd,mkd->mk", e, e)
    vor = (l2[:, [2, 0, 1]] * cot[:, [2, 0, 1]] + l2[:, [1, 2, 0]] * cot[:, [1, 2, 0]]) / 8
    obt = dots < 0
    anyo = obt.any(1)
    mix = np.where(anyo[:, None], np.where(obt, area[:, None] / 2, area[:, None] / 4), vor)
    mixed = np.zeros(n)
    np.add.at(mixed, f, mix)
    ang = np.zeros(n)
    np.add.at(ang, f, np.arctan2(dbl[:, None], dots))
    nsum = np.zeros((n, 3))
    np.add.at(nsum, f, np.repeat(cr[:, None, :], 3, axis=1))
    nrm = nsum / np.linalg.norm(nsum, axis=1, keepdims=True)
    a, b = f[:, [1, 2, 0]].ravel(), f[:, [2, 0, 1]].ravel()
    w = cot.ravel()

    def lap(g):
        d = (g[b] - g[a]) * (w if g.ndim == 1 else w[:, None])
        out = np.zeros_like(g)
        np.add.at(out, a, d)
        np.add.at(out, b, -d)
        return out / (2 * mixed if g.ndim == 1 else 2 * mixed[:, None])

    lx = lap(x)
    H = 0.5 * np.linalg.norm(lx, axis=1) * np.sign(-np.einsum("ij,ij->i", lx, nrm))
    K = (2 * np.pi - ang) / mixed
    L = lap(H)
    return 2 * (L + 2 * H * (H * H - K))


def best_time(fn, repeat=25):
    """Best and median wall time, and best process CPU time, of ``repeat`` calls."""
    fn()
    ts, cs = [], []
    for _ in range(repeat):
        c0 = time.process_time()
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
        cs.append(time.process_time() - c0)
    return min(ts), float(np.median(ts)), min(cs)


def timing(level=4):
    import numba
    from vesiclekit.tri.geometry_kernels import face_pass
    from vesiclekit.tri.jet_kernels import apply_stencil, jet_surface
    mesh = spheroid(level, 1.5)
    mesh.ring(2)
    print(f"## Speed: geometry + bending traction, level {level} "
          f"({mesh.n_vertices} vertices), 25 calls after compilation\n")
    print("Wall time (best, median) and process CPU time (best; on one thread it does not "
          "count time the process waited for a busy core).\n")
    ref = meyer_numpy(mesh)
    assert np.allclose(ref, surface_geometry(mesh, "meyer").bending())
    nmax = numba.config.NUMBA_NUM_THREADS
    print("| estimator | threads | best (ms) | median (ms) | CPU best (ms) | best / numpy Meyer |")
    print("|---|---|---|---|---|---|")
    for nt in sorted({1, nmax}):
        numba.set_num_threads(nt)
        t_ref, m_ref, c_ref = best_time(lambda: meyer_numpy(mesh))
        print(f"| plain numpy Meyer (reference) | {nt} | {t_ref * 1e3:.2f} | {m_ref * 1e3:.2f} "
              f"| {c_ref * 1e3:.2f} | 1.00 |")
        for ename in ("meyer", "jet (default: quartic, 2-ring)", "jet cubic/quadratic",
                      "jet quartic, H fit on 3-ring"):
            method, opts = ESTIMATORS[ename]
            tb, tm, cb = best_time(lambda: surface_geometry(mesh, method, **opts).bending())
            print(f"| {ename} | {nt} | {tb * 1e3:.2f} | {tm * 1e3:.2f} | {cb * 1e3:.2f} "
                  f"| {tb / t_ref:.2f} |")
        # parts of the default
        x = mesh.vertices
        out = face_pass(x, mesh.faces, mesh.n_vertices)
        n0 = out[5] / np.linalg.norm(out[5], axis=1, keepdims=True)
        p, i = mesh.ring(2)
        every = np.arange(mesh.n_vertices, dtype=np.int64)   # fit at every vertex
        tb, _, cb = best_time(lambda: face_pass(x, mesh.faces, mesh.n_vertices))
        print(f"| - face pass (areas, cotangents, normals, volume) | {nt} | {tb * 1e3:.2f} | "
              f"| {cb * 1e3:.2f} | |")
        tb, _, cb = best_time(lambda: jet_surface(x, p, i, n0, 4, 1, True, every))
        print(f"| - quartic height fits (n, H, K, Laplacian stencil) | {nt} | {tb * 1e3:.2f} | "
              f"| {cb * 1e3:.2f} | |")
        st = jet_surface(x, p, i, n0, 4, 1, True, every)[5]
        H = jet_surface(x, p, i, n0, 4, 1, True, every)[1]
        tb, _, cb = best_time(lambda: apply_stencil(p, i, st, H))
        print(f"| - Lap_s H = stencil applied to H | {nt} | {tb * 1e3:.2f} | | {cb * 1e3:.2f} | |")
    numba.set_num_threads(nmax)
    print()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="levels 2-4, three shapes")
    ap.add_argument("--timing", action="store_true", help="speed only")
    args = ap.parse_args(argv)
    if not args.timing:
        if args.quick:
            shapes = ["spheroid 1.5", "spheroid 0.6", "peanut 0.45"]
            levels = [2, 3, 4]
        else:
            shapes = ["sphere", "spheroid 0.6", "spheroid 0.8", "spheroid 1.25",
                      "spheroid 1.5", "spheroid 1.6", "peanut 0.45"]
            levels = [2, 3, 4, 5]
        accuracy(shapes, levels, list(ESTIMATORS))
        harmonics(levels)
        irregular(levels)
        variational(["spheroid 1.5"], [2, 3] if args.quick else [2, 3, 4])
    timing()


if __name__ == "__main__":
    main()
