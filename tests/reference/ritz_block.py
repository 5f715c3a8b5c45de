"""Rayleigh-Ritz reference for the free vibration of a free-free elastic block.

An independent, high-accuracy check on the finite-difference soil blocks of
:mod:`railvib.soil`. The block is homogeneous, isotropic and linear elastic, it
occupies ``[0, lx] x [0, ly] x [0, lz]`` (m) and all six faces are traction
free. The method is the resonant-ultrasound-spectroscopy Rayleigh-Ritz scheme
of Demarest (J. Acoust. Soc. Am. 49 (1971) 768) and Visscher et al. (J. Acoust.
Soc. Am. 90 (1991) 2154): each displacement component is expanded in products
of Legendre polynomials, one per coordinate, mapped to ``[-1, 1]``.

Basis and matrices
------------------
With ``xi = 2 x / lx - 1`` the 1-D basis functions are

    psi_p(x) = sqrt(2 / lx) * sqrt(p + 1/2) * P_p(xi),   p = 0, 1, ...,

orthonormal on ``[0, lx]``. The 3-D functions ``Phi(x) = psi_l(x) psi_m(y)
psi_n(z)`` are therefore orthonormal in L2 over the block, so the mass matrix is
exactly ``rho * I`` and the eigenvectors of the stiffness matrix, divided by
``sqrt(rho)``, are mass-normalised coefficient vectors. Every stiffness entry is
a product of three 1-D integrals of Legendre polynomials and their derivatives,
evaluated in closed form (exact; no quadrature):

    int P_p P_q    = 2 / (2p + 1)             if p == q
    int P_p' P_q   = 2                        if q < p and p - q odd
    int P_p' P_q'  = min(p, q) (min(p, q) + 1)  if p - q even

(all over ``[-1, 1]``, zero otherwise). The traction-free boundary conditions are
natural: they are not imposed, and the Ritz frequencies are upper bounds that
decrease monotonically as the (nested) basis grows.

Symmetry classes
----------------
The block has three mirror planes through its centre. A mode is either
symmetric (``b_d = 0``) or antisymmetric (``b_d = 1``) under the mirror normal
to axis ``d``; its class is ``parity_class = b_x + 2 b_y + 4 b_z`` (0..7).
Under mirror ``d`` the component ``u_d`` changes sign, so in class ``(b_x, b_y,
b_z)`` the component ``u_i`` has polynomial degrees of parity ``1 - b_d`` in
direction ``d == i`` and ``b_d`` in the two other directions (parity 0 = even
degrees). The stiffness matrix is block diagonal over the eight classes, which
are solved separately. Class 0 holds e.g. the first longitudinal mode of a bar
and class 7 its first torsional mode; the rigid-body translations along
x, y, z are in classes 1, 2, 4 and the rotations about z, y, x in classes 3, 5, 6.

Truncation
----------
``order`` is an int ``N`` or a per-direction tuple ``(ox, oy, oz)``, each >= 1.
``truncation="tensor"`` (default) keeps the degrees ``(l, m, n)`` with
``l <= ox, m <= oy, n <= oz``; ``truncation="total"`` keeps
``l / ox + m / oy + n / oz <= 1`` (for an int order simply ``l + m + n <= N``,
the choice of Visscher et al.). Both are nested in ``order``, so frequencies
decrease monotonically as any cap grows. For the same cost the tensor basis
was found slightly more accurate on the blocks tried. Plate- or bar-like
blocks need far fewer functions when the order along each edge grows with
its length in wavelengths, e.g. ``order=(16, 28, 6)`` converges all modes of
a 10 m x 20 m x 2 m slab (E = 200 MPa, nu = 0.3, rho = 2000 kg/m^3) below
60 Hz to about 3e-5.

All quantities are SI: m, kg, s, Pa, Hz.
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import numbers
import sys
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

#: Largest number of Ritz functions in one symmetry class (one dense
#: symmetric eigenproblem). 8000 is a 512 MB stiffness matrix; larger problems
#: are refused to protect shared machines.
MAX_CLASS_DOF = 8000

#: Points may lie this far outside the block (relative to its edge lengths) and
#: still be evaluated, to tolerate round-off in grid coordinates.
_INSIDE_TOL = 1e-9

#: Number of Ritz functions times points evaluated at once in ``displacement``.
_EVAL_CHUNK = 4_000_000

TRUNCATIONS = ("tensor", "total")

#: BLAS threads used inside :func:`ritz_block_modes` and
#: :meth:`RitzModes.displacement` (``None``: leave the BLAS setting alone). The
#: dense eigenproblems here are small (<= a few thousand), and a threaded
#: OpenBLAS on a loaded, shared machine was measured 10-30x slower than one
#: thread; the previous setting is restored on exit.
BLAS_THREADS: int | None = 1

_OPENBLAS_SETTERS = ("openblas_set_num_threads", "scipy_openblas_set_num_threads",
                     "scipy_openblas_set_num_threads64_", "openblas_set_num_threads64_")


# ---------------------------------------------------------------- BLAS threads
@functools.lru_cache(maxsize=1)
def _openblas_thread_controls() -> tuple:
    """(getter, setter) ctypes pairs of every OpenBLAS loaded in this process (Linux)."""
    controls = []
    try:
        with open("/proc/self/maps") as maps:
            fields = [line.split() for line in maps]
    except OSError:
        return ()
    paths = sorted({f[-1] for f in fields if len(f) >= 6 and "openblas" in f[-1].lower()})
    for path in paths:
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for setter_name in _OPENBLAS_SETTERS:
            getter_name = setter_name.replace("set_num", "get_num")
            if hasattr(lib, setter_name) and hasattr(lib, getter_name):
                getter, setter = getattr(lib, getter_name), getattr(lib, setter_name)
                getter.restype, getter.argtypes = ctypes.c_int, []
                setter.restype, setter.argtypes = None, [ctypes.c_int]
                controls.append((getter, setter))
                break
    return tuple(controls)


@contextlib.contextmanager
def _blas_threads(n_threads: int | None):
    """Temporarily limit the BLAS thread count (best effort; no-op if unknown)."""
    if n_threads is None:
        yield
        return
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        threadpool_limits = None
    if threadpool_limits is not None:
        with threadpool_limits(limits=n_threads, user_api="blas"):
            yield
        return
    controls = _openblas_thread_controls() if sys.platform.startswith("linux") else ()
    previous = [getter() for getter, _ in controls]
    for _, setter in controls:
        setter(n_threads)
    try:
        yield
    finally:
        for (_, setter), count in zip(controls, previous):
            setter(count)


# ---------------------------------------------------------------- 1-D building blocks
def normalised_legendre(xi: np.ndarray, max_degree: int) -> np.ndarray:
    """Orthonormal Legendre polynomials ``sqrt(p + 1/2) P_p(xi)`` on ``[-1, 1]``.

    Evaluated by the stable three-term recurrence of the normalised polynomials.

    Parameters
    ----------
    xi : ndarray, shape (npts,)
        Reference coordinate (-), normally in ``[-1, 1]``.
    max_degree : int
        Highest degree ``p`` evaluated, >= 0.

    Returns
    -------
    ndarray, shape (npts, max_degree + 1)
        Column ``p`` holds the degree-``p`` polynomial (-).
    """
    xi = np.asarray(xi, dtype=float).reshape(-1)
    values = np.empty((xi.size, max_degree + 1))
    values[:, 0] = np.sqrt(0.5)
    if max_degree >= 1:
        values[:, 1] = np.sqrt(1.5) * xi
    for n in range(1, max_degree):
        a_n = np.sqrt((2 * n + 1) * (2 * n + 3)) / (n + 1)
        b_n = n / (n + 1) * np.sqrt((2 * n + 3) / (2 * n - 1))
        values[:, n + 1] = a_n * xi * values[:, n] - b_n * values[:, n - 1]
    return values


def legendre_integrals(max_degree: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Closed-form integrals over ``[-1, 1]`` of the orthonormal Legendre polynomials.

    With ``phi_p = sqrt(p + 1/2) P_p``:

    Parameters
    ----------
    max_degree : int
        Highest degree, >= 0.

    Returns
    -------
    mass : ndarray, shape (m, m)
        ``int phi_p phi_q dxi`` = identity (-), ``m = max_degree + 1``.
    d_first : ndarray, shape (m, m)
        ``int phi_p' phi_q dxi`` (-): derivative on the row index.
    d_both : ndarray, shape (m, m)
        ``int phi_p' phi_q' dxi`` (-).
    """
    p = np.arange(max_degree + 1)
    row, col = np.meshgrid(p, p, indexing="ij")
    scale = np.sqrt((2.0 * row + 1.0) * (2.0 * col + 1.0)) / 2.0
    odd_gap = (row - col) % 2 == 1
    d_first = np.where(odd_gap & (col < row), 2.0 * scale, 0.0)
    low = np.minimum(row, col)
    d_both = np.where(~odd_gap, scale * low * (low + 1.0), 0.0)
    return np.eye(max_degree + 1), d_first, d_both


