"""Array layouts the 3D kernels share."""
from __future__ import annotations

import numpy as np

from vesiclekit.config import jit


@jit
def columns(a):
    """The three columns of an (N, 3) array, each contiguous (loops over them vectorise)."""
    return (np.ascontiguousarray(a[:, 0]), np.ascontiguousarray(a[:, 1]),
            np.ascontiguousarray(a[:, 2]))
