"""Stiffness and mass of the hexahedral solid blocks, integrated by scikit-fem.

Trilinear 8-node hexahedra (``ElementHex1``, the counterpart of ANSYS Solid185
in its full-integration form) with vector displacement, isotropic linear
elasticity and consistent mass, 2 x 2 x 2 Gauss points (``intorder=3``).
Eigenvalue errors are O(h^2) (verified in tests/test_track_solids.py).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from skfem import Basis, BilinearForm, ElementHex1, ElementVector, MeshHex, asm
from skfem.helpers import dot
from skfem.models.elasticity import linear_elasticity

from railvib.track.spec import Material


@BilinearForm
def _mass(u, v, w):
    return w["rho"] * dot(u, v)


def hex_basis(p: np.ndarray, t: np.ndarray) -> Basis:
    """Vector trilinear basis on the hex mesh (p (3, n) in m, t (8, ne))."""
    return Basis(MeshHex(np.asarray(p, float), np.asarray(t)), ElementVector(ElementHex1()), intorder=3)


def solid_matrices(p: np.ndarray, t: np.ndarray, material: Material) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """Consistent stiffness (N/m) and mass (kg) of a hex mesh of one material.

    Parameters
    ----------
    p : ndarray (3, n)
        Node coordinates (m).
    t : ndarray (8, ne)
        Connectivity in skfem MeshHex vertex order.
    material : Material

    Returns
    -------
    k, m : csr_matrix (3n, 3n)
        DOF ``3 * node + component`` (component 0, 1, 2 = x, y, z).
    """
    basis = hex_basis(p, t)
    lam, mu = material.lame
    k = asm(linear_elasticity(lam, mu), basis)
    m = asm(_mass, basis, rho=material.density_kg_m3)
    return k.tocsr(), m.tocsr()