def edge_integrals(length_m: float, max_degree: int) -> dict[tuple[int, int], np.ndarray]:
    """1-D integrals of the physical basis ``psi_p(x) = sqrt(2/L) phi_p(2x/L - 1)``.

    Parameters
    ----------
    length_m : float
        Edge length ``L`` in m.
    max_degree : int
        Highest degree, >= 0.

    Returns
    -------
    dict
        Key ``(da, db)`` with ``da, db`` in {0, 1} the derivative orders on the
        row and column functions; value shape (m, m), ``m = max_degree + 1``:
        ``int_0^L psi_p^(da) psi_q^(db) dx`` in units of ``m^-(da + db)``.
    """
    mass, d_first, d_both = legendre_integrals(max_degree)
    jac = 2.0 / length_m  # dxi/dx in 1/m
    return {(0, 0): mass, (1, 0): jac * d_first, (0, 1): jac * d_first.T,
            (1, 1): jac**2 * d_both}


# ---------------------------------------------------------------- basis bookkeeping
def basis_degrees(order: tuple[int, int, int], truncation: str) -> np.ndarray:
    """All kept degree triples ``(l, m, n)`` of one displacement component.

    Parameters
    ----------
    order : tuple of 3 int
        Degree caps ``(ox, oy, oz)`` (-), each >= 1.
    truncation : {"tensor", "total"}
        ``"tensor"``: ``l <= ox``, ``m <= oy``, ``n <= oz``; ``"total"``:
        ``l/ox + m/oy + n/oz <= 1``.

    Returns
    -------
    ndarray of int, shape (nb, 3)
        Degrees in x, y, z, lexicographic order.
    """
    ox, oy, oz = order
    grid = np.stack(np.meshgrid(np.arange(ox + 1), np.arange(oy + 1), np.arange(oz + 1),
                                indexing="ij"), axis=-1).reshape(-1, 3)
    if truncation == "tensor":
        return grid
    # integer form of l/ox + m/oy + n/oz <= 1, free of round-off
    weight = grid[:, 0] * oy * oz + grid[:, 1] * ox * oz + grid[:, 2] * ox * oy
    return grid[weight <= ox * oy * oz]


