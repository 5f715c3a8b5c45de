"""The 3-D staggered grid of a soil layer block and its system matrices (thesis Ch. 4).

Two schemes, both 4th order in the interior on the same staggered cells
(``Grid.scheme``):

``"sbp4"`` (``ground_mesh.fd_scheme: sbp4``): the energy form of the staggered
summation-by-parts operators of :mod:`railvib.sbp` (O'Reilly et al. 2017). Each
displacement component lives on the node grid along its own axis and on the centre
grid *with the two end points* along the others, so the tangential displacements on
every face are grid DOFs::

    u: x+ (nx+1) . x- (ny+2) . x- (nz+2)     v: x- . y+ . z-     w: x- . y- . z+

Normal strains sit at (x-, y-, z-), the shear strains e_xy at (x+, y+, z-), e_xz at
(x+, y-, z+), e_yz at (x-, y+, z+). With G the strain operator (1/m), W the
quadratures of the strain points (m^3) and C Hooke's law (Pa), the nodal stiffness is
``K = G^T W C G`` (N/m) and the lumped mass ``M = rho H`` (kg), H the quadrature of the
displacement points. So K is symmetric positive semi-definite, ``K t = 0`` and
``t^T K = 0`` for the six rigid motions (Newton's third law: the internal forces of
any field sum to zero force and moment), receptances are reciprocal, the modes are
real and M-orthonormal, and the traction-free faces are natural (the SBP-SAT form of
the free boundary: ``M^-1 K = -div C grad`` plus a boundary penalty on the traction).
The closures are 2nd order on the first few points of each face.

``"w-afda"`` (the thesis' scheme, Sec. 4.4; the thesis preset's): the layout below, with the one-sided
free-surface stencils of Kristek, Moczo & Archuleta (2002).

W-AFDA layout (docs/wafda.md "Grid layout"; it reproduces the thesis' 74,070 DOFs for 38 x 77 x 8 cells):

=========  ===========================  =======================================
field      points (x, y, z)             count
=========  ===========================  =======================================
u          nodes, centres, centres      (nx+1) ny nz
v          centres, nodes, centres      nx (ny+1) nz
w          centres, centres, nodes      nx ny (nz+1)
s_xx..zz   centres, centres, centres    nx ny nz
s_xy       inner nodes, inner nodes, c  (nx-1)(ny-1) nz   (zero on free faces)
s_xz       inner nodes, c, inner nodes  (nx-1) ny (nz-1)
s_yz       c, inner nodes, inner nodes  nx (ny-1)(nz-1)
=========  ===========================  =======================================

Each normal displacement has nodes on both faces normal to it (W-AFDA). The block
occupies [0, lx] x [0, ly] x [0, lz]; z = 0 is the top face and z grows downwards.

System matrices: with sigma = H u (Hooke's law with the difference operators,
Eqs. 177-182 and 189-202) and the divergence D (Eqs. 186-188), the thesis' Eqs. 203-213
give the per-unit-volume stiffness ``K = -A12 A22^-1 A21 = -D H`` (N/m^4) and
``M = rho I``. Rows are multiplied by each displacement node's control volume
(``h`` per direction, ``h/2`` for a node on a face) to obtain nodal stiffness in N/m and
lumped mass in kg, so that point forces in N can be applied (docs/wafda.md "Units"). The row
scaling leaves the eigenpairs unchanged. K is not symmetric (the one-sided stencils of
D are not the transposes of those of H).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import reduce

import numpy as np
import scipy.sparse as sp

from railvib import sbp
from railvib import stencils as st
from railvib.material import Material

AXES = "xyz"
SCHEMES = ("sbp4", "w-afda")
"""The finite-difference schemes: energy-form staggered SBP (default) and the thesis' W-AFDA."""


def _min_cells(scheme: str) -> int:
    return sbp.MIN_CELLS if scheme == "sbp4" else st.MIN_CELLS


