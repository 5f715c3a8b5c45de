"""Undamped modes of the half track as a :class:`railvib.modalset.ModalSet`."""

from __future__ import annotations

import logging
import math
import time

import numpy as np
import scipy.sparse as sp

from railvib import h5io
from railvib.modalset import ModalSet
from railvib.track.assemble import assemble_track
from railvib.track.spectrum import Factor, band_modes, rcm_envelope
from railvib.track.spec import TrackSpec, sleeper_layout

log = logging.getLogger(__name__)


def track_modes(track, f_max_hz: float, *, shift_hz: float = 0.5, dense_limit: int = 500,
                slice_modes: int = 300, backend: str = "auto") -> ModalSet:
    """Undamped modes of the track up to ``f_max_hz`` (Hz) on the kept DOFs.

    Parameters
    ----------
    track : dict or TrackSpec
        The track config section (see :data:`railvib.track.DEFAULT_TRACK`).
    f_max_hz : float
        Highest natural frequency kept (Hz).
    shift_hz : float
        The solver's lower bound is ``-(2 pi shift_hz)^2`` (slightly negative).
    dense_limit, slice_modes : int
        Passed to :func:`railvib.track.spectrum.band_modes`.
    backend : str
        Sparse factorisation: "pardiso" (pypardiso, the ``fast`` extra), "superlu",
        or "auto" (pardiso when installed).

    Returns
    -------
    ModalSet
        ``shapes`` mass-normalised over the full model, on the kept DOFs
        (groups "rail", "interface", "pad_sleeper", USP/UBM ends, "receivers");
        ``coords`` with z downwards from the ground surface (track at z < 0);
        ``mass_kg`` the lumped mass of each kept DOF; ``attrs["provenance"]``
        the completed config and its hash, ``attrs["health"]`` DOF counts,
        modes kept, M-orthonormality error, residual and timings.
    """
    try:
        f_max_hz = float(f_max_hz)
    except (TypeError, ValueError):
        raise ValueError(f"f_max_hz = {f_max_hz!r} is not a number") from None
    if not (f_max_hz > 0 and math.isfinite(f_max_hz)):
        raise ValueError(f"f_max_hz = {f_max_hz!r} must be a positive frequency in Hz")
    spec = TrackSpec.from_config(track)
    t0 = time.perf_counter()
    K, M, dofs = assemble_track(spec)
    t_asm = time.perf_counter() - t0
    log.info("track assembled: %d solid nodes, %d elements (%s), %d DOFs, %d kept (%.1f s)",
             dofs.summary["n_solid_nodes"], dofs.summary["n_elements"],
             ", ".join(f"{k} {v['elements']}" for k, v in dofs.summary["blocks"].items()),
             dofs.summary["n_dofs"], dofs.summary["n_kept"], t_asm)
    tk = dofs.T[dofs.kept].tocsr()
    res = band_modes(K, M, (2 * np.pi * f_max_hz) ** 2, lam_shift=-(2 * np.pi * shift_hz) ** 2,
                     project=lambda q: tk @ q, dense_limit=dense_limit, slice_modes=slice_modes,
                     backend=backend)
    freq = np.sqrt(np.maximum(res.eigenvalues, 0.0)) / (2 * np.pi)
    cfg = spec.to_config()
    n_sl, end_bay = sleeper_layout(spec.length_m, spec.sleeper_spacing_m, spec.sleeper_length_m)
    layers = {"sleeper_layout": {"count": n_sl, "end_bay_m": end_bay}}
    if spec.under_sleeper_pad is not None:
        layers["under_sleeper_pad_bedding_modulus_n_m3"] = (
            spec.under_sleeper_pad.stiffness_n_m / (spec.sleeper_width_m * spec.sleeper_length_m))
    if spec.under_ballast_mat is not None:
        layers["under_ballast_mat_bedding_modulus_n_m3"] = spec.under_ballast_mat.stiffness_n_m / (
            spec.layers[0].bottom_width_m * spec.under_ballast_mat.reference_length_m)
    health = {**dofs.summary, **{f"eig_{k}": v for k, v in res.health.items()},
              "modes_kept": int(freq.size), "f_max_hz": f_max_hz,
              "m_orthonormality_error": res.health.get("orth_error"),
              "assembly_seconds": t_asm, "total_seconds": time.perf_counter() - t0,
              "lowest_freq_hz": float(freq[0]) if freq.size else None}
    attrs = {"provenance": {"stage": "track_modes", "track": cfg, "config_hash": h5io.config_hash(cfg),
                            "f_max_hz": f_max_hz},
             "health": health,
             "model": {"rail_beam": spec.rail_beam, "rail_dofs": "w (down), theta (bending) per node",
                       "pads": "vertical springs, pad stiffness split equally over rail nodes on a sleeper",
                       "solids": "skfem ElementHex1, 2x2x2 Gauss, consistent mass",
                       "sleeper_support": "resting on the top layer, no crib ballast",
                       "z": "downwards from the ground surface; track at z < 0",
                       **layers,
                       "groups_note": ("rail and interface include the clamped end nodes (zero rows) and "
                                       "u_x at x = 0 (zero rows); interface ordered (y, x, component)")}}
    return ModalSet(freq_hz=freq, shapes=res.vectors, coords=dofs.coords[dofs.kept],
                    component=np.minimum(dofs.component[dofs.kept], 2), groups=dofs.groups,
                    mass_kg=dofs.mass_kg, attrs=attrs)