def component_parities(parity_class: int, component: int) -> np.ndarray:
    """Degree parity per direction of one displacement component in one class.

    Parameters
    ----------
    parity_class : int
        ``b_x + 2 b_y + 4 b_z`` (0..7), ``b_d = 1`` for antisymmetry about the
        mid-plane normal to axis ``d``.
    component : int
        Displacement component 0, 1, 2 (x, y, z).

    Returns
    -------
    ndarray of int, shape (3,)
        Required parity (0 even, 1 odd) of the degree in x, y, z.
    """
    antisym = np.array([(parity_class >> d) & 1 for d in range(3)])
    antisym[component] = 1 - antisym[component]
    return antisym


def class_degrees(degrees: np.ndarray, parity_class: int) -> tuple[np.ndarray, ...]:
    """Split the kept degree triples into those of each component in one class.

    Parameters
    ----------
    degrees : ndarray of int, shape (nb, 3)
        All kept triples, from :func:`basis_degrees`.
    parity_class : int
        Symmetry class 0..7.

    Returns
    -------
    tuple of 3 ndarray of int, shapes (n_i, 3)
        Degree triples of u_x, u_y, u_z in this class.
    """
    return tuple(degrees[np.all(degrees % 2 == component_parities(parity_class, i), axis=1)]
                 for i in range(3))


