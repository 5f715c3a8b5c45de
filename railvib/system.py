"""Track-ground coupling (thesis Sec. 5.4, Figure 5-13) and the coupled system's IRFs (Sec. 5.5).

The damped ground (with its absorbing dampers) and the damped track (with its rail-pad
dampers) are coupled by :func:`railvib.modal.couple_damped` at the track's bottom
surface: each selected ground surface DOF (component c at (x, y), z = 0) equals the
track's bottom displacement of the same component interpolated bilinearly at (x, y)
on the track's (structured) bottom node grid. Either, as in Sec. 3.10, rigidly at a
reduced point set (:func:`railvib.lattice.thin_points`, spacing
``constraint_spacing_m``), fewer than the modes of either side; or at every ground
surface DOF under the track through both sides' residual flexibility
(:func:`railvib.flexcouple.couple_damped_flexible`; config
``ground_mesh.track_ground_ties: all``).

Coordinates: x lateral from the track centre line (symmetry plane x = 0), y along the
track, z DOWNWARDS from the ground surface, in m; displacements positive along the axes.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from railvib.lattice import thin_points

__all__ = ["track_ground_constraints", "couple_track_ground", "residual_tie_flexibilities", "ModalIRF",
           "modal_irf"]


def _grid_index(coords: np.ndarray, comp: np.ndarray, tol: float = 1e-6):
    xs = np.unique(np.round(coords[:, 0] / tol) * tol)
    ys = np.unique(np.round(coords[:, 1] / tol) * tol)
    ix = np.searchsorted(xs, np.round(coords[:, 0] / tol) * tol)
    iy = np.searchsorted(ys, np.round(coords[:, 1] / tol) * tol)
    return xs, ys, ix, iy


def _bracket(grid: np.ndarray, v: float):
    j = int(np.clip(np.searchsorted(grid, v) - 1, 0, grid.size - 2))
    t = (v - grid[j]) / (grid[j + 1] - grid[j])
    return j, float(np.clip(t, 0.0, 1.0))


def track_ground_constraints(ground, track, *, constraint_spacing_m: float | None,
                             ground_group: str = "track_interface", track_group: str = "interface"):
    """Rows ``Cg``, ``Ct`` with ``Cg u_ground = Ct u_track`` at the track-ground interface.

    Parameters
    ----------
    ground : ModalSet or DampedModalSet
        Has group ``ground_group``: its surface DOFs under the track footprint.
    track : ModalSet or DampedModalSet
        Has group ``track_group``: all three components at every node of its bottom
        surface (z = 0), on a tensor grid in (x, y).
    constraint_spacing_m : float or None
        Reduced point set (Sec. 3.10): per component, the ground DOFs nearest to a
        lattice of this spacing over the footprint; None constrains every ground DOF
        under the track.

    Returns
    -------
    Cg : csr (n_c, ground.ndof), selection (dimensionless)
    Ct : csr (n_c, track.ndof), bilinear interpolation weights (dimensionless)
    """
    gi = ground.group(ground_group)
    ti = track.group(track_group)
    tc, tcomp = track.coords[ti], track.component[ti]
    if np.abs(tc[:, 2]).max(initial=0.0) > 1e-6:
        raise ValueError("the track interface group must lie on z = 0 (the track bottom)")
    xs, ys, ix, iy = _grid_index(tc, tcomp)
    table = -np.ones((xs.size, ys.size, 3), dtype=np.int64)
    table[ix, iy, tcomp] = ti
    if np.any(table < 0):
        raise ValueError(f"track group {track_group!r} is not a full (x, y) grid with 3 components: "
                         f"{int(np.count_nonzero(table < 0))} of {table.size} entries missing")
    gc = ground.coords[gi]
    inside = ((gc[:, 0] <= xs[-1] + 1e-9) & (gc[:, 0] >= xs[0] - 1e-9)
              & (gc[:, 1] >= ys[0] - 1e-9) & (gc[:, 1] <= ys[-1] + 1e-9) & (np.abs(gc[:, 2]) < 1e-6))
    gi = gi[inside]
    if gi.size == 0:
        raise ValueError(f"no ground DOF of group {ground_group!r} lies under the track footprint "
                         f"(x <= {xs[-1]:.3g} m, z = 0)")
    keep = thin_points(ground.coords[gi], ground.component[gi], (0, 1), constraint_spacing_m)
    gi = gi[keep]
    rows_t, cols_t, vals_t = [], [], []
    for r, g in enumerate(gi):
        x, y, _ = ground.coords[g]
        c = int(ground.component[g])
        jx, tx = _bracket(xs, x)
        jy, ty = _bracket(ys, y)
        for dx, wx in ((0, 1 - tx), (1, tx)):
            for dy, wy in ((0, 1 - ty), (1, ty)):
                w = wx * wy
                if w > 0.0:
                    rows_t.append(r)
                    cols_t.append(table[jx + dx, jy + dy, c])
                    vals_t.append(w)
    n_c = gi.size
    Cg = sp.csr_matrix((np.ones(n_c), (np.arange(n_c), gi)), shape=(n_c, ground.ndof))
    Ct = sp.csr_matrix((vals_t, (rows_t, cols_t)), shape=(n_c, track.ndof))
    return Cg, Ct


def couple_track_ground(ground, track, *, f_max_hz: float, constraint_spacing_m: float | None,
                        progress=None, tie_statics: dict | None = None):
    """The damped track on the damped ground (Sec. 5.4, Figure 5-13): a DampedModalSet on
    the ground DOFs followed by the track DOFs (groups ``ground:*`` and ``track:*``).

    Without ``tie_statics``: rigid ties (:func:`railvib.modal.couple_damped`) at the
    ``constraint_spacing_m`` lattice (Sec. 3.10). With ``tie_statics``
    (:func:`railvib.statics.tie_flexibilities`' blocks: the full track's and the full
    ground's static flexibility at every ground surface DOF under the track, and the
    track's from the rail to those ties): every one of those DOFs is tied, each side
    moving by the residual flexibility its modes leave there
    (:func:`residual_tie_flexibilities`, :func:`railvib.flexcouple.couple_damped_flexible`);
    ``constraint_spacing_m`` is then not used.
    """
    from railvib import modal
    from railvib.flexcouple import couple_damped_flexible

    say = progress or (lambda s: None)
    spacing = None if tie_statics is not None else constraint_spacing_m
    Cg, Ct = track_ground_constraints(ground, track, constraint_spacing_m=spacing)
    comp = ground.component[Cg.indices]
    counts = ", ".join(f"{c} {int(np.count_nonzero(comp == i))}" for i, c in enumerate("xyz"))
    if tie_statics is None:
        say(f"track-ground coupling: {ground.n_modes} ground + {track.n_modes} track damped modes, "
            f"{Cg.shape[0]} interface constraints ({counts}), keeping |lambda| <= 2 pi {f_max_hz} Hz")
        out = modal.couple_damped(ground, track, Cg, Ct, f_max_hz, names=("ground", "track"))
        h = out.attrs["health"]
        say(f"  -> {out.n_modes} modes ({h.get('n_real_eigenvalues', 0)} real), constraint rank "
            f"{h.get('constraint_rank')} of {2 * Cg.shape[0]} rows, "
            f"orthogonality error {h.get('orthogonality_error'):.2e}")
        return out
    H, cross, rh = residual_tie_flexibilities(ground, track, Cg, Ct, tie_statics)
    say(f"track-ground coupling: {ground.n_modes} ground + {track.n_modes} track damped modes tied at every "
        f"ground surface DOF under the track ({Cg.shape[0]}: {counts}) through their residual flexibility; "
        f"residual eigenvalues ground {rh['ground_residual_min_eigenvalue_m_n']:.3g} to "
        f"{rh['ground_residual_max_eigenvalue_m_n']:.3g} m/N, track {rh['track_residual_min_eigenvalue_m_n']:.3g} "
        f"to {rh['track_residual_max_eigenvalue_m_n']:.3g} m/N (negative parts removed: "
        f"{rh['ground_residual_clipped_fraction']:.3g}, {rh['track_residual_clipped_fraction']:.3g}); "
        f"keeping |lambda| <= 2 pi {f_max_hz} Hz")
    out = couple_damped_flexible(ground, track, Cg, Ct, H, f_max_hz, names=("ground", "track"),
                                 b_cross=(track.group("rail"), cross))
    out.attrs["health"].update(rh)
    h = out.attrs["health"]
    say(f"  -> {out.n_modes} modes ({h.get('n_real_eigenvalues', 0)} real), {h['n_unstable_dropped']} unstable "
        f"dropped, orthogonality error {h.get('orthogonality_error', float('nan')):.2e}")
    return out


def residual_tie_flexibilities(ground, track, Cg, Ct, tie_statics: dict):
    """Residual flexibilities of the track-ground ties: what each side's damped modes
    do not carry of its full static flexibility there.

    ``H = psd(G_cc - Cg F_g Cg^T) + psd(F_cc - Ct F_t Ct^T)`` (m/N, n_ties square) and the
    track's rail-to-tie cross residual ``F_rc - F_t[rail] Ct^T`` (m/N, n_rail x n_ties),
    with ``F_x = 2 Re sum_r u_r w_r^T / (-lambda_r)`` each side's modal static
    flexibility (:func:`railvib.statics.modal_static_flexibility`) and ``psd`` the
    nearest positive semi-definite matrix (a cut modal series of a Ritz model leaves a
    positive semi-definite residual; the ground's held SBP layers are joined in the
    full model as in the modal one up to the layers' closures, so round-off-sized
    negative parts are removed and reported). The blocks of ``tie_statics`` are in the
    ties' order of :func:`railvib.statics.tie_flexibilities` and are matched to
    ``Cg``'s rows by the tied DOFs' coordinates and components.

    Returns
    -------
    H : (n_ties, n_ties), cross : (n_rail, n_ties), health : dict
    """
    from railvib.statics import modal_static_flexibility, nearest_psd

    for name, d in (("ground", ground), ("track", track)):
        if getattr(d, "n_jordan", 0):
            raise ValueError(f"the {name} has {d.n_jordan} Jordan (rigid or critically damped) modes; "
                             "a residual flexibility needs a fixed set")
    gi = Cg.indices
    key = lambda c, k: (round(float(c[0]), 6), round(float(c[1]), 6), round(float(c[2]), 6), int(k))  # noqa: E731
    where = {key(c, k): i for i, (c, k) in enumerate(zip(np.asarray(tie_statics["tie_coords"]),
                                                         np.asarray(tie_statics["tie_component"])))}
    try:
        perm = np.array([where[key(ground.coords[i], ground.component[i])] for i in gi])
    except KeyError as err:
        raise ValueError(f"the tie statics do not hold the ground DOF {err.args[0]} (x, y, z in m, component) "
                         "that the track is tied to: they were computed for another ground or track") from None
    if perm.size != len(where):
        raise ValueError(f"the tie statics hold {len(where)} ties, the coupling {perm.size}")
    G_cc = np.asarray(tie_statics["G_cc"], float)[np.ix_(perm, perm)]
    F_cc = np.asarray(tie_statics["F_cc"], float)[np.ix_(perm, perm)]
    F_rc = np.asarray(tie_statics["F_rc"], float)[:, perm]
    rail = track.group("rail")
    if F_rc.shape[0] != rail.size:
        raise ValueError(f"the tie statics hold {F_rc.shape[0]} rail DOFs, the track's rail group {rail.size}")
    gU, gW = Cg @ ground.shapes, Cg @ ground.left
    tU, tW = Ct @ track.shapes, Ct @ track.left
    Hg, g_min, g_max, g_clip = nearest_psd(G_cc - modal_static_flexibility(ground.eigenvalues, gU, gW))
    Ht, t_min, t_max, t_clip = nearest_psd(F_cc - modal_static_flexibility(track.eigenvalues, tU, tW))
    cross = F_rc - modal_static_flexibility(track.eigenvalues, track.shapes[rail], tW)
    health = dict(n_ties=int(gi.size), ground_residual_min_eigenvalue_m_n=g_min,
                  ground_residual_max_eigenvalue_m_n=g_max, ground_residual_clipped_fraction=g_clip,
                  track_residual_min_eigenvalue_m_n=t_min, track_residual_max_eigenvalue_m_n=t_max,
                  track_residual_clipped_fraction=t_clip,
                  ground_modal_share_of_tie_flexibility=float(1.0 - np.trace(Hg) / np.trace(G_cc)))
    return Hg + Ht, cross, health


# --------------------------------------------------------------------------- IRFs in modal form
@dataclass(frozen=True, eq=False)
class ModalIRF:
    """Impulse response functions of the coupled system in modal form (Sec. 5.5).

    ``h_ij(t) = 2 Re sum_r U_ir W_jr exp(lambda_r t)`` (m/(N s)) for a unit impulse
    (N s) at rail node j; the receiver velocity IRF is ``2 Re sum_r V_ir lambda_r
    W_jr exp(lambda_r t)`` (m/s per N s). The thesis samples these functions and
    convolves them; :mod:`railvib.response` advances the same sums exactly per time step.

    Attributes
    ----------
    eigenvalues : (n,) complex, 1/s
    rail_u, rail_w : (n_rail, n) complex
        Right (displacement) and left (force) shapes at the vertical rail DOFs,
        m sqrt(s/kg).
    rail_y_m : (n_rail,) float, rail node positions along the track, increasing, m
    receiver_u : (n_receivers, 3, n) complex
        Right shapes at the receivers' x, y, z DOFs.
    receiver_xy_m : (n_receivers, 2) float, receiver positions used (nearest DOFs), m
    rail_residual : (n_rail, n_rail) float or None, m/N
        Static correction of the rail nodes for the truncated track modes
        (:func:`railvib.track.modes.rail_residual_flexibility`): a quasi-static
        (instantaneous) term added to the rail displacements by the response; it is
        not part of the sampled IRFs.
    attrs : dict
    """

    eigenvalues: np.ndarray
    rail_u: np.ndarray
    rail_w: np.ndarray
    rail_y_m: np.ndarray
    receiver_u: np.ndarray
    receiver_xy_m: np.ndarray
    rail_residual: np.ndarray | None = None
    attrs: dict = field(default_factory=dict)

    UNITS = {"eigenvalues": "1/s", "rail_u": "m sqrt(s/kg)", "rail_w": "m sqrt(s/kg)", "rail_y_m": "m",
             "receiver_u": "m sqrt(s/kg)", "receiver_xy_m": "m",
             "rail_residual": "m/N"}

    def replace(self, **changes):
        """A copy with fields replaced."""
        import dataclasses

        return dataclasses.replace(self, **changes)

    def rail_irf(self, t_s, out_nodes=None, in_nodes=None) -> np.ndarray:
        """Rail displacement IRFs ``h[i, j, k]`` (m/(N s)) at times ``t_s`` (s, >= 0)."""
        out_nodes = np.arange(self.rail_y_m.size) if out_nodes is None else np.asarray(out_nodes)
        in_nodes = np.arange(self.rail_y_m.size) if in_nodes is None else np.asarray(in_nodes)
        e = np.exp(np.multiply.outer(self.eigenvalues, np.asarray(t_s, float)))
        p = self.rail_u[out_nodes][:, None, :] * self.rail_w[in_nodes][None, :, :]
        return 2.0 * np.real(p @ e)

    def receiver_velocity_irf(self, t_s, in_nodes=None) -> np.ndarray:
        """Receiver velocity IRFs ``g[i, c, j, k]`` (m/s per N s): receiver i, component c."""
        in_nodes = np.arange(self.rail_y_m.size) if in_nodes is None else np.asarray(in_nodes)
        e = np.exp(np.multiply.outer(self.eigenvalues, np.asarray(t_s, float))) * self.eigenvalues[:, None]
        p = self.receiver_u[:, :, None, :] * self.rail_w[in_nodes][None, None, :, :]
        return 2.0 * np.real(p @ e)

    def save(self, path) -> None:
        """Write to HDF5 atomically (kind ``"ModalIRF"``)."""
        from railvib import h5io

        with h5io.atomic_h5(path) as h5:
            h5io.write_header(h5, "ModalIRF", provenance=self.attrs.get("provenance"),
                              health=self.attrs.get("health"), units=self.UNITS)
            for name in ("eigenvalues", "rail_u", "rail_w", "rail_y_m", "receiver_u", "receiver_xy_m"):
                h5.create_dataset(name, data=getattr(self, name))
            if self.rail_residual is not None:
                h5.create_dataset("rail_residual", data=self.rail_residual)

    @classmethod
    def load(cls, path) -> "ModalIRF":
        """Read a ModalIRF written by :meth:`save` (StageFileError for a bad file)."""
        from railvib import h5io

        names = ("eigenvalues", "rail_u", "rail_w", "rail_y_m", "receiver_u", "receiver_xy_m")
        with h5io.open_stage(path, "ModalIRF") as h5:
            h5io.require(h5, names)
            data = {k: h5[k][()] for k in names}
            data["rail_residual"] = h5["rail_residual"][()] if "rail_residual" in h5 else None
            attrs = {"provenance": h5io.read_json_attr(h5, "provenance"), "health": h5io.read_json_attr(h5, "health")}
        return cls(**data, attrs=attrs)


def modal_irf(coupled, *, rail_group: str = "track:rail", receiver_group: str = "ground:receivers",
              embankment_group: str = "track:receivers", receiver_xy_m=None, rail_residual=None) -> ModalIRF:
    """The rail and receiver rows of the coupled damped modes (Sec. 5.5).

    The rail DOFs at the clamped ends (zero rows) are kept, so that a wheel leaving the
    model sees the rail displacement go continuously to zero. Jordan (rigid) modes are
    not allowed: the coupled track-ground system is fixed. ``rail_residual`` (m/N), in
    the order of ``rail_group``, is reordered with the rail nodes.

    Receivers on an embankment (Table 7-12, Sec. 7.3.6): the track's group
    ``embankment_group`` holds (x, y, z) DOFs of the embankment surface node nearest to
    each receiver that lies on it (:func:`railvib.track.assemble`); each replaces the
    ground receiver nearest in plan (the ground surface under the embankment), so the
    response is read on the embankment's top or slope, not on the ground below. The
    health lists them (``receivers_on_embankment``: index, x, z of the node used, m).
    """
    if coupled.n_jordan:
        raise ValueError(f"the coupled system has {coupled.n_jordan} Jordan (rigid or critically damped) modes; "
                         "modal_irf expects a fixed system")
    rail = coupled.group(rail_group)
    y = coupled.coords[rail, 1]
    order = np.argsort(y, kind="stable")
    rail, y = rail[order], y[order]
    if rail_residual is not None:
        rail_residual = np.asarray(rail_residual, float)
        if rail_residual.shape != (rail.size, rail.size):
            raise ValueError(f"rail_residual must have shape ({rail.size}, {rail.size}) (the rail group); "
                             f"got {rail_residual.shape}")
        rail_residual = rail_residual[np.ix_(order, order)]
    recv = coupled.group(receiver_group).reshape(-1, 3)
    if not np.array_equal(coupled.component[recv], np.tile([0, 1, 2], (recv.shape[0], 1))):
        raise ValueError(f"group {receiver_group!r} must hold (x, y, z) DOFs per receiver")
    on_embankment = []
    if embankment_group in coupled.groups and coupled.group(embankment_group).size:
        emb = coupled.group(embankment_group).reshape(-1, 3)
        if not np.array_equal(coupled.component[emb], np.tile([0, 1, 2], (emb.shape[0], 1))):
            raise ValueError(f"group {embankment_group!r} must hold (x, y, z) DOFs per receiver")
        recv = recv.copy()
        for dofs in emb:
            d = np.linalg.norm(coupled.coords[recv[:, 2], :2] - coupled.coords[dofs[2], :2], axis=1)
            i = int(np.argmin(d))
            if any(i == j for j, _, _ in on_embankment):
                raise ValueError(f"two embankment receivers replace ground receiver {i}")
            recv[i] = dofs
            on_embankment.append((i, float(coupled.coords[dofs[2], 0]), float(coupled.coords[dofs[2], 2])))
    xy = coupled.coords[recv[:, 2], :2] if receiver_xy_m is None else np.asarray(receiver_xy_m, float)
    attrs = {"health": {"n_modes": int(coupled.n_modes), "n_rail_nodes": int(rail.size),
                        "n_receivers": int(recv.shape[0]),
                        "max_natural_freq_hz": float(np.abs(coupled.eigenvalues).max() / (2 * np.pi))
                        if coupled.n_modes else 0.0,
                        "rail_residual": rail_residual is not None,
                        "receivers_on_embankment": [dict(index=i, x_m=x, z_m=z) for i, x, z in on_embankment],
                        "min_damping_ratio": float((-coupled.eigenvalues.real / np.abs(coupled.eigenvalues)).min())
                        if coupled.n_modes else 0.0}}
    return ModalIRF(eigenvalues=coupled.eigenvalues.copy(), rail_u=coupled.shapes[rail].copy(),
                    rail_w=coupled.left[rail].copy(), rail_y_m=y.copy(),
                    receiver_u=coupled.shapes[recv].copy(), receiver_xy_m=xy, rail_residual=rail_residual,
                    attrs=attrs)
