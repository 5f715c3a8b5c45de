"""Rayleigh damping of undamped modes: ``C = alpha M + beta K`` (thesis Sec. 3.5).

Each undamped mode becomes one or two damped entries of a
:class:`~railvib.modalset.DampedModalSet` in closed form (Eq. 100); no eigenproblem is
solved. Non-proportional damping (dampers) is added afterwards by
:func:`railvib.damped.add_dampers`.
"""

from __future__ import annotations

import numpy as np

from railvib._checks import instance_of, nonnegative
from railvib.modalset import DampedModalSet, ModalSet

__all__ = ["damp", "CRITICAL_RTOL"]

#: A mode is treated as critically damped (a Jordan pair) when the half-split
#: |lambda_1 - lambda_2| / 2 of its two eigenvalues is <= CRITICAL_RTOL * c_r.
CRITICAL_RTOL = 1e-6


def _scaled_columns(X: np.ndarray, src: np.ndarray, scale: np.ndarray, chunk: int = 2048) -> np.ndarray:
    """``X[:, src] * scale`` (complex) in row blocks: one output allocation, no
    temporary of the size of X."""
    out = np.empty((X.shape[0], src.size), complex)
    for r in range(0, X.shape[0], chunk):
        out[r:r + chunk] = X[r:r + chunk, src] * scale
    return out


def damp(ms: ModalSet, *, beta_s: float, alpha_1_s: float = 0.0) -> DampedModalSet:
    """Rayleigh damping ``C = alpha M + beta K`` on undamped modes (thesis Sec. 3.5).

    With ``alpha = alpha_1_s`` and ``beta = beta_s``, each mode has
    ``c_r = alpha + beta omega_r^2`` (= 2 zeta_r omega_r) and roots of
    ``lambda^2 + c_r lambda + omega_r^2 = 0``:

    * underdamped (zeta < 1): ``lambda = -c/2 + i omega_d``,
      ``u* = phi / sqrt(2 i omega_d)`` (Eq. 100), ``w* = psi / sqrt(2 i omega_d)``;
    * overdamped (zeta > 1, including rigid modes when alpha > 0): two real
      eigenvalues ``lambda = -c/2 +- delta``, ``delta = sqrt(c^2/4 - omega^2)``,
      each stored once with ``u* = phi / sqrt(2 (2 lambda + c))`` (complex sqrt;
      the extra 1/sqrt(2) of a real entry, see :class:`DampedModalSet`); their sum is
      ``phi psi^T (e^{lambda_1 t} - e^{lambda_2 t}) / (2 delta)``;
    * critically damped to within ``delta <= CRITICAL_RTOL * c`` and undamped rigid
      modes (omega = 0 = c): a Jordan pair, ``h = phi psi^T t exp(-c t / 2)``
      (``phi psi^T t`` for rigid modes, Eq. 33).

    Parameters
    ----------
    ms : ModalSet
        Undamped modes (rigid modes must have ``freq_hz == 0`` exactly to be
        treated as rigid; a tiny positive frequency is used as given).
    beta_s : float
        Stiffness-proportional coefficient beta, s (thesis' "damping ratio 0.0004 s"),
        >= 0 (keyword only, as the config's ``rayleigh_beta_s``).
    alpha_1_s : float
        Mass-proportional coefficient alpha, 1/s, >= 0; default 0 (keyword only, as the
        config's ``rayleigh_alpha_1_s``).

    Returns
    -------
    DampedModalSet
    """
    instance_of(ms, ModalSet, "ms")
    beta = nonnegative(beta_s, "beta_s", "s")
    alpha = nonnegative(alpha_1_s, "alpha_1_s", "1/s")
    w = ms.omega_rad_s
    k = w ** 2
    c = alpha + beta * k
    disc = c * c - 4.0 * k          # (lambda_1 - lambda_2)^2
    half_split = 0.5 * np.sqrt(np.abs(disc))
    jordan = half_split <= CRITICAL_RTOL * c
    jordan |= (c == 0.0) & (k == 0.0)
    under = (disc < 0) & ~jordan
    over = (disc > 0) & ~jordan
    phi, psi = ms.shapes, ms.left
    # the entries in mode order: one per underdamped mode, two per overdamped one
    src, lam, scale = [], [], []
    for r in range(ms.n_modes):
        if under[r]:
            wd = half_split[r]
            src.append(r)
            lam.append(complex(-0.5 * c[r], wd))
            scale.append(1.0 / np.sqrt(2j * wd))
        elif over[r]:
            for sign in (+1.0, -1.0):
                lr = -0.5 * c[r] + sign * half_split[r]
                src.append(r)
                lam.append(complex(lr, 0.0))
                scale.append(1.0 / np.sqrt(complex(2.0 * (2.0 * lr + c[r]))))
    src = np.asarray(src, dtype=np.int64)
    lam_arr, scale = np.asarray(lam, dtype=complex), np.asarray(scale, dtype=complex)
    n = src.size
    # (2 lambda + c) s^2 = 1 for an oscillatory entry, 2 (2 lambda + c) s^2 = 1 for a real one
    fac = np.where(lam_arr.imag == 0, 2.0, 1.0)
    norm_err = float(np.abs((2 * lam_arr + c[src]) * fac * scale * scale - 1.0).max()) if n else 0.0
    U = _scaled_columns(phi, src, scale)
    W = None if ms.is_symmetric else _scaled_columns(psi, src, scale)
    jl = None if ms.is_symmetric else psi[:, jordan].real.copy()
    zeta = np.divide(c, 2 * w, out=np.full_like(c, np.inf), where=w > 0)
    health = {"modes_in": int(ms.n_modes), "modes_kept": int(ms.n_modes), "n_entries": int(n),
              "n_oscillatory": int(under.sum()), "n_overdamped_modes": int(over.sum()),
              "n_real_eigenvalues": int(2 * over.sum()), "n_jordan": int(jordan.sum()),
              "n_rigid": int(np.count_nonzero(jordan & (k == 0))),
              "zeta_min": float(zeta.min()) if zeta.size else None,
              "zeta_max_finite": float(zeta[np.isfinite(zeta)].max()) if np.isfinite(zeta).any() else None,
              "normalisation_error": float(norm_err), "orthogonality_error": 0.0}
    attrs = ms.derived_attrs({"operation": "damp", "beta_s": beta, "alpha_1_s": alpha, "input": ms.provenance},
                             health)
    return DampedModalSet(eigenvalues=lam_arr, shapes=U, left_shapes=W,
                          jordan_shapes=phi[:, jordan].real.copy(), jordan_left_shapes=jl,
                          jordan_sigma=-0.5 * c[jordan], coords=ms.coords, component=ms.component,
                          groups=ms.groups, mass_kg=ms.mass_kg, attrs=attrs)