def _gradient_gram(rows: np.ndarray, cols: np.ndarray, j: int, l: int,
                   integrals: tuple[dict, dict, dict]) -> np.ndarray:
    """``int d_j Phi_a d_l Phi_b dV`` for row triples ``a`` and column triples ``b``.

    Parameters
    ----------
    rows, cols : ndarray of int, shapes (na, 3) and (nb, 3)
        Degree triples.
    j, l : int
        Derivative directions (0, 1, 2) on the row and column functions.
    integrals : tuple of 3 dict
        :func:`edge_integrals` of x, y and z.

    Returns
    -------
    ndarray, shape (na, nb)
        In 1/m^2.
    """
    gram = np.ones((rows.shape[0], cols.shape[0]))
    for d in range(3):
        table = integrals[d][(int(j == d), int(l == d))]
        gram *= table[np.ix_(rows[:, d], cols[:, d])]
    return gram


def class_stiffness(comp_degrees: tuple[np.ndarray, ...], integrals: tuple[dict, dict, dict],
                    lame_lambda_pa: float, shear_modulus_pa: float) -> np.ndarray:
    """Stiffness matrix of one symmetry class in the orthonormal Ritz basis.

    ``K[(i a), (k b)] = int C_ijkl d_j Phi_a d_l Phi_b dV`` with the isotropic
    ``C_ijkl = lambda d_ij d_kl + mu (d_ik d_jl + d_il d_jk)``.

    Parameters
    ----------
    comp_degrees : tuple of 3 ndarray of int, shapes (n_i, 3)
        Degree triples of u_x, u_y, u_z, from :func:`class_degrees`.
    integrals : tuple of 3 dict
        :func:`edge_integrals` of x, y and z.
    lame_lambda_pa, shear_modulus_pa : float
        Lame constants lambda and mu in Pa.

    Returns
    -------
    ndarray, shape (n, n)
        Symmetric, in Pa/m^2 (``Phi`` being in m^(-3/2)); ``n = sum n_i``,
        blocks ordered u_x, u_y, u_z.
    """
    sizes = [d.shape[0] for d in comp_degrees]
    start = np.concatenate([[0], np.cumsum(sizes)])
    stiff = np.zeros((start[-1], start[-1]))
    for i in range(3):
        for k in range(i, 3):
            a, b = comp_degrees[i], comp_degrees[k]
            block = (lame_lambda_pa * _gradient_gram(a, b, i, k, integrals)
                     + shear_modulus_pa * _gradient_gram(a, b, k, i, integrals))
            if i == k:
                block += shear_modulus_pa * sum(_gradient_gram(a, b, j, j, integrals)
                                                for j in range(3))
            stiff[start[i]:start[i + 1], start[k]:start[k + 1]] = block
            stiff[start[k]:start[k + 1], start[i]:start[i + 1]] = block.T
    return 0.5 * (stiff + stiff.T)


# ---------------------------------------------------------------- results
@dataclass(frozen=True, eq=False)
class ClassModes:
    """Ritz modes of one symmetry class.

    Parameters
    ----------
    parity_class : int
        Symmetry class 0..7 (see module docstring).
    degrees : tuple of 3 ndarray of int, shapes (n_i, 3)
        Legendre degree triples of u_x, u_y, u_z.
    coeff : tuple of 3 ndarray, shapes (n_i, k)
        Mass-normalised coefficients of the ``k`` kept modes of this class on
        the L2-orthonormal functions ``Phi`` (unit m^(-3/2)), in
        m^(3/2)/sqrt(kg): ``sum_i |coeff_i[:, j]|^2 = 1 / rho``.
    """

    parity_class: int
    degrees: tuple
    coeff: tuple


