r"""Where the meridian's nodes go: the clustering toward the film and the layer at the
wall, the redistribution that puts the nodes there, and the test of a resolved curve.

:class:`NodeClustering` holds these methods of :class:`vesiclekit.axi.model.AxiModel`
(which sets the ladder, margin and cluster attributes they read in its constructor);
:func:`minimum_resolution` is the registry's resolution floor of the axisymmetric solver.
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError, StepFailure
from .meridian import Meridian, RedistributionError
from .redistribute import VOLUME_MOVE_SHARE, conserve_area_volume, height_weight

#: fewest nodes for a settled shape (a flattened bottom, the spectral tail small)
MIN_RESOLVED = 17
#: largest interpolation error (R0) of the meridian between its nodes, anywhere: a curve
#: this far from its interpolant is not resolved, whatever the gap
MAX_RESOLUTION_ERROR = 1e-2
#: a redistribution is a real one when some node moves by more than this many local
#: spacings (in arclength); below it the nodes stay (:meth:`NodeClustering._fits`)
SAME_NODES_SPACINGS = 0.3
#: nodes this close (in local spacings) to the wanted arclengths fit without the
#: redistributed meridian being built (:meth:`NodeClustering.fits_plainly`)
PLAIN_FIT_SPACINGS = 0.1
#: share of ``resolution_margin`` (of the smallest node height) within which a
#: redistribution's interpolation error is taken however well the current nodes
#: resolve the curve (:meth:`NodeClustering.resolves_as_well`)
COMFORTABLE_SHARE = 0.2


def minimum_resolution(scene) -> int:
    r"""Fewest meridian nodes that resolve ``scene`` (a warning below it).

    At least ``MIN_RESOLVED`` (17).  With a force acting in a layer of depth
    :math:`\ell` at the wall (:attr:`vesiclekit.scene.Terms.film_layer`;
    :math:`6/\kappa_{ie}` for the electrostatics) the layer has a lateral size
    :math:`w_e = \sqrt{2\ell}` (where a sphere touching the wall is within
    :math:`\ell` of it); even with the strongest clustering (node density
    :math:`1 + 2c_{max} = 7` times the mean) it needs at least 6 node spacings across
    it (the clustering aims at 12): :math:`\pi/(N-1) \le 7 w_e/6`.  Runs given no
    resolution use ``max(DEFAULT_RESOLUTION, minimum_resolution(scene))``
    (:func:`vesiclekit.solvers.choose_resolution`).  The count is sufficient rather
    than tight; the report's resolution sections compare the gaps it gives with finer
    meridians.

    An uncharged film has no such a-priori scale: its lateral size
    :math:`\sqrt{2g}` shrinks as it drains, and the graded film cluster
    (:meth:`AxiModel.film_cluster`) follows it with a number of nodes that grows
    only like the logarithm of :math:`1/g`, so no node count is added for it (the
    model checks the curve's interpolation error against the smallest node height at
    every state, ``resolution_margin``).
    """
    need = MIN_RESOLVED
    layer = scene.terms().film_layer if getattr(scene, "wall", True) else None
    if layer is not None:
        w_e = math.sqrt(2.0 * layer)
        need = max(need, 1 + int(math.ceil(6.0 * math.pi / (7.0 * w_e))))
    return need


class NodeClustering:
    """The node placement of the axisymmetric model (module docstring)."""

    def resolved(self, g: Meridian) -> bool:
        """Whether the nodes resolve the shape near the wall: the interpolation error
        (:attr:`Meridian.resolution_error`) is below ``resolution_margin`` (1/4) of the
        smallest node height, and below 1e-2 R0 anyway."""
        err = g.resolution_error
        if err > MAX_RESOLUTION_ERROR:
            return False
        if not self.terms.wall:
            return True
        return err <= self.resolution_margin * float(g.points[:, 0].min())

    def resolves_as_well(self, new: Meridian, old: Meridian) -> bool:
        r"""Whether the redistributed curve ``new`` is an acceptable replacement of ``old``.

        ``new`` must be :meth:`resolved`, and either comfortably so (its
        interpolation error within ``COMFORTABLE_SHARE`` (0.2) of the
        ``resolution_margin`` of the smallest node height) or no worse than ``old``
        beyond a factor ``remesh_resolution_ratio`` (2).  The comfortable share is
        well inside the margin: the interpolation error measures positions, while
        the bending force takes four derivatives of the curve: a redistribution of a
        flattened film within half the margin can still be resolved many times
        worse than the nodes the dynamics carried, and its node-to-node sawtooth
        in :math:`\Delta_s H` kicks the film's nodes.  A redistribution exists to keep the curve
        resolved: under a thin film the wanted clustering can put a core narrower
        than the spacing the nodes reach, and the curve in the new parameter then
        carries that kink (an interpolation error of 7e-5 R0 where the nodes the
        dynamics carried had 4e-6, at a film of 3e-4 R0).  Taken, such a state
        sits on the edge of the resolution test, its wiggles drive fast node
        motion, and the step collapses.
        """
        if not self.resolved(new):
            return False
        err = new.resolution_error
        if self.terms.wall and err <= COMFORTABLE_SHARE * self.resolution_margin * float(
                new.points[:, 0].min()):
            return True
        return err <= self.remesh_resolution_ratio * max(old.resolution_error, 1e-12)

    def clustering_gap(self, g: Meridian, other: bool = False) -> float | None:
        r"""The gap the node clustering is sized for: the curve's smallest height
        :math:`g` on the geometric ladder :math:`r^k` (:math:`r` = ``gap_ladder``,
        1.1; :math:`k` integer), the rung nearest to :math:`g` in :math:`\log g`.

        A redistribution moves the nodes along the curve, and with them the
        minimum of the spectral curve through them by a small fraction of the
        gap; a clustering that followed :math:`g` exactly would then ask for a
        slightly different distribution again, and a draining film would spend
        a large share of its steps in such remesh bursts.  On the ladder the
        wanted distribution only changes when the gap has moved by a rung.
        Near the middle between two rungs either is accepted (``other``: the
        second one, when :math:`\log_r g` is within ``ladder_hysteresis`` (1/4)
        of the midpoint, else None; :meth:`remesh` keeps nodes that fit
        either), so that a gap sitting on the midpoint does not switch the
        distribution back and forth: a distribution made for rung :math:`k`
        stands until :math:`\log_r g` leaves :math:`(k - 3/4, k + 3/4)`.  The
        clustering widths scale as :math:`\sqrt g`, so a rung changes them by
        5%, well inside the margins of the spacings they aim at.
        """
        gap = max(g.min_height, 0.0)
        r = float(self.gap_ladder)
        if not (gap > 0.0 and r > 1.0):
            return None if other else gap
        x = math.log(gap) / math.log(r)
        k = round(x)
        if not other:
            return float(r ** k)
        if abs(abs(x - k) - 0.5) >= self.ladder_hysteresis:
            return None
        return float(r ** (k + (1 if x > k else -1)))

    def cluster_parameters(self, g: Meridian, gap: float | None = None):
        r"""Wanted node clustering ``(clusters, widths)`` for the current shape.

        Two zones of a sphere at gap :math:`g` need resolving: the forces' layer at
        the wall (depth :math:`\ell`, ``film_layer``: :math:`6/\kappa_{ie}` for the
        electrostatics), of lateral size :math:`w_e = \sqrt{2(g + \ell)}`, with about 12
        node spacings across it, and the lubrication film, of lateral size
        :math:`w_l = \sqrt{2g}` (where the membrane is within :math:`2g` of the
        wall), with about 8; each extra density is capped at ``max_cluster`` (3)
        and each width clipped to [2.5 node spacings, 1] (a narrower density
        would make the new parametrisation itself unresolved).  Without such a layer only the film
        term.  No wall or a gap above 1: equal arclength.  :math:`g` is
        ``gap``, by default the :meth:`clustering_gap` (the smallest height on a
        geometric ladder).
        """
        if not self.terms.wall:
            return (0.0,), (1.0,)
        if g.min_height > 1.0:
            return (0.0,), (1.0,)
        gap = self.clustering_gap(g) if gap is None else gap
        spacing = g.length / g.degree
        cs, ws = [], []
        zones = [(2.0 * gap, 8.0)]
        if self.film_layer is not None:
            zones.insert(0, (2.0 * (gap + self.film_layer), 12.0))
        # a density narrower than a few node spacings would itself be unresolved: the
        # curve in the new parameter would carry its steep flanks (interpolation error)
        w_min = min(2.5 * spacing, 1.0)
        for w2, per in zones:
            zone = math.sqrt(w2)
            # min(max(.)) of floats: np.clip's value (NaN stays NaN), without its call
            cs.append(float(min(max(spacing / (max(zone, 1e-300) / per) - 1.0, 0.0),
                                self.max_cluster)))
            ws.append(float(min(max(zone, w_min), 1.0)))
        return tuple(cs), tuple(ws)

    def _cluster_terms(self, g: Meridian, gap: float | None = None):
        """``(clusters, widths, profiles)`` for :meth:`Meridian.redistribute`: the
        Gaussian zones of :meth:`cluster_parameters`, plus, when the film is thinner
        than they resolve, the graded film cluster of :meth:`film_cluster`."""
        c, w = self.cluster_parameters(g, gap)
        pr = ["gauss"] * len(c)
        extra = self.film_cluster(g, gap)
        if extra is not None:
            c, w, pr = c + (extra[0],), w + (extra[1],), pr + ["algebraic"]
        return c, w, pr

    def film_cluster(self, g: Meridian, gap: float | None = None):
        r"""Graded node cluster for a film thinner than the Gaussian zones resolve, or None.

        A film of gap :math:`g` has lateral features (its rim, a dimple) on the
        scale :math:`w_l = \sqrt{2g}`; the Gaussian film zone of
        :meth:`cluster_parameters` is capped at ``max_cluster`` and at 2.5 mean node
        spacings :math:`\Delta`, so below a gap of about :math:`(16\Delta/7)^2/2`
        (0.011 at 49 nodes) it no longer resolves them (from a start at a gap of 1e-3 the rim of
        the film that lubrication holds while the body lifts sharpens between the
        nodes).  This adds an algebraic density
        (:meth:`Meridian.redistribute`, ``profile = "algebraic"``) aiming at a spacing
        :math:`h = w_l/16` at the point of smallest gap, with a core
        ``film_grading`` :math:`h` (4) wide: beyond it the spacing grows
        geometrically (by about 1/``film_grading`` per node), so the narrow
        core stays a smooth parametrisation, at a cost of only a logarithmic
        number of nodes.  Its strength
        :math:`c = \Delta/h - (1 + 2\,c_{max})` starts from zero where the Gaussian
        zones reach their cap.  :math:`g` is ``gap``, by default the
        :meth:`clustering_gap`.
        """
        if not self.terms.wall:
            return None
        gap = self.clustering_gap(g) if gap is None else gap
        spacing = g.length / g.degree
        h = math.sqrt(2.0 * gap) / self.film_nodes
        c = spacing / max(h, 1e-300) - (1.0 + 2.0 * self.max_cluster)
        if not c > 0:
            return None
        return (float(min(c, 1e6)), float(self.film_grading * h))

    def fits_plainly(self, g: Meridian) -> bool:
        r"""A cheap sufficient test that :meth:`remesh` would keep ``g``'s nodes.

        The nodes stay when each is within ``SAME_NODES_SPACINGS`` (0.3) local spacings
        of its place in the wanted distribution (:meth:`_fits`), which
        :meth:`remesh` finds by building the redistributed meridian.  When ``g`` is
        comfortably resolved (interpolation error within half the margins of
        :meth:`resolved`), the wanted distribution (the clustering of
        :meth:`_cluster_terms` itself, which then resolves the curve too) has its
        nodes at the arclengths :meth:`Meridian.wanted_arclengths` of ``g``'s curve
        to the interpolation error, and a node within ``PLAIN_FIT_SPACINGS`` (0.1) of
        those fits without the redistribution being built.  False means: not
        decided here.
        """
        err = g.resolution_error
        if not err <= 0.5 * MAX_RESOLUTION_ERROR:
            return False
        if self.terms.wall and not err <= 0.5 * self.resolution_margin * float(
                g.points[:, 0].min()):
            return False
        c, w, pr = self._cluster_terms(g)
        want = g.wanted_arclengths(cluster=c, cluster_width=w, profile=pr)
        spacing = np.diff(want)
        local = np.minimum(np.concatenate([spacing, spacing[-1:]]),
                           np.concatenate([spacing[:1], spacing]))
        return bool(np.max(np.abs(g.arclength - want) / local) < PLAIN_FIT_SPACINGS)

    @staticmethod
    def _fits(g: Meridian, new: Meridian) -> bool:
        """Whether every node of ``g`` is within 0.3 local spacings (in arclength)
        of its place in the distribution ``new``."""
        spacing = np.diff(new.arclength)
        local = np.minimum(np.concatenate([spacing, spacing[-1:]]),
                           np.concatenate([spacing[:1], spacing]))
        return bool(np.max(np.abs(g.arclength - new.arclength) / local) < SAME_NODES_SPACINGS)

    def _redistributed(self, g: Meridian, gap: float | None = None) -> Meridian:
        """``g`` redistributed with :meth:`cluster_parameters` (for ``gap``, by default
        the :meth:`clustering_gap`); when that clustering leaves the curve unresolved
        (:meth:`resolved`), weaker clusterings (halved, quartered, none) are tried and
        the first resolved one is returned."""
        c, w, pr = self._cluster_terms(g, gap)
        new = g.redistribute(cluster=c, cluster_width=w, profile=pr)
        if self.resolved(new) or not any(c):
            return new
        for f in (0.5, 0.25, 0.0):
            trial = g.redistribute(cluster=[f * ci for ci in c], cluster_width=w, profile=pr)
            if self.resolved(trial):
                return trial
        return new

    def remesh(self, y) -> np.ndarray:
        """Redistribute the nodes when they have drifted from the wanted distribution.

        A redistribution only moves nodes along the same curve, so it must keep
        the area and the volume: the new nodes' interpolation error in both is
        removed by a small normal displacement
        (:func:`~vesiclekit.axi.redistribute.conserve_area_volume`); one that does not
        converge, puts nodes out of order or changes either by more than
        ``remesh_tolerance`` (relative) would corrupt the shape, and raises
        :class:`~vesiclekit.errors.StepFailure` (the run loop rejects the
        trial step and retries with a smaller one).

        The nodes have drifted when one of them is more than 0.3 of the local
        spacing from where the wanted distribution puts it; between two rungs
        of the :meth:`clustering_gap` ladder nodes that fit either are kept.
        """
        try:
            g = self.geometry(y)
            if self.fits_plainly(g):
                return y
            new = self._redistributed(g)
            if self._fits(g, new):
                return y
            other = self.clustering_gap(g, other=True)
            if other is not None and self._fits(g, self._redistributed(g, other)):
                return y
        except (RedistributionError, ParameterError) as exc:
            raise StepFailure(f"axi remesh failed: {exc}") from None
        dA = (new.area - g.area) / g.area
        dV = (new.volume - g.volume) / g.volume
        tol = self.remesh_tolerance
        if not (abs(dA) <= tol and abs(dV) <= tol):
            raise StepFailure(f"axi remesh rejected: it changes the area by {dA:.3g} and the "
                              f"volume by {dV:.3g} (tolerance {tol:g}); the meridian is "
                              f"under-resolved with {self.N} nodes")
        # the interpolation error in area and volume, small as it is, kicks a tension
        # set by a steep law: both are put back with a small normal displacement
        if self.terms.wall:
            new, _ = conserve_area_volume(new, g.area, g.volume, weight=height_weight,
                                          max_move=VOLUME_MOVE_SHARE * max(g.min_height, 0.0))
        else:
            new, _ = conserve_area_volume(new, g.area, g.volume)
        problem = self.shape_problem(new)
        if problem:
            raise StepFailure(f"axi remesh rejected: {problem}")
        if self.resolved(g) and not self.resolves_as_well(new, g):
            # the wanted distribution resolves this shape worse than the current nodes
            # do: keep them (the remesh is tried again after the next step)
            return y
        self.layout_version += 1
        return new.points.ravel().copy()