def check_scheme(scheme) -> str:
    """``scheme`` if it is one of :data:`SCHEMES`, else a ValueError naming the allowed ones."""
    if scheme not in SCHEMES:
        raise ValueError(f"fd_scheme must be one of {list(SCHEMES)}; got {scheme!r}")
    return scheme


@dataclass(frozen=True)
class Grid:
    """Cells and spacing of a block.

    Parameters
    ----------
    cells : tuple of int
        (nx, ny, nz) cells per direction.
    spacing : tuple of float
        (hx, hy, hz) cell size in m.
    scheme : str
        ``"sbp4"`` or ``"w-afda"`` (:data:`SCHEMES`): the DOF layout and operator.
    """

    cells: tuple
    spacing: tuple
    scheme: str = "w-afda"

    @classmethod
    def from_size(cls, size, spacing, scheme: str = "w-afda") -> "Grid":
        """The grid whose cell counts are the nearest integers to size / spacing.

        The spacing actually used (size / cells) is recorded in ``spacing``.
        """
        size = tuple(float(s) for s in size)
        spacing = tuple(float(h) for h in spacing)
        if len(size) != 3 or len(spacing) != 3:
            raise ValueError(f"size and spacing need 3 entries (x, y, z); got {size}, {spacing}")
        for name, vals in (("size", size), ("spacing", spacing)):
            for ax, val in zip(AXES, vals):
                if not (val > 0 and math.isfinite(val)):
                    raise ValueError(f"{name} in {ax} must be a positive length in m; got {val}")
        check_scheme(scheme)
        cells = tuple(max(1, int(round(s / h))) for s, h in zip(size, spacing))
        n_min = _min_cells(scheme)
        for ax, n, s, h in zip(AXES, cells, size, spacing):
            if n < n_min:
                raise ValueError(f"size {s} m at spacing {h} m gives {n} cells in {ax}; the {scheme} "
                                 f"closures need at least {n_min} (reduce the spacing)")
        return cls(cells, tuple(s / n for s, n in zip(size, cells)), scheme)

    @property
    def size(self) -> tuple:
        """Block size (L_x, L_y, L_z) in m."""
        return tuple(n * h for n, h in zip(self.cells, self.spacing))

    def field_shape(self, comp: int) -> tuple:
        """Point counts of displacement component ``comp`` (nodes along its own axis;
        centres, with the two end points for ``"sbp4"``, along the others)."""
        other = 2 if self.scheme == "sbp4" else 0
        return tuple(n + 1 if ax == comp else n + other for ax, n in enumerate(self.cells))

    @property
    def ndof(self) -> int:
        """Number of displacement DOFs of the three staggered fields."""
        return sum(math.prod(self.field_shape(c)) for c in range(3))

    def offsets(self) -> np.ndarray:
        """Start index of u, v, w in the DOF vector, shape (4,)."""
        return np.cumsum([0] + [math.prod(self.field_shape(c)) for c in range(3)])

    def axis_points(self, comp: int, axis: int) -> np.ndarray:
        """Coordinates in m along ``axis`` of the points of component ``comp``."""
        n, h = self.cells[axis], self.spacing[axis]
        if axis == comp:
            return np.arange(n + 1) * h
        centres = (np.arange(n) + 0.5) * h
        return np.concatenate([[0.0], centres, [n * h]]) if self.scheme == "sbp4" else centres

    def coords(self) -> tuple[np.ndarray, np.ndarray]:
        """Coordinates (ndof, 3) in m and component (ndof,) of every displacement DOF."""
        xyz, comp = [], []
        for c in range(3):
            g = np.meshgrid(*(self.axis_points(c, a) for a in range(3)), indexing="ij")
            xyz.append(np.column_stack([x.ravel() for x in g]))
            comp.append(np.full(xyz[-1].shape[0], c, dtype=np.int8))
        return np.vstack(xyz), np.concatenate(comp)

    def control_volume(self) -> np.ndarray:
        """Control volume in m^3 of each displacement DOF, shape (ndof,).

        W-AFDA: h per direction; h/2 along a node axis for a node on a face.
        SBP: the product of the 1-D SBP quadrature weights (the mass norm); they sum to
        the block volume for each component.
        """
        if self.scheme == "sbp4":
            ops = [sbp.operators(n, h) for n, h in zip(self.cells, self.spacing)]
            return np.concatenate([
                np.einsum("i,j,k->ijk", *[ops[a].h_nodes_m if a == c else ops[a].h_centres_m
                                          for a in range(3)]).ravel() for c in range(3)])
        vols = []
        for c in range(3):
            lens = []
            for a in range(3):
                n, h = self.cells[a], self.spacing[a]
                if a == c:
                    ell = np.full(n + 1, h)
                    ell[[0, -1]] = h / 2
                else:
                    ell = np.full(n, h)
                lens.append(ell)
            vols.append(np.einsum("i,j,k->ijk", *lens).ravel())
        return np.concatenate(vols)


