"""Damped track modes: Rayleigh damping plus the rail-pad (and USP/UBM) dampers.

Thesis Sec. 5.3: "Rail pad damping value is not inserted in finite element
model and the effect of rail pad damping is modeled by modifying the damped
system following modal coupling formulations presented in Chapter 3. The
damping of the track model is applied as proportional Rayleigh damping."
So: :func:`railvib.modal.damp` with the track's beta (0.0004 s, Sec. 6.1.1),
then :func:`railvib.modal.add_dampers` with the pad dampers of
:func:`rail_pad_dampers` (Table 7-2 / 7-10 pad damping per rail seat, split
over its springs like the stiffness).
"""

from __future__ import annotations

import numpy as np

from railvib import h5io
from railvib.modalset import ModalSet
from railvib.track.assemble import assemble_track, pad_damper_matrix, pad_layout
from railvib.track.spec import TrackSpec


def _checked_spec(modes: ModalSet, track) -> TrackSpec:
    spec = TrackSpec.from_config(track)
    got = (modes.attrs.get("provenance") or {}).get("config_hash")
    want = h5io.config_hash(spec.to_config())
    if got is not None and got != want:
        raise ValueError(f"the modes were computed for another track (config hash {got}, this track {want})")
    return spec


def rail_pad_dampers(modes: ModalSet, track) -> tuple[np.ndarray, np.ndarray]:
    """Rail-pad damper selection on the kept DOFs of ``modes`` and coefficients.

    Uses the groups "pad_rail" and "pad_sleeper" written by
    :func:`railvib.track.track_modes` (one entry per pad spring) and
    :func:`railvib.track.pad_layout` for the coefficients; no re-assembly.

    Returns
    -------
    c_sel : ndarray (n_d, modes.ndof)
        +1 at the rail DOF, -1 at the sleeper-top DOF of each spring.
    c_n_s_m : ndarray (n_d,)
    """
    spec = _checked_spec(modes, track)
    plus, minus = modes.group("pad_rail"), modes.group("pad_sleeper")
    y = modes.coords[modes.group("rail"), 1]
    _, _, _, c = pad_layout(spec, y)
    if c.size != plus.size:
        raise ValueError(f"{plus.size} pad springs in the modes but {c.size} in the track")
    c_sel = np.zeros((plus.size, modes.ndof))
    c_sel[np.arange(plus.size), plus] = 1.0
    c_sel[np.arange(plus.size), minus] = -1.0
    return c_sel, c


def damp_track(modes: ModalSet, track, *, beta_s: float, alpha_1_s: float = 0.0, dampers=("rail_pad",)):
    """Damped modes of the track (Rayleigh + discrete dampers).

    Parameters
    ----------
    modes : ModalSet
        From :func:`railvib.track.track_modes` for the same ``track``.
    track : dict or TrackSpec
    beta_s : float
        Stiffness-proportional Rayleigh coefficient beta of ``C = alpha M + beta K``, s
        (thesis: 0.0004 s); keyword only.
    alpha_1_s : float
        Mass-proportional Rayleigh coefficient alpha, 1/s; default 0; keyword only.
    dampers : sequence of str
        Any of "rail_pad", "under_sleeper_pad", "under_ballast_mat" (the latter
        two need their layer in the track; they re-assemble the track once to
        get the interpolated damper rows, normal direction only).

    Returns
    -------
    railvib.modal.DampedModalSet
    """
    from railvib import modal

    spec = _checked_spec(modes, track)
    dms = modal.damp(modes, beta_s=beta_s, alpha_1_s=alpha_1_s)
    rows, coef = [], []
    for name in dampers:
        if name == "rail_pad":
            c_sel, c = rail_pad_dampers(modes, spec)
        else:
            _, _, dofs = assemble_track(spec)
            if dofs.kept.size != modes.ndof:
                raise ValueError("the re-assembled track does not match the modes' kept DOFs")
            c_sel, c = pad_damper_matrix(spec, dofs, name)
        rows.append(c_sel)
        coef.append(c)
    if not rows:
        return dms
    return modal.add_dampers(dms, np.vstack(rows), np.concatenate(coef))
