"""The axisymmetric model: meridian geometry, ring kernels, solver, validation, model.

Import the pieces from their modules (``vesiclekit.axi.meridian.Meridian``,
``vesiclekit.axi.solver.AxiStokes``, ``vesiclekit.axi.model.AxiModel``); this
package file imports nothing heavy so that ``import vesiclekit`` stays fast.
"""