@dataclass(frozen=True, eq=False)
class RitzModes:
    """Free-free modes of an elastic block, from :func:`ritz_block_modes`.

    Parameters
    ----------
    freq_hz : ndarray, shape (n,)
        Natural frequencies in Hz, ascending, including the six rigid-body
        modes; those are reported as ``sign(w2) sqrt(|w2|) / (2 pi)`` of their
        round-off eigenvalue ``w2`` and are tiny in magnitude.
    parity_class : ndarray of int, shape (n,)
        Symmetry class 0..7 of each mode.
    column : ndarray of int, shape (n,)
        Column of each mode in ``class_modes[parity_class].coeff``.
    size_m : ndarray, shape (3,)
        Edge lengths ``(lx, ly, lz)`` in m.
    youngs_modulus_pa : float
        Young's modulus E in Pa.
    poisson_ratio : float
        Poisson's ratio nu (-).
    density_kg_m3 : float
        Mass density rho in kg/m^3.
    order : tuple of 3 int
        Degree caps ``(ox, oy, oz)`` (-).
    truncation : str
        ``"tensor"`` or ``"total"``.
    n_basis : int
        Number of Ritz functions over all components and classes (-).
    class_modes : tuple of 8 ClassModes
        Basis and coefficients per class, indexed by class.
    """

    freq_hz: np.ndarray
    parity_class: np.ndarray
    column: np.ndarray
    size_m: np.ndarray
    youngs_modulus_pa: float
    poisson_ratio: float
    density_kg_m3: float
    order: tuple
    truncation: str
    n_basis: int
    class_modes: tuple = field(repr=False)

    @property
    def n_modes(self) -> int:
        """Number of modes held (-)."""
        return int(self.freq_hz.size)

    @property
    def omega_rad_s(self) -> np.ndarray:
        """Natural circular frequencies in rad/s, shape (n,)."""
        return 2.0 * np.pi * self.freq_hz

    def displacement(self, points, component: int, modes=None) -> np.ndarray:
        """Mode shapes evaluated at arbitrary points of the block.

        Parameters
        ----------
        points : array_like, shape (npts, 3)
            Coordinates ``(x, y, z)`` in m, inside ``[0, lx] x [0, ly] x [0, lz]``.
        component : int
            Displacement component 0, 1, 2 (x, y, z).
        modes : array_like of int, shape (nsel,), optional
            Indices into ``freq_hz`` of the modes to evaluate; default all.

        Returns
        -------
        ndarray, shape (npts, nsel)
            Displacement component of each mass-normalised mode
            (``int rho u . u dV = 1``; the m/sqrt(kg) convention of
            :class:`railvib.modalset.ModalSet` shapes).

        Raises
        ------
        ValueError
            For a bad component, mode index or point array, or points outside
            the block.
        """
        pts = _check_points(points, self.size_m)
        if not (isinstance(component, numbers.Integral) and 0 <= component <= 2):
            raise ValueError(f"component must be 0, 1 or 2; got {component!r}")
        sel = _check_mode_indices(modes, self.n_modes)
        tables = [normalised_legendre(2.0 * pts[:, d] / self.size_m[d] - 1.0, self.order[d])
                  * np.sqrt(2.0 / self.size_m[d]) for d in range(3)]
        out = np.zeros((pts.shape[0], sel.size))
        with _blas_threads(BLAS_THREADS):
            for cls in self.class_modes:
                in_class = np.flatnonzero(self.parity_class[sel] == cls.parity_class)
                if in_class.size:
                    out[:, in_class] = _evaluate_class(
                        tables, cls.degrees[component],
                        cls.coeff[component][:, self.column[sel[in_class]]])
        return out