def kron3(ax, ay, az) -> sp.csr_matrix:
    """Kronecker product acting on C-ordered (x, y, z) arrays."""
    return sp.kron(ax, sp.kron(ay, az, format="csr"), format="csr")


@dataclass(frozen=True)
class _Ops1D:
    nc: sp.csr_matrix        # node -> centre (n, n+1)
    nc0: sp.csr_matrix       # node -> centre, field zero on faces (n, n-1)
    cn0: sp.csr_matrix       # centre -> all nodes, field zero on faces (n+1, n)
    ci: sp.csr_matrix        # centre -> interior nodes, Eq. 200 (n-1, n)
    ef: sp.csr_matrix        # face-derivative placement, (n-1, n+1): Ef @ face selection
    cp: sp.csr_matrix        # centre -> interior nodes, plain closure (n-1, n)
    pi: sp.csr_matrix        # interior-node selector (n-1, n+1)
    ic: sp.csr_matrix        # identity on centres (n)


def _ops(n: int, h: float) -> _Ops1D:
    ci, ef = st.centre_to_interior_node(n, h, with_face_derivative=True)
    face_sel = sp.csr_matrix((np.ones(2), ([0, 1], [0, n])), shape=(2, n + 1))
    return _Ops1D(nc=st.node_to_centre(n, h), nc0=st.node_to_centre_zero_faces(n, h),
                  cn0=st.centre_to_node_zero_faces(n, h), ci=ci, ef=(ef @ face_sel).tocsr(),
                  cp=st.centre_to_interior_node(n, h, with_face_derivative=False),
                  pi=st.interior_selector(n), ic=sp.identity(n, format="csr"))


