"""What a 3D state must pass before the run accepts it (:class:`StateChecks`, a part of
:class:`vesiclekit.tri.model.TriModel`): the resolvable film, the area strain and its jumps,
the mesh quality and an energy that cannot rise in Stokes flow."""
from __future__ import annotations

import math

import numpy as np

from vesiclekit.errors import ResolutionLimit, StepFailure
from vesiclekit.physics.energy import membrane_energy
from vesiclekit.tri.geometry_kernels import mesh_quality_kernel

#: Largest area strain a state may have: lipid membranes lyse at 2-5 %.
LYSIS_STRAIN = 0.05
#: Largest change of the area (relative to A0) and of the volume (relative to V0) in one
#: step, and the mesh quality, relative to the starting mesh's, below which a state is
#: taken as corrupted (the starting spheroid of reduced volume 0.7 has angles down to 16 deg
#: and an edge ratio of 3.8 at level 2; the sphere 54 deg and 1.18).
MAX_AREA_JUMP = 2e-3
MAX_VOLUME_JUMP = 1e-3
MIN_ANGLE_FRACTION = 0.4
MAX_EDGE_RATIO_FACTOR = 3.0
#: Largest rise of the energy (bending + tension work + gravity [+ electrostatic]) above
#: its lowest value along the run, as a fraction of the energy scale
#: :math:`8\pi + |E_b| + |W| + |E_{el}|` (units of :math:`\kappa_b`; :math:`8\pi` is the
#: bending energy of a sphere).  In Stokes flow the energy of conservative forces never
#: increases; the non-conservative part of the applied electrostatics is second order in
#: the membrane's tilt from the wall and stays far below this (paper-charged at level 2
#: rises by at most 7e-3 above its running minimum, against a scale of ~50).  The mesh
#: spike instability of a deflated vesicle raises it by 0.6 of ~200 in its first step and
#: by a factor 1000 within 0.03 t0.
MAX_ENERGY_RISE = 0.02


def _quality_and_area(mesh) -> dict:
    """:meth:`TriMesh.quality` and the flat area ``face_areas().sum()`` of ``mesh``, from one
    compiled pass (:func:`~vesiclekit.tri.geometry_kernels.mesh_quality_kernel`)."""
    amin, amax, emin, emax, esum, area = mesh_quality_kernel(mesh.vertices, mesh.faces,
                                                             mesh.edges)
    return {"min_angle_deg": amin, "max_angle_deg": amax, "edge_ratio": emax / emin,
            "min_edge": emin, "mean_edge": esum / mesh.n_edges, "area": area}