def _track_factor(spec: TrackSpec):
    """The FE track's stiffness factor and its kept-DOF map: ``(fac, tk, dofs)``."""
    t0 = time.perf_counter()
    K, _, dofs = assemble_track(spec)
    tk = dofs.T[dofs.kept].tocsr()                # kept DOFs from the independent ones
    # K is positive definite: LDL^T without pivoting, in the ordering with the smaller
    # factor (SuperLU's COLAMD took 4.5 min on the default reference track)
    fac = Factor(K, "superlu", inertia=False, ordering="mmd", spd=True)
    bound = 2 * rcm_envelope(K) + K.shape[0]
    if fac.fill > bound:
        fac = Factor(K, "superlu", inertia=False, ordering="rcm", spd=True)
    log.info("track static factor: %d DOFs, ordering %s, L + U %.3g entries (%.1f s)",
             K.shape[0], fac.ordering, fac.fill, time.perf_counter() - t0)
    return fac, tk, dofs


def _solve_columns(fac, rhs: np.ndarray) -> np.ndarray:
    X = np.empty_like(rhs)
    for j in range(0, rhs.shape[1], 16):          # SuperLU: 16-32 right-hand sides per call are
        X[:, j:j + 16] = fac.solve(np.ascontiguousarray(rhs[:, j:j + 16]))  # fastest per column
    return X


def rail_static_flexibility(track) -> np.ndarray:
    """Static flexibility of the vertical rail DOFs of the full FE track, m/N.

    ``F[i, j]`` = vertical rail displacement at node i per unit vertical force at node j
    (group "rail" order; the clamped end nodes give zero rows and columns), from one
    sparse LU of the constrained stiffness. With the kept modes' part subtracted
    (:func:`rail_residual_flexibility`) it is the static correction for the truncated
    track modes (residual flexibility of free-interface component-mode synthesis,
    MacNeal 1971): the rail-pad and local rail compliance that modes to a few tens of
    Hz cannot carry.
    """
    F_rr, _, _ = track_static_flexibility(track, None)
    return F_rr


def track_static_flexibility(track, rows) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
    """The FE track's static flexibility at its rail and at constraint combinations, m/N.

    Parameters
    ----------
    track : dict or TrackSpec
    rows : sparse (n_c, n_kept) or None
        Combinations ``C u`` of the kept DOFs (the track-ground ties,
        :func:`railvib.system.track_ground_constraints`' ``Ct``).

    Returns
    -------
    F_rr : (n_rail, n_rail)
        Vertical rail DOFs (group "rail" order) per unit vertical rail force.
    F_rc : (n_rail, n_c) or None
        Rail displacement per unit generalised force ``C^T`` of each row.
    F_cc : (n_c, n_c) or None
        ``C u`` per unit generalised force of each row.
    """
    spec = TrackSpec.from_config(track)
    fac, tk, dofs = _track_factor(spec)
    rail = np.asarray(dofs.groups["rail"])
    B = tk[rail]                                  # (n_rail, n_q): rail DOFs from q
    blocks = [B] if rows is None else [B, sp.csr_matrix(rows) @ tk]
    R = sp.vstack(blocks, format="csr")
    X = _solve_columns(fac, R.T.toarray())
    F = np.asarray(R @ X)
    F = 0.5 * (F + F.T)
    n = rail.size
    if rows is None:
        return F, None, None
    return F[:n, :n], F[:n, n:], F[n:, n:]


def rail_residual_flexibility(modes: ModalSet, flexibility: np.ndarray) -> np.ndarray:
    """``F - Phi_rail Omega^-2 Phi_rail^T``: the rail flexibility the kept modes miss, m/N."""
    rail = modes.group("rail")
    phi = modes.shapes[rail]
    w2 = (2 * np.pi * modes.freq_hz) ** 2
    if np.any(w2 <= 0):
        raise ValueError("the track modes contain rigid-body modes; the residual flexibility needs a fixed track")
    R = np.asarray(flexibility, float) - (phi / w2) @ phi.T
    return 0.5 * (R + R.T)
