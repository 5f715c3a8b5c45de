"""Unit impulse responses (and receptances) from modal sets (thesis Secs. 3.3 and 3.6).

For a :class:`~railvib.modalset.ModalSet` (undamped, Eq. 33; non-symmetric sets
use the left shapes on the input side, docs/modal.md)::

    h_ij(t) = sum_r phi_ri psi_rj sin(omega_r t) / omega_r          (-> phi psi t for omega_r = 0)

For a :class:`~railvib.modal.DampedModalSet` (Eq. 125)::

    h_ij(t) = 2 Re sum_r u_ri w_rj exp(lambda_r t) + sum_s phi^J_si psi^J_sj t exp(sigma_s t)

``h`` is the displacement (m) at output DOF i for a unit impulse (1 N s) at input
DOF j, for ``t >= 0``; ``h = 0`` for ``t < 0`` (causal). The velocity responses
(m/s per N s) are the time derivatives; for an undamped or damped set the
velocity jumps to ``sum_r phi_ri psi_rj`` (the mass-inverse restricted to the
modes) at ``t = 0+``.

Cost: O(n_out n_in n_modes n_t), evaluated in time chunks so that the temporary
``(n_modes, chunk)`` array stays below ~32 MB.
"""

from __future__ import annotations

import numpy as np

from railvib.modal import DampedModalSet
from railvib.modalset import ModalSet

__all__ = ["impulse_response", "velocity_impulse_response", "receptance"]

_CHUNK_ELEMENTS = 2_000_000


def _dofs(ms, dofs, name: str) -> np.ndarray:
    if isinstance(dofs, str):
        return ms.group(dofs)
    idx = np.asarray(dofs)
    if idx.ndim == 0:
        idx = idx.reshape(1)
    if idx.ndim != 1 or (idx.size and not np.issubdtype(idx.dtype, np.integer)):
        raise ValueError(f"{name} must be a 1-D array of integer DOF indices or a group name; got {dofs!r}")
    idx = idx.astype(np.int64)
    if idx.size and (idx.min() < 0 or idx.max() >= ms.ndof):
        bad = idx[(idx < 0) | (idx >= ms.ndof)]
        raise ValueError(f"{name} must lie in 0..{ms.ndof - 1}; got out-of-range indices {bad[:5].tolist()}")
    return idx


def _times(t, name: str = "t") -> np.ndarray:
    t = np.asarray(t, dtype=float)
    if t.ndim == 0:
        t = t.reshape(1)
    if t.ndim != 1 or not np.all(np.isfinite(t)):
        raise ValueError(f"{name} must be a 1-D array of finite times in s; got shape {t.shape}")
    return t