def _evaluate_class(tables: list[np.ndarray], degrees: np.ndarray,
                    coeff: np.ndarray) -> np.ndarray:
    """Sum ``coeff`` times the 3-D basis functions ``degrees`` at the tabled points.

    Parameters
    ----------
    tables : list of 3 ndarray, shapes (npts, o_d + 1)
        ``psi_p`` of each direction at the points, in m^(-1/2).
    degrees : ndarray of int, shape (nb, 3)
        Degree triples of the basis functions.
    coeff : ndarray, shape (nb, k)
        Coefficients, in m^(3/2)/sqrt(kg).

    Returns
    -------
    ndarray, shape (npts, k)
        In 1/sqrt(kg) (mass-normalised displacement).
    """
    npts = tables[0].shape[0]
    out = np.empty((npts, coeff.shape[1]))
    step = max(1, _EVAL_CHUNK // max(1, degrees.shape[0]))
    for lo in range(0, npts, step):
        rows = slice(lo, lo + step)
        basis = (tables[0][rows][:, degrees[:, 0]] * tables[1][rows][:, degrees[:, 1]]
                 * tables[2][rows][:, degrees[:, 2]])
        out[rows] = basis @ coeff
    return out


# ---------------------------------------------------------------- input checks
def _check_positive(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be a real number; got {value!r}")
    value = float(value)
    if not (np.isfinite(value) and value > 0.0):
        raise ValueError(f"{name} must be positive and finite; got {value!r}")
    return value


def _check_size(size) -> np.ndarray:
    size_m = np.asarray(size, dtype=float)
    if size_m.shape != (3,):
        raise ValueError(f"size must be (lx, ly, lz) in m; got shape {size_m.shape}")
    if not np.all(np.isfinite(size_m) & (size_m > 0.0)):
        raise ValueError(f"size must hold three positive finite lengths in m; got {size!r}")
    return size_m


def _check_order(order) -> tuple[int, int, int]:
    if isinstance(order, numbers.Integral) and not isinstance(order, bool):
        order = (order,) * 3
    if not isinstance(order, (tuple, list, np.ndarray)) or len(order) != 3 or not all(
            isinstance(o, numbers.Integral) and not isinstance(o, bool) for o in order):
        raise ValueError(f"order must be an int or a tuple of three ints; got {order!r}")
    if min(order) < 1:
        raise ValueError(f"order must be >= 1 in every direction; got {tuple(order)!r}")
    return tuple(int(o) for o in order)


def _check_points(points, size_m: np.ndarray) -> np.ndarray:
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise ValueError(f"points must have shape (npts, 3); got {pts.shape}")
    tol = _INSIDE_TOL * size_m
    if not np.all(np.isfinite(pts)) or np.any(pts < -tol) or np.any(pts > size_m + tol):
        raise ValueError("points must lie inside the block [0, lx] x [0, ly] x [0, lz]")
    return pts


def _check_mode_indices(modes, n_modes: int) -> np.ndarray:
    if modes is None:
        return np.arange(n_modes)
    sel = np.asarray(modes)
    if sel.ndim == 0:
        sel = sel.reshape(1)
    if sel.ndim != 1 or (sel.size and not np.issubdtype(sel.dtype, np.integer)):
        raise ValueError(f"modes must be a 1-D array of int indices; got {modes!r}")
    sel = sel.astype(np.int64)
    if sel.size and (sel.min() < -n_modes or sel.max() >= n_modes):
        raise ValueError(f"mode index out of range 0..{n_modes - 1}")
    return np.where(sel < 0, sel + n_modes, sel)


def _readonly(array: np.ndarray) -> np.ndarray:
    """The same array, marked read-only (results are immutable)."""
    array.setflags(write=False)
    return array


def _fix_signs(vectors: np.ndarray) -> np.ndarray:
    """Flip eigenvector columns so that each largest-magnitude entry is positive."""
    if vectors.size == 0:
        return vectors
    peak = vectors[np.argmax(np.abs(vectors), axis=0), np.arange(vectors.shape[1])]
    return vectors * np.where(peak < 0.0, -1.0, 1.0)


# ---------------------------------------------------------------- solver
def _solve_class(stiff: np.ndarray, density: float, omega2_max: float | None,
                 n_lowest: int | None) -> tuple[np.ndarray, np.ndarray]:
    """Lowest eigenpairs ``K v = rho w^2 v`` of one class (orthonormal basis)."""
    n = stiff.shape[0]
    if n == 0:
        return np.empty(0), np.empty((0, 0))
    kwargs = {}
    if n_lowest is not None and n_lowest < n:
        kwargs["subset_by_index"] = (0, n_lowest - 1)
    elif omega2_max is not None:
        kwargs["subset_by_value"] = (-np.inf, omega2_max * density)
    eigval, eigvec = scipy.linalg.eigh(stiff, **kwargs)
    if omega2_max is not None:
        keep = eigval <= omega2_max * density
        eigval, eigvec = eigval[keep], eigvec[:, keep]
    return eigval / density, _fix_signs(eigvec) / np.sqrt(density)


def ritz_block_modes(size, E, nu, rho, f_max=None, n_modes=None, order=12,
                     truncation="tensor") -> RitzModes:
    """Free-free modes of a homogeneous elastic block by Rayleigh-Ritz.

    Parameters
    ----------
    size : array_like, shape (3,)
        Edge lengths ``(lx, ly, lz)`` in m; the block is
        ``[0, lx] x [0, ly] x [0, lz]``.
    E : float
        Young's modulus in Pa, > 0.
    nu : float
        Poisson's ratio (-), ``-1 < nu < 0.5``.
    rho : float
        Mass density in kg/m^3, > 0.
    f_max : float, optional
        Keep only the modes with ``freq_hz <= f_max`` (Hz). Also speeds up the
        eigen-solution.
    n_modes : int, optional
        Keep only the ``n_modes`` lowest modes (rigid-body modes included).
        With ``f_max`` too, the lowest ``n_modes`` of those below ``f_max``.
        With neither, all Ritz modes are returned (the upper ones are far from
        converged).
    order : int or tuple of 3 int, optional
        Polynomial degree cap, one for all directions or ``(ox, oy, oz)``
        (-), each >= 1. Default 12.
    truncation : {"tensor", "total"}, optional
        ``"tensor"`` (default): degrees ``l <= ox``, ``m <= oy``, ``n <= oz``;
        ``"total"``: ``l/ox + m/oy + n/oz <= 1``.

    Returns
    -------
    RitzModes
        Frequencies (Hz, ascending), symmetry classes, and mass-normalised
        shapes through :meth:`RitzModes.displacement`.

    Raises
    ------
    ValueError
        For non-positive sizes, E or rho, ``nu`` outside ``(-1, 0.5)``, a bad
        order, truncation, ``f_max`` or ``n_modes``, or a basis larger than
        :data:`MAX_CLASS_DOF` functions in one class.
    """
    size_m = _check_size(size)
    youngs = _check_positive("E", E)
    density = _check_positive("rho", rho)
    if isinstance(nu, bool) or not isinstance(nu, numbers.Real) or not -1.0 < float(nu) < 0.5:
        raise ValueError(f"nu must satisfy -1 < nu < 0.5; got {nu!r}")
    nu = float(nu)
    order = _check_order(order)
    if truncation not in TRUNCATIONS:
        raise ValueError(f"truncation must be one of {TRUNCATIONS}; got {truncation!r}")
    omega2_max = None if f_max is None else (2.0 * np.pi * _check_positive("f_max", f_max)) ** 2
    if n_modes is not None and (isinstance(n_modes, bool) or not isinstance(n_modes, numbers.Integral)
                                or n_modes < 1):
        raise ValueError(f"n_modes must be a positive int; got {n_modes!r}")

    shear = youngs / (2.0 * (1.0 + nu))
    lame_lambda = youngs * nu / ((1.0 + nu) * (1.0 - 2.0 * nu))
    degrees = basis_degrees(order, truncation)
    per_class = [class_degrees(degrees, c) for c in range(8)]
    largest = max(sum(d.shape[0] for d in comp) for comp in per_class)
    if largest > MAX_CLASS_DOF:
        raise ValueError(f"order {order} ({truncation}) needs {largest} functions in one class; "
                         f"the limit is MAX_CLASS_DOF = {MAX_CLASS_DOF}")
    integrals = tuple(edge_integrals(size_m[d], order[d]) for d in range(3))

    class_modes, omega2, owner, column = [], [], [], []
    with _blas_threads(BLAS_THREADS):
        for c, comp_degrees in enumerate(per_class):
            stiff = class_stiffness(comp_degrees, integrals, lame_lambda, shear)
            eigval, coeff = _solve_class(stiff, density, omega2_max, n_modes)
            split = np.cumsum([d.shape[0] for d in comp_degrees])[:2]
            class_modes.append(ClassModes(
                parity_class=c, degrees=tuple(_readonly(d) for d in comp_degrees),
                coeff=tuple(_readonly(np.ascontiguousarray(part))
                            for part in np.split(coeff, split, axis=0))))
            omega2.append(eigval)
            owner.append(np.full(eigval.size, c))
            column.append(np.arange(eigval.size))
    omega2, owner, column = (np.concatenate(a) for a in (omega2, owner, column))
    rank = np.argsort(omega2, kind="stable")
    if n_modes is not None:
        rank = rank[:n_modes]
    freq_hz = np.sign(omega2[rank]) * np.sqrt(np.abs(omega2[rank])) / (2.0 * np.pi)
    return RitzModes(freq_hz=_readonly(freq_hz), parity_class=_readonly(owner[rank]),
                     column=_readonly(column[rank]), size_m=_readonly(size_m),
                     youngs_modulus_pa=youngs, poisson_ratio=nu, density_kg_m3=density,
                     order=order, truncation=truncation,
                     n_basis=3 * degrees.shape[0], class_modes=tuple(class_modes))