def operators(grid: Grid) -> tuple[sp.csr_matrix, sp.csr_matrix, sp.csr_matrix]:
    """Strain, shear-strain and divergence operators of the W-AFDA scheme.

    Returns
    -------
    normal : csr, shape (3 nc, ndof)
        du/dx, dv/dy, dw/dz at the cell centres (nc = nx ny nz), dimensionless per m.
    shear : csr, shape (n_xy + n_xz + n_yz, ndof)
        Engineering shear strains (du/dy + dv/dx, ...) at the shear-stress points.
    div : csr, shape (ndof, 3 nc + n_shear)
        Divergence of (s_xx, s_yy, s_zz, s_xy, s_xz, s_yz) at the displacement points, 1/m.
    """
    ox, oy, oz = (_ops(n, h) for n, h in zip(grid.cells, grid.spacing))
    nu_, nv_, nw_ = (math.prod(grid.field_shape(c)) for c in range(3))

    def row(a_u, a_v, a_w, nrows):
        blocks = [a if a is not None else sp.csr_matrix((nrows, n)) for a, n in ((a_u, nu_), (a_v, nv_), (a_w, nw_))]
        return sp.hstack(blocks, format="csr")

    ncell = math.prod(grid.cells)
    normal = sp.vstack([
        row(kron3(ox.nc, oy.ic, oz.ic), None, None, ncell),
        row(None, kron3(ox.ic, oy.nc, oz.ic), None, ncell),
        row(None, None, kron3(ox.ic, oy.ic, oz.nc), ncell),
    ], format="csr")
    # Engineering shear strains; the face-derivative term of Eq. 200 uses the
    # free-surface relations du/dy(y face) = -dv/dx (Eq. 197-198 analogues on every face).
    gxy_u = kron3(ox.pi, oy.ci, oz.ic) - kron3(ox.ef, oy.cp, oz.ic)
    gxy_v = kron3(ox.ci, oy.pi, oz.ic) - kron3(ox.cp, oy.ef, oz.ic)
    n_xy = gxy_u.shape[0]
    gxz_u = kron3(ox.pi, oy.ic, oz.ci) - kron3(ox.ef, oy.ic, oz.cp)
    gxz_w = kron3(ox.ci, oy.ic, oz.pi) - kron3(ox.cp, oy.ic, oz.ef)
    n_xz = gxz_u.shape[0]
    gyz_v = kron3(ox.ic, oy.pi, oz.ci) - kron3(ox.ic, oy.ef, oz.cp)
    gyz_w = kron3(ox.ic, oy.ci, oz.pi) - kron3(ox.ic, oy.cp, oz.ef)
    n_yz = gyz_v.shape[0]
    shear = sp.vstack([row(gxy_u, gxy_v, None, n_xy), row(gxz_u, None, gxz_w, n_xz),
                       row(None, gyz_v, gyz_w, n_yz)], format="csr")

    z = lambda r, c: sp.csr_matrix((r, c))  # noqa: E731
    div_u = sp.hstack([kron3(ox.cn0, oy.ic, oz.ic), z(nu_, ncell), z(nu_, ncell),
                       kron3(ox.pi.T, oy.nc0, oz.ic), kron3(ox.pi.T, oy.ic, oz.nc0), z(nu_, n_yz)], format="csr")
    div_v = sp.hstack([z(nv_, ncell), kron3(ox.ic, oy.cn0, oz.ic), z(nv_, ncell),
                       kron3(ox.nc0, oy.pi.T, oz.ic), z(nv_, n_xz), kron3(ox.ic, oy.pi.T, oz.nc0)], format="csr")
    div_w = sp.hstack([z(nw_, ncell), z(nw_, ncell), kron3(ox.ic, oy.ic, oz.cn0),
                       z(nw_, n_xy), kron3(ox.nc0, oy.ic, oz.pi.T), kron3(ox.ic, oy.nc0, oz.pi.T)], format="csr")
    div = sp.vstack([div_u, div_v, div_w], format="csr")
    return normal, shear, div


def stiffness_per_volume(grid: Grid, material: Material) -> sp.csr_matrix:
    """``K = -D H`` of Eq. 212 per unit volume (N/m^4), shape (ndof, ndof)."""
    lam, mu = material.lame
    normal, shear, div = operators(grid)
    ncell = math.prod(grid.cells)
    c_nn = np.array([[lam + 2 * mu, lam, lam], [lam, lam + 2 * mu, lam], [lam, lam, lam + 2 * mu]])
    hooke_n = sp.kron(sp.csr_matrix(c_nn), sp.identity(ncell), format="csr") @ normal
    hooke = sp.vstack([hooke_n, mu * shear], format="csr")
    return (-(div @ hooke)).tocsr()


