"""Rail beam in vertical bending: Euler-Bernoulli or Timoshenko two-node elements.

The rail is a straight beam along y at x = ``rail_x_m``. Each node carries two
DOFs, the vertical displacement ``w`` (m, positive DOWN, like z) and the
bending rotation ``theta`` (rad), with ``theta = dw/dy`` for Euler-Bernoulli and
``theta = dw/dy - gamma`` (gamma the shear strain) for Timoshenko.

Why only vertical bending: the rail pads of the thesis (Combin14, Sec. 5.3) act
along their axis, i.e. vertically. A beam element's axial, lateral-bending and
torsional DOFs are uncoupled from its vertical bending (principal axes, shear
centre on the vertical symmetry axis of the rail), so with vertical pads they
form separate subsystems fixed only at the track ends: their modes have
identically zero components on the vertical rail DOFs and on every solid DOF.
Omitting them loses nothing that couples to the wheels or the ground, and
avoids dozens of spurious near-zero-frequency lateral/torsional rail modes
(a 50 m rail laterally unsupported has its first lateral mode near 0.1 Hz).

Element: the "interdependent interpolation" Timoshenko element. Its shape
functions (cubic w, quadratic theta) solve the homogeneous static Timoshenko
equations exactly, so static nodal deflections are exact, and with
``EI/(kappa G A) = 0`` they reduce to the cubic Hermite Euler-Bernoulli element.
The shape-function coefficients are found by solving the 7 x 7 system below,
and the consistent matrices are integrated by 4-point Gauss quadrature (exact
for these polynomial degrees) - no hand-copied element formulas.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(4)


def shape_coefficients(length_m: float, g_m2: float) -> tuple[np.ndarray, np.ndarray]:
    """Polynomial coefficients of the element shape functions.

    Parameters
    ----------
    length_m : float
        Element length L (m).
    g_m2 : float
        ``EI / (kappa G A)`` in m^2; 0 gives Euler-Bernoulli (Hermite) shapes.

    Returns
    -------
    cw : ndarray, shape (4, 4)
        ``w(s) = sum_i cw[i, j] s**i`` for unit nodal DOF j in (w1, th1, w2, th2),
        s in [0, L] the local coordinate.
    ct : ndarray, shape (3, 4)
        ``theta(s) = sum_i ct[i, j] s**i``.
    """
    L, g = float(length_m), float(g_m2)
    # unknowns: b0 b1 b2 b3 (w), a0 a1 a2 (theta)
    a = np.zeros((7, 7))
    a[0, 0] = 1.0                                   # w(0)
    a[1, 4] = 1.0                                   # theta(0)
    a[2, :4] = [1.0, L, L**2, L**3]                 # w(L)
    a[3, 4:] = [1.0, L, L**2]                       # theta(L)
    a[4, [2, 5]] = [2.0, -1.0]                      # shear strain w' - theta constant
    a[5, [3, 6]] = [3.0, -1.0]
    a[6, [1, 4, 6]] = [1.0, -1.0, 2.0 * g]          # EI theta'' + kGA (w' - theta) = 0
    rhs = np.zeros((7, 4))
    rhs[:4, :] = np.eye(4)
    c = np.linalg.solve(a, rhs)
    return c[:4], c[4:]


def element_matrices(length_m: float, ei_n_m2: float, rho_a_kg_m: float, *,
                     g_m2: float = 0.0, rho_i_kg_m: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Consistent stiffness and mass of one beam element.

    Parameters
    ----------
    length_m, ei_n_m2, rho_a_kg_m : float
        Length L (m), bending stiffness EI (N m^2), mass per length rho A (kg/m).
    g_m2 : float
        ``EI/(kappa G A)`` (m^2); 0 for Euler-Bernoulli.
    rho_i_kg_m : float
        Rotary inertia rho I (kg m); 0 to neglect it (classical Euler-Bernoulli).

    Returns
    -------
    k, m : ndarray, shape (4, 4)
        In N/m, N, N m units on DOFs (w1, theta1, w2, theta2).
    """
    L = float(length_m)
    cw, ct = shape_coefficients(L, g_m2)
    s = 0.5 * L * (_GAUSS_X + 1.0)
    wq = 0.5 * L * _GAUSS_W
    pw = np.vander(s, 4, increasing=True) @ cw           # (nq, 4)
    pt = np.vander(s, 3, increasing=True) @ ct
    dpt = np.vander(s, 2, increasing=True) @ (ct[1:] * np.array([[1.0], [2.0]]))
    k = ei_n_m2 * (dpt.T * wq) @ dpt
    # shear energy: gamma = w' - theta = -2 g a2, kGA gamma^2 = 4 EI g a2^2 per length
    k += 4.0 * ei_n_m2 * g_m2 * L * np.outer(ct[2], ct[2])
    m = rho_a_kg_m * (pw.T * wq) @ pw + rho_i_kg_m * (pt.T * wq) @ pt
    return k, m


