"""The 3D model: triangle meshes, their discrete geometry and the boundary-integral Stokes solver."""
from vesiclekit.tri.mesh import (TriMesh, icosphere, ellipsoid, spheroid, surface_of_revolution,
                                 peanut)
from vesiclekit.tri.geometry import SurfaceGeometry, surface_geometry, bending_traction
from vesiclekit.tri.solver import TriStokes