def sbp_strain_operator(grid: Grid) -> tuple[sp.csr_matrix, np.ndarray]:
    """Strain operator and strain-point quadrature of the ``"sbp4"`` scheme.

    Returns
    -------
    G : csr, shape (3 n_c + n_xy + n_xz + n_yz, ndof), 1/m
        ``(e_xx, e_yy, e_zz)`` at the (x-, y-, z-) points (n_c = (nx+2)(ny+2)(nz+2)),
        then the engineering shear strains ``g_xy`` at (x+, y+, z-), ``g_xz`` at
        (x+, y-, z+), ``g_yz`` at (x-, y+, z+), each C-ordered.
    weights : ndarray (n_rows,), m^3
        Quadrature weight of each strain point (products of the 1-D SBP norms).
    """
    if grid.scheme != "sbp4":
        raise ValueError(f"sbp_strain_operator needs a grid of scheme 'sbp4'; got {grid.scheme!r}")
    ops = [sbp.operators(n, h) for n, h in zip(grid.cells, grid.spacing)]
    eye_p = [sp.identity(n + 1, format="csr") for n in grid.cells]
    eye_m = [sp.identity(n + 2, format="csr") for n in grid.cells]
    dp = [o.d_nodes_to_centres for o in ops]      # x+ -> x-
    dm = [o.d_centres_to_nodes for o in ops]      # x- -> x+
    hp = [o.h_nodes_m for o in ops]
    hm = [o.h_centres_m for o in ops]
    sizes = [math.prod(grid.field_shape(c)) for c in range(3)]

    def row(blocks):
        nrow = next(b for b in blocks if b is not None).shape[0]
        return sp.hstack([b if b is not None else sp.csr_matrix((nrow, n)) for b, n in zip(blocks, sizes)],
                         format="csr")

    w3 = lambda a, b, c: np.einsum("i,j,k->ijk", a, b, c).ravel()  # noqa: E731
    rows = [
        row([kron3(dp[0], eye_m[1], eye_m[2]), None, None]),
        row([None, kron3(eye_m[0], dp[1], eye_m[2]), None]),
        row([None, None, kron3(eye_m[0], eye_m[1], dp[2])]),
        row([kron3(eye_p[0], dm[1], eye_m[2]), kron3(dm[0], eye_p[1], eye_m[2]), None]),
        row([kron3(eye_p[0], eye_m[1], dm[2]), None, kron3(dm[0], eye_m[1], eye_p[2])]),
        row([None, kron3(eye_m[0], eye_p[1], dm[2]), kron3(eye_m[0], dm[1], eye_p[2])]),
    ]
    w_n = w3(hm[0], hm[1], hm[2])
    weights = np.concatenate([w_n, w_n, w_n, w3(hp[0], hp[1], hm[2]), w3(hp[0], hm[1], hp[2]),
                              w3(hm[0], hp[1], hp[2])])
    return sp.vstack(rows, format="csr"), weights


def _sbp_stiffness(grid: Grid, material: Material) -> sp.csr_matrix:
    """``K = G^T W C G`` in N/m (symmetric), see :func:`sbp_strain_operator`."""
    lam, mu = material.lame
    g, w = sbp_strain_operator(grid)
    n_c = math.prod(n + 2 for n in grid.cells)
    c_nn = np.array([[lam + 2 * mu, lam, lam], [lam, lam + 2 * mu, lam], [lam, lam, lam + 2 * mu]])
    gn, gs = g[: 3 * n_c], g[3 * n_c:]
    wn = sp.diags(w[:n_c])
    stress_n = sp.kron(sp.csr_matrix(c_nn), wn, format="csr") @ gn
    k = gn.T @ stress_n + mu * (gs.T @ sp.diags(w[3 * n_c:]) @ gs)
    k = ((k + k.T) * 0.5).tocsr()           # exact in exact arithmetic; removes round-off asymmetry
    k.eliminate_zeros()
    return k