def _pairs(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """(n_out, n) x (n_in, n) -> (n_out * n_in, n) products A[o, r] B[i, r]."""
    return (A[:, None, :] * B[None, :, :]).reshape(A.shape[0] * B.shape[0], A.shape[1])


def _response(ms, out_dofs, in_dofs, t, derivative: int) -> np.ndarray:
    if not isinstance(ms, (ModalSet, DampedModalSet)):
        raise TypeError(f"ms must be a ModalSet or DampedModalSet; got {type(ms).__name__}")
    out = _dofs(ms, out_dofs, "out_dofs")
    inp = _dofs(ms, in_dofs, "in_dofs")
    t = _times(t)
    n_out, n_in, nt = out.size, inp.size, t.size
    res = np.zeros((n_out * n_in, nt))
    causal = t >= 0
    tc = np.where(causal, t, 0.0)
    if isinstance(ms, ModalSet):
        P = _pairs(ms.shapes[out], ms.left[inp])
        w = ms.omega_rad_s
        step = max(1, _CHUNK_ELEMENTS // max(1, w.size))
        for s in range(0, nt, step):
            tt = tc[s:s + step]
            if derivative == 0:
                g = tt[None, :] * np.sinc(np.outer(w, tt) / np.pi)   # sin(w t)/w, -> t for w = 0
            else:
                g = np.cos(np.outer(w, tt))
            res[:, s:s + step] = P @ g
    else:
        lam = ms.eigenvalues
        P = _pairs(ms.shapes[out], ms.left[inp])
        Pr, Pi = np.ascontiguousarray(P.real), np.ascontiguousarray(P.imag)
        PJ = _pairs(ms.jordan_shapes[out], ms.jordan_left[inp])
        sig = ms.jordan_sigma
        step = max(1, _CHUNK_ELEMENTS // max(1, lam.size + sig.size))
        for s in range(0, nt, step):
            tt = tc[s:s + step]
            e = np.exp(np.outer(lam, tt))
            if derivative:
                e *= lam[:, None]
            block = 2.0 * (Pr @ e.real - Pi @ e.imag)
            if sig.size:
                ej = np.exp(np.outer(sig, tt))
                gj = tt[None, :] * ej if derivative == 0 else (1.0 + np.outer(sig, tt)) * ej
                block += PJ @ gj
            res[:, s:s + step] = block
    res[:, ~causal] = 0.0
    return res.reshape(n_out, n_in, nt)


def impulse_response(ms, out_dofs, in_dofs, t) -> np.ndarray:
    """Displacement unit impulse response functions h_ij(t).

    Parameters
    ----------
    ms : ModalSet or DampedModalSet
    out_dofs : array of int (n_out,) or str
        Response DOFs (indices into the kept DOFs, or a group name).
    in_dofs : array of int (n_in,) or str
        Excitation DOFs.
    t : array, shape (n_t,)
        Times in s; ``h = 0`` for ``t < 0``.

    Returns
    -------
    ndarray, shape (n_out, n_in, n_t)
        Displacement in m per unit impulse (N s).
    """
    return _response(ms, out_dofs, in_dofs, t, 0)


def velocity_impulse_response(ms, out_dofs, in_dofs, t) -> np.ndarray:
    """Velocity unit impulse response functions dh_ij/dt (m/s per N s).

    Same arguments and shape as :func:`impulse_response`; the value at ``t = 0`` is
    the right-hand limit ``t -> 0+``.
    """
    return _response(ms, out_dofs, in_dofs, t, 1)


def receptance(ms, out_dofs, in_dofs, freq_hz) -> np.ndarray:
    """Displacement frequency response H_ij(omega) = U_i / F_j (m/N), e^{i omega t} convention.

    ModalSet: ``sum_r phi_ri psi_rj / (omega_r^2 - omega^2)`` (infinite at resonance).
    DampedModalSet: ``sum_r [u w / (i omega - lambda) + conj(u w) / (i omega - conj(lambda))]
    + sum_s phi psi / (i omega - sigma)^2`` (the Fourier transform of h).

    Parameters
    ----------
    ms : ModalSet or DampedModalSet
    out_dofs, in_dofs : array of int or str
    freq_hz : array, shape (n_f,)
        Frequencies in Hz (nonzero where rigid modes are present).

    Returns
    -------
    ndarray, shape (n_out, n_in, n_f), complex
    """
    if not isinstance(ms, (ModalSet, DampedModalSet)):
        raise TypeError(f"ms must be a ModalSet or DampedModalSet; got {type(ms).__name__}")
    out = _dofs(ms, out_dofs, "out_dofs")
    inp = _dofs(ms, in_dofs, "in_dofs")
    f = _times(freq_hz, "freq_hz")
    om = 2.0 * np.pi * f
    P = _pairs(ms.shapes[out], ms.left[inp])
    if isinstance(ms, ModalSet):
        with np.errstate(divide="ignore"):
            g = 1.0 / (ms.omega_rad_s[:, None] ** 2 - om[None, :] ** 2)
        H = (P @ g).astype(complex)
    else:
        s = 1j * om[None, :]
        lam = ms.eigenvalues[:, None]
        H = P @ (1.0 / (s - lam)) + np.conj(P) @ (1.0 / (s - np.conj(lam)))
        if ms.n_jordan:
            PJ = _pairs(ms.jordan_shapes[out], ms.jordan_left[inp])
            H = H + PJ @ (1.0 / (s - ms.jordan_sigma[:, None]) ** 2)
    return H.reshape(out.size, inp.size, f.size)
