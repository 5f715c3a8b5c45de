"""Coupling two damped modal sets through the residual flexibility of their truncated
modes, at every interface point (not a thesis step; docs/modal.md, "Residual-flexibility
coupling").

:func:`railvib.damped.couple_damped` ties two sets rigidly: each constraint removes a
state, so the constraints must be far fewer than the modes (thesis Sec. 3.10: a reduced
point set), and a tie of truncated sets at many points locks them. Here each side's
interface motion is its modal part plus the quasi-static motion of the modes it lacks
(its residual flexibility, known from a static solution of the whole side,
:mod:`railvib.statics`); the tie then acts as a stiffness between the two sides' modal
coordinates and removes no state.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from railvib.constraint import RANK_RTOL, fingerprint, matmul, pair_inputs
from railvib.damped import drop_unstable, paired_set
from railvib.modalset import DampedModalSet
from railvib.pencil import real_pencil_modes, real_state_basis

__all__ = ["couple_damped_flexible"]


def couple_damped_flexible(a: DampedModalSet, b: DampedModalSet, Ca, Cb, flexibility, f_max: float, *,
                           names: tuple[str, str] = ("a", "b"), a_cross=None, b_cross=None) -> DampedModalSet:
    """Couple two damped modal sets at an interface ``Ca u_a = Cb u_b`` where each side
    also moves by the residual (quasi-static) flexibility of its truncated modes.

    docs/modal.md, "Residual-flexibility coupling". Each side's interface displacement is
    its modal part plus ``R f`` (``R``: the side's static flexibility minus what its
    modes carry, at the interface rows); the interface force on ``a`` is ``mu`` (on
    ``b``: ``-mu``). Compatibility gives ``mu = -H^-1 (Ca U_a s_a - Cb U_b s_b)``,
    ``H = Ca R_a Ca^T + Cb R_b Cb^T`` (``flexibility``), so the modal state equations
    of both sides, in their real first-order form (:func:`real_state_basis`,
    ``E s' = F s + W^T f``), become::

        E s' = (F - C_W^T H^-1 C_U) s + W^T f,   C_U = [Ca U_a, -Cb U_b], C_W likewise,

    a stiffness ``H^-1`` between the two sides' modal interface motions. Unlike a rigid
    constraint it removes no state, so any number of interface points can be tied
    (every point) without locking the truncated sets; with exact residuals the complete
    coupled static flexibility equals the directly assembled one (tested), and as the
    residuals vanish (all modes kept) ``H^-1`` grows without bound: the rigid tie.
    Rows of either side away from the interface move by their residual cross
    flexibility ``R[rows] C^T mu`` too, where given (``a_cross``, ``b_cross``): their
    shapes get ``-/+ R_x H^-1 C_U`` (``a`` / ``b``), and, as inputs, the left shapes
    the same with ``C_W`` (a force there moves the interface at once). The remaining
    instantaneous terms (``R f`` at those rows and its path through the interface) are
    static and are left to the caller's static correction (:mod:`railvib.statics`).

    Parameters
    ----------
    a, b : DampedModalSet
    Ca : (n_c, a.ndof), Cb : (n_c, b.ndof) sparse or dense
        Interface selection / interpolation rows (dimensionless), row for row.
    flexibility : (n_c, n_c) float, symmetric positive definite, m/N
        ``H``, the two sides' residual flexibility at the interface rows.
    f_max : float
        Keep coupled modes with natural frequency ``|lambda| / 2 pi <= f_max`` (Hz).
    names : (str, str)
        Group prefixes, as in :func:`couple_damped`.
    a_cross, b_cross : (rows, R_x) or None
        DOF indices of that side and their residual cross flexibility to the interface
        rows, ``R[rows] C^T`` of shape (len(rows), n_c), m/N.

    Returns
    -------
    DampedModalSet
        On the DOFs of a followed by those of b.
    """
    f_max, _, Ca, Cb = pair_inputs(a, b, Ca, Cb, f_max, RANK_RTOL, names, DampedModalSet)
    n_c = Ca.shape[0]
    H = np.asarray(flexibility, float)
    if H.shape != (n_c, n_c) or not np.all(np.isfinite(H)):
        raise ValueError(f"flexibility must be a finite ({n_c}, {n_c}) matrix (m/N), one row per interface "
                         f"row; got shape {H.shape}")
    H = 0.5 * (H + H.T)
    h_eig = np.linalg.eigvalsh(H)
    if h_eig[0] <= 0.0:
        raise ValueError(f"flexibility must be positive definite: its smallest eigenvalue is {h_eig[0]:.3e} m/N "
                         f"(largest {h_eig[-1]:.3e}); a side whose modes carry all of its interface flexibility "
                         "has no residual: couple it rigidly (couple_damped)")
    sym = a.is_symmetric and b.is_symmetric
    parts = []
    for d in (a, b):
        Ur, Wr, E, F = real_state_basis(d, np.arange(d.n_modes), d.jordan_shapes, d.jordan_left,
                                         d.jordan_sigma)
        parts.append((Ur, Ur if Wr is None else Wr, E, F))
    (Ua, Wa, Ea, Fa), (Ub, Wb, Eb, Fb) = parts
    na, nb = Ea.shape[0], Eb.shape[0]
    C_U = np.hstack([matmul(Ca, Ua), -matmul(Cb, Ub)])
    C_W = C_U if sym else np.hstack([matmul(Ca, Wa), -matmul(Cb, Wb)])
    fac = sla.cho_factor(H)
    HU = sla.cho_solve(fac, C_U)
    HW = HU if sym else sla.cho_solve(fac, C_W)
    E = sla.block_diag(Ea, Eb)
    F = sla.block_diag(Fa, Fb) - C_W.T @ HU
    U = np.vstack([np.hstack([Ua, np.zeros((a.ndof, nb))]), np.hstack([np.zeros((b.ndof, na)), Ub])])
    W = U.copy() if sym else np.vstack([np.hstack([Wa, np.zeros((a.ndof, nb))]),
                                       np.hstack([np.zeros((b.ndof, na)), Wb])])
    for cross, offset, ndof, sign, side in ((a_cross, 0, a.ndof, -1.0, "a_cross"),
                                            (b_cross, a.ndof, b.ndof, 1.0, "b_cross")):
        if cross is None:
            continue
        rows, R_x = np.asarray(cross[0], dtype=np.int64), np.asarray(cross[1], float)
        if R_x.shape != (rows.size, n_c) or (rows.size and (rows.min() < 0 or rows.max() >= ndof)):
            raise ValueError(f"{side} must be (rows, R) with rows in [0, {ndof}) and R of shape "
                             f"(len(rows), {n_c}); got {rows.size} rows and R {R_x.shape}")
        U[offset + rows] += sign * (R_x @ HU)
        W[offset + rows] += sign * (R_x @ HW)
    lam, U_new, W_new, h_pencil = real_pencil_modes(E, F, U, None if sym else W, sym, w_max=2.0 * np.pi * f_max)
    health = {"modes_in": [int(a.n_modes), int(b.n_modes)], "state_size_in": [int(na), int(nb)],
              "n_constraints": int(n_c), "symmetric": bool(sym),
              "interface_flexibility_min_eigenvalue_m_n": float(h_eig[0]),
              "interface_flexibility_max_eigenvalue_m_n": float(h_eig[-1])}
    health.update(h_pencil)
    lam, U_new, W_new = drop_unstable(lam, U_new, W_new, health)
    health["state_size"] = int(E.shape[0])
    provenance = {"operation": "couple_damped_flexible", "f_max_hz": f_max, "names": list(names),
                  "n_constraints": int(n_c), "constraint_fingerprint": fingerprint(Ca, Cb)}
    return paired_set(a, b, lam, U_new, W_new, names, provenance, health)
