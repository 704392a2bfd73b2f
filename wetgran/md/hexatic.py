"""Hexatic bond order psi_6 of a disc configuration (freud).

psi_6,j = (1/6) sum_k exp(6 i theta_jk) over the 6 nearest neighbours k of disc j
(Nelson & Halperin); the global order |Psi_6| = |<psi_6,j>| (:class:`wetgran.md.analysis.Hexatic`) is
~N^-1/2 in an isotropic fluid, near 1 in a triangular crystal.  Dimensionless [-].
"""
from __future__ import annotations

import numpy as np


def particle_psi6(pos, Lx: float, Ly: float):
    """Per-disc psi_6,j (complex, shape (N,)) of positions ``pos`` [d] in the periodic box
    ``Lx`` x ``Ly`` [d], from freud's :class:`freud.order.Hexatic` with 6 nearest neighbours."""
    import freud
    box = freud.box.Box(Lx=Lx, Ly=Ly, is2D=True)
    p = np.zeros((pos.shape[0], 3), dtype=np.float32)
    p[:, 0] = np.mod(pos[:, 0], Lx) - Lx / 2
    p[:, 1] = np.mod(pos[:, 1], Ly) - Ly / 2
    h = freud.order.Hexatic(k=6)
    h.compute(system=(box, p), neighbors={"num_neighbors": 6})
    return np.asarray(h.particle_order)