def system_matrices(grid: Grid, material: Material) -> tuple[sp.csr_matrix, np.ndarray]:
    """Nodal stiffness K (N/m, csr (ndof, ndof)) and lumped mass (kg, (ndof,)) of a block
    of ``material`` (:class:`railvib.material.Material`: E, nu, rho).

    ``"sbp4"``: K symmetric (:func:`sbp_strain_operator`), M the SBP norm times rho.
    ``"w-afda"``: K non-symmetric (thesis Eqs. 203-213, rows times the control volumes).
    """
    if grid.scheme == "sbp4":
        return _sbp_stiffness(grid, material), material.density_kg_m3 * grid.control_volume()
    vol = grid.control_volume()
    k = sp.diags(vol) @ stiffness_per_volume(grid, material)
    return k.tocsr(), material.density_kg_m3 * vol


def asymmetry(k: sp.spmatrix, m_diag: np.ndarray) -> float:
    """``||A - A^T||_F / ||A||_F`` with ``A = M^-1/2 K M^-1/2``: 0 for a symmetric system."""
    s = sp.diags(1.0 / np.sqrt(m_diag))
    a = (s @ k @ s).tocsr()
    return float(sp.linalg.norm(a - a.T) / sp.linalg.norm(a))


# ----------------------------------------------------------------------- symmetry
def mirror_map(grid: Grid, axis: int) -> tuple[np.ndarray, np.ndarray]:
    """The reflection x_axis -> l_axis - x_axis as a signed permutation of the DOFs.

    Returns ``(perm, sign)`` such that the reflected field is ``v[perm] * sign``.
    The component along ``axis`` changes sign.
    """
    perm, sign = [], []
    off = grid.offsets()
    for c in range(3):
        shape = grid.field_shape(c)
        idx = np.arange(math.prod(shape)).reshape(shape)
        perm.append(np.flip(idx, axis=axis).ravel() + off[c])
        sign.append(np.full(idx.size, -1.0 if c == axis else 1.0))
    return np.concatenate(perm), np.concatenate(sign)


def symmetry_classes(grid: Grid, axes=(0, 1, 2)) -> list[tuple[tuple, sp.csc_matrix]]:
    """Orthonormal bases of the mirror-symmetry classes of a homogeneous block.

    A homogeneous block commutes with the reflections about its mid-planes, so its
    eigenproblem splits into 2^len(axes) independent classes. Each class is labelled
    by the parities (+1 symmetric, -1 antisymmetric) under each reflection.

    Returns
    -------
    list of (parities, Q)
        Q is (ndof, n_class) with orthonormal columns (entries +-1/sqrt(orbit size)).
    """
    ndof = grid.ndof
    maps = [mirror_map(grid, a) for a in axes]
    # all group elements: compositions of the chosen reflections
    elems = []
    for bits in np.ndindex(*(2,) * len(axes)):
        perm, sign = np.arange(ndof), np.ones(ndof)
        for b, (p, s) in zip(bits, maps):
            if b:
                perm, sign = p[perm], s[perm] * sign
        elems.append((bits, perm, sign))
    orbit_min = reduce(np.minimum, [e[1] for e in elems])
    reps = np.flatnonzero(orbit_min == np.arange(ndof))
    out = []
    for parities in np.ndindex(*(2,) * len(axes)):
        eps = [1 - 2 * p for p in parities]
        rows, vals = [], []
        for bits, perm, sign in elems:
            chi = np.prod([e if b else 1 for e, b in zip(eps, bits)])
            # reflected basis vector e_rep -> sign * e_{perm^-1 ...}: with v' = v[perm]*sign,
            # the image of e_i is sign[j] e_j at the j with perm[j] = i.
            rows.append(perm[reps])
            vals.append(chi * sign[reps])
        r = np.concatenate(rows)
        c = np.tile(np.arange(reps.size), len(elems))
        q = sp.csc_matrix((np.concatenate(vals), (r, c)), shape=(ndof, reps.size))
        q.sum_duplicates()
        q.eliminate_zeros()
        norms = np.sqrt(np.asarray(q.multiply(q).sum(axis=0)).ravel())
        keep = norms > 1e-12
        q = (q[:, keep] @ sp.diags(1.0 / norms[keep])).tocsc()
        out.append((tuple(eps), q))
    return out