def beam_section_terms(ei_n_m2: float, rho_kg_m3: float, inertia_m4: float, shear_modulus_pa: float,
                       area_m2: float, shear_coefficient: float, theory: str) -> tuple[float, float]:
    """``(g, rho I)`` for :func:`element_matrices` given the beam theory.

    ``theory`` is "euler-bernoulli" (g = 0, no rotary inertia) or "timoshenko"
    (g = EI / (kappa G A), rotary inertia rho I).
    """
    if theory == "euler-bernoulli":
        return 0.0, 0.0
    if theory == "timoshenko":
        return ei_n_m2 / (shear_coefficient * shear_modulus_pa * area_m2), rho_kg_m3 * inertia_m4
    raise ValueError(f"beam theory {theory!r} is not one of ['euler-bernoulli', 'timoshenko']")


def beam_matrices(y_m: np.ndarray, ei_n_m2: float, rho_a_kg_m: float, *, g_m2: float = 0.0,
                  rho_i_kg_m: float = 0.0) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """Assembled stiffness and mass of a beam through the nodes ``y_m``.

    Parameters
    ----------
    y_m : ndarray, shape (n,)
        Node positions along the beam (m), strictly increasing.

    Returns
    -------
    k, m : scipy.sparse.csr_matrix, shape (2n, 2n)
        DOF order ``(w_0, theta_0, w_1, theta_1, ...)``.
    """
    y = np.asarray(y_m, dtype=float)
    lengths = np.diff(y)
    if np.any(lengths <= 0):
        raise ValueError("beam node positions must be strictly increasing")
    n = y.size
    # elements of equal length share their matrices (structured grids have few lengths)
    uniq, inv = np.unique(np.round(lengths, 12), return_inverse=True)
    mats = [element_matrices(L, ei_n_m2, rho_a_kg_m, g_m2=g_m2, rho_i_kg_m=rho_i_kg_m) for L in uniq]
    ke = np.stack([mats[i][0] for i in inv])              # (ne, 4, 4)
    me = np.stack([mats[i][1] for i in inv])
    dofs = 2 * np.arange(n - 1)[:, None] + np.arange(4)[None, :]   # (ne, 4)
    rows = np.repeat(dofs, 4, axis=1).ravel()
    cols = np.tile(dofs, (1, 4)).ravel()
    k = sp.coo_matrix((ke.ravel(), (rows, cols)), shape=(2 * n, 2 * n)).tocsr()
    m = sp.coo_matrix((me.ravel(), (rows, cols)), shape=(2 * n, 2 * n)).tocsr()
    return k, m


def simply_supported_frequencies_hz(n_modes: int, length_m: float, ei_n_m2: float, rho_a_kg_m: float, *,
                                    kappa_ga_n: float = np.inf, rho_i_kg_m: float = 0.0) -> np.ndarray:
    """Closed-form natural frequencies of a simply supported uniform beam (Hz).

    Euler-Bernoulli: ``f_n = (n pi / L)^2 sqrt(EI / rho A) / (2 pi)``. Timoshenko
    (finite ``kappa_ga_n``, rotary inertia ``rho_i_kg_m``): the lower root of
    ``det [[kGA k^2 - rhoA w^2, -kGA k], [-kGA k, EI k^2 + kGA - rhoI w^2]] = 0``
    with ``k = n pi / L`` (the modes are exactly ``sin(k y)``, ``cos(k y)``).
    """
    k = np.arange(1, n_modes + 1) * np.pi / length_m
    if not np.isfinite(kappa_ga_n):
        w2 = ei_n_m2 * k**4 / (rho_a_kg_m + rho_i_kg_m * k**2)
        return np.sqrt(w2) / (2 * np.pi)
    s, ei, ra, ri = kappa_ga_n, ei_n_m2, rho_a_kg_m, rho_i_kg_m
    a = ra * ri
    b = -(ra * (ei * k**2 + s) + ri * s * k**2)
    c = s * k**2 * (ei * k**2 + s) - (s * k) ** 2
    w2 = (-b - np.sqrt(b * b - 4 * a * c)) / (2 * a) if a > 0 else -c / b
    return np.sqrt(w2) / (2 * np.pi)