class StateChecks:
    """The checks of a 3D state and the mesh quality they read; the model provides
    ``mesh0``, ``_sync_mesh``, ``geometry``, ``film_floor``, ``terms``, ``area0``, ``resolution``,
    ``min_angle``, ``max_edge_ratio`` and the monitors ``_accepted_area``,
    ``_lowest_energy``."""

    def quality(self, y) -> dict:
        """Mesh quality of the state: minimum angle (deg), edge-length ratio max/min,
        smallest edge (R0) and node count."""
        q = self._mesh_quality(y)
        return {"min_angle_deg": q["min_angle_deg"], "edge_ratio": q["edge_ratio"],
                "min_edge": q["min_edge"], "n_nodes": self.mesh0.n_vertices}

    def _mesh_quality(self, y) -> dict:
        """:meth:`TriMesh.quality` of the state ``y`` and its flat ``area`` (the last one
        kept: the checks and the diagnostics of an accepted state both ask)."""
        return self._of_last_state("_last_quality", y, _quality_and_area)

    def _of_last_state(self, slot: str, y, compute):
        """``compute(mesh)`` on the mesh of the state ``y``, kept in ``slot`` for the last
        state asked (one state is asked for several times: by the evaluation, the volume
        correction, the checks and the diagnostics)."""
        self._sync_mesh(y)
        y = np.asarray(y)
        last = getattr(self, slot, None)
        if last is None or last[0] is not self.mesh0 or last[1].shape != y.shape \
                or not np.array_equal(last[1], y):
            value = compute(self.mesh0.with_vertices(y.reshape(-1, 3)))
            last = (self.mesh0, np.array(y, dtype=float), value)
            setattr(self, slot, last)
        return last[2]

    def check_state(self, y) -> None:
        """:class:`ResolutionLimit` when a node comes closer to the wall than
        :func:`~vesiclekit.tri.start.resolvable_gap`, and StepFailure on a corrupted state: an area strain beyond
        lysis (``LYSIS_STRAIN``), an area jump since the last state that passed
        (``MAX_AREA_JUMP``), or a collapsed mesh (smallest angle below
        ``MIN_ANGLE_FRACTION`` of the starting mesh's, edge ratio above
        ``MAX_EDGE_RATIO_FACTOR`` times its).  The run loop retries such a step with a
        smaller dt and stops the run as failed when none passes.  An energy risen above
        that of the accepted states (``MAX_ENERGY_RISE``, :meth:`_energy_check`) raises
        :class:`ResolutionLimit`: the run ends at the last accepted state.  (Non-finite
        nodes and the contact with the wall are :meth:`MembraneModel.check`'s, before
        these.)"""
        self._sync_mesh(y)
        mesh = self.mesh0.with_vertices(y.reshape(-1, 3))
        if self.terms.wall:
            z = y.reshape(-1, 3)[:, 2]
            g_min = self.film_floor(mesh)
            if z.min() < g_min:
                raise ResolutionLimit(
                    f"the membrane came within {z.min():.3g} R0 of the wall, closer than the "
                    f"{g_min:.2g} R0 the level-{self.resolution} mesh resolves (the lubrication "
                    "film under the lowest node spans less than 0.3 of an edge): the 3D run "
                    "stops at the last resolved state; use a finer resolution")
        q = self._mesh_quality(y)
        area = q["area"]
        strain = (area - self.area0) / self.area0
        if abs(strain) > LYSIS_STRAIN:
            raise StepFailure(f"3D area strain {strain:.3g} is beyond the {LYSIS_STRAIN:g} at "
                              "which a lipid membrane lyses: the state is corrupted")
        jump = 0.0 if self._accepted_area is None else (area - self._accepted_area) / self.area0
        if abs(jump) > MAX_AREA_JUMP:
            raise StepFailure(f"3D area jumped by {jump:.3g} of A0 in one step: more than "
                              f"{MAX_AREA_JUMP:g}, the state is corrupted")
        if q["min_angle_deg"] < self.min_angle or q["edge_ratio"] > self.max_edge_ratio:
            raise StepFailure(f"3D mesh collapsed: smallest angle {q['min_angle_deg']:.3g} deg "
                              f"(at least {self.min_angle:.3g}), edge ratio "
                              f"{q['edge_ratio']:.3g} (at most {self.max_edge_ratio:.3g})")
        energy = self._energy_check(y)
        self._accepted_area = area
        self._before_remesh = None   # the remeshed state passed: no way back
        self._lowest_energy = energy if self._lowest_energy is None else \
            min(self._lowest_energy, energy)

    def _energy_check(self, y) -> float:
        r"""Energy of the state ``y``; :class:`ResolutionLimit` when it has risen above the
        lowest energy of the accepted states by more than ``MAX_ENERGY_RISE`` of the
        energy scale.

        In Stokes flow :math:`dE/dt = -\int_S f\cdot\dot x\,dA \le 0`
        (:mod:`vesiclekit.physics.energy`): a rising energy is no physics but the onset of
        a numerical runaway (a node left behind by its neighbours, whose curvature and the
        tension's spurious net force on it feed each other).  A smaller step does not
        cure it, so the run ends at the last accepted state, before the runaway.
        """
        parts = membrane_energy(self.geometry(y), self.terms, self.area0)
        energy = float(parts["total"])
        if self._lowest_energy is None:
            return energy
        scale = 8.0 * math.pi + sum(abs(parts.get(k, 0.0))
                                    for k in ("bending", "tension", "electrostatic"))
        rise = energy - self._lowest_energy
        if rise > MAX_ENERGY_RISE * scale:
            sigma = float(self.terms.tension.tension(float(self._accepted_area), self.area0))
            raise ResolutionLimit(
                f"3D energy rose by {rise:.3g} kappa_b above its lowest value "
                f"{self._lowest_energy:.6g} (more than {MAX_ENERGY_RISE:g} of its scale "
                f"{scale:.3g}): in Stokes flow it cannot rise, so this is the onset of a "
                f"numerical instability of the level-{self.resolution} mesh"
                + self._energy_rise_cause(sigma))
        return energy

    def _energy_rise_cause(self, sigma: float) -> str:
        """What :meth:`_energy_check` says about the cause of an energy rise and its cure.

        Under compression a deflated shape's long, thin triangles are the cause: there
        the jet-fitted curvature is not consistent with the mesh (along the growing mode
        its bending force does not do the work the discrete bending energy changes by),
        so a mesh mode grows that the compressive tension drives (at zero tension it
        does not); the cotangent operators are consistent there, and a finer mesh of the
        same layout does not help."""
        if sigma >= 0:
            return (" (a node running ahead of its neighbours, fed by the tension); the 3D "
                    "run stops at the last state before it. Use a finer resolution or, for "
                    "an axisymmetric scene, the axisymmetric solver")
        cure = ('The cotangent operators ([solver.3d] geometry_method = "meyer") are '
                "consistent there and follow the shape further; a finer mesh has not been "
                "seen to help" if self.geometry_method == "jet-cotan" else
                "A finer mesh has not been seen to help")
        return (f" under compression (tension {sigma:.3g} kappa_b/R0^2): on the long, thin "
                f"triangles of a deflated shape the {self.geometry_method} curvature is not "
                "consistent with the mesh, and the compression drives the mesh mode this "
                "lets grow; the 3D run stops at the last state before it. " + cure +
                "; for an axisymmetric scene use the axisymmetric solver")
