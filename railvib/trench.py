"""The trench ground of thesis Sec. 8.3: layer 1 split into two blocks around an open trench.

The thesis models an open trench 3 m deep (the whole first layer) centred 10.5 m from
the track by dividing the first soil layer into two finite-difference blocks, one on
each side of the trench (10 and 14 m wide for the 1.0 m trench, 9.5 and 13.5 m for the
2.0 m one, in its 25 m wide ground), each coupled to the layer below by the same modal
coupling as the layers (Secs. 3.7, 5.4). The trench's faces are free: no constraint row
acts on the inner block's face x = x_in, the outer block's face x = x_out or the part
of layer 2's top face under the trench.

What this module adds to the layer chain (:mod:`railvib.ground`):

* :func:`railvib.trenchplan.trench_blocks`: the two blocks of layer 1 (x extent, which faces are held).
  The inner block reaches the symmetry plane: its ends y = 0, y = L_y and u_x on
  x = 0 are held in its FD problem (:data:`railvib.soil.HELD_FACES`). The outer block
  does not: only its ends are held (:data:`railvib.soil.HELD_ENDS`); its face
  x = L_x gets the absorbing dampers like the layers' (Sec. 3.9).
* :func:`railvib.ground.place_layer` with ``x0_m``: a block's modes moved to its x and z
  position.
* :func:`face_rows`: coupling rows between a face of one block and a face of another
  at every point of the first. Where the two staggered SBP grids share a point and
  component the row is a selection; the grid points of a block's edge that the other
  grid does not carry are tied to the other face's field interpolated there (Lagrange,
  :data:`INTERPOLATION_POINTS` points along the line of that component). On the SBP
  grid (:mod:`railvib.sbp`) every displacement lies on the nodes along its own axis and
  on the centres with both end points along the others, so when the block's edges are
  nodes of the layer below (the edge a multiple of its spacing) its u_x points all
  coincide with the layer's, and of u_y and u_z only the block's two end points (on
  the edges) are not layer points: those are interpolated. The interpolation reads
  layer 2's top face on both sides of the edge (under the trench too: layer 2 is not
  cut, its field is smooth there); no row ties a layer-2 point under the trench to
  anything else.
* :func:`couple_blocks`: the blocks and layers coupled by a list of face pairs
  (:func:`railvib.trenchplan.ground_interfaces`), in one reduction (:func:`railvib.modal.join`), with the
  even/odd split about y = L_y / 2 of :func:`railvib.ground.couple_layers`.
* :func:`chain_dofs`, :func:`coupling_dofs`: the DOFs the later stages and the
  coupling read (the surface of both blocks, the far side, the bottom).

Grid: the blocks' edges must be nodes of the layers' lateral grid, and each block
needs at least :data:`railvib.sbp.MIN_CELLS` cells across
(:func:`railvib.trenchplan.check_block_grid`).
With the default 1.0 m grid the 1.0 m trench at 10.5 m (edges 10 m and 11 m) fits;
the 2.0 m trench (edges 9.5 m and 11.5 m) needs a 0.5 m lateral spacing.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from railvib.modalset import ModalSet
from railvib.trenchplan import (INNER, OUTER, Block, check_block_grid, ground_interfaces,  # noqa: F401
                                lateral_spacing, trench_blocks, trench_edges)

INTERPOLATION_POINTS = 4
"""Points of the Lagrange interpolation of an edge point's displacement on the other
face (4: cubic, the order of the interior stencils)."""


def _lagrange_weights(x: float, nodes: np.ndarray) -> np.ndarray:
    """Weights w with sum_k w_k f(nodes_k) = p(x), p the interpolating polynomial."""
    w = np.ones(nodes.size)
    for k in range(nodes.size):
        others = np.delete(nodes, k)
        w[k] = np.prod((x - others) / (nodes[k] - others))
    return w


def face_rows(upper: ModalSet, lower: ModalSet, upper_face: str, lower_face: str, *,
              points: int = INTERPOLATION_POINTS, tol_m: float = 1e-6):
    """Coupling rows ``Ca u_a = Cb u_b`` at every DOF of ``upper``'s face ``upper_face``.

    Each DOF of that face is tied to the DOF of ``lower``'s face ``lower_face`` at the
    same point and component, or, where ``lower`` has none there, to ``lower``'s field
    on that face interpolated along the one in-face direction in which the point lies
    between ``lower``'s points of the same component (Lagrange through the ``points``
    nearest; no extrapolation).

    Parameters
    ----------
    upper, lower : ModalSet
        Placed blocks and layers (:func:`railvib.ground.place_layer`); the
        faces must lie in the same plane.
    upper_face, lower_face : str
        Group names (``"face_z1"``, ``"face_x0"``, ...).

    Returns
    -------
    Ca : csr (n, upper.ndof); Cb : csr (n, lower.ndof); n_interpolated : int

    Raises
    ------
    ValueError
        If a point of ``upper``'s face lies off ``lower``'s face.
    """
    from railvib.ground import match_dofs

    iu, il = upper.group(upper_face), lower.group(lower_face)
    if iu.size == 0 or il.size == 0:
        raise ValueError(f"no DOFs on {upper_face} or {lower_face}")
    cu, cl = upper.coords[iu], lower.coords[il]
    ku, kl = upper.component[iu], lower.component[il]
    a, b = match_dofs(cu, ku, cl, kl, tol_m)
    rows_a = list(iu[a])
    cols_b, vals_b, row_of = list(il[b]), [1.0] * a.size, list(range(a.size))
    matched = np.zeros(iu.size, bool)
    matched[a] = True
    n_interp = 0
    for j in np.flatnonzero(~matched):
        p, c = cu[j], ku[j]
        same = kl == c
        for axis in range(3):
            rest = [d for d in range(3) if d != axis]
            line = np.flatnonzero(same & np.all(np.abs(cl[:, rest] - p[rest]) < tol_m, axis=1))
            if line.size >= 2 and cl[line, axis].min() - tol_m <= p[axis] <= cl[line, axis].max() + tol_m:
                break
        else:
            raise ValueError(f"{upper_face} point {p.tolist()} (component {'xyz'[c]}) lies off {lower_face} "
                             "of the set below: the blocks' grids or extents do not match the layer's")
        x = cl[line, axis]
        near = line[np.argsort(np.abs(x - p[axis]), kind="stable")[:points]]
        w = _lagrange_weights(float(p[axis]), cl[near, axis])
        r = len(rows_a)
        rows_a.append(iu[j])
        cols_b += list(il[near])
        vals_b += list(w)
        row_of += [r] * near.size
        n_interp += 1
    n = len(rows_a)
    ca = sp.csr_matrix((np.ones(n), (np.arange(n), rows_a)), shape=(n, upper.ndof))
    cb = sp.csr_matrix((vals_b, (row_of, cols_b)), shape=(n, lower.ndof))
    return ca, cb, n_interp


def _names(sets: list[ModalSet]) -> list[str]:
    from railvib.ground import _layer_names

    return _layer_names(sets)


def ground_rows(sets: list[ModalSet], interfaces) -> tuple[sp.csr_matrix, list, int]:
    """Coupling rows ``[.., Ca, .., -Cb, ..]`` of every face pair of ``interfaces``
    (names of :func:`ground_interfaces`) on the concatenated DOFs of ``sets``.

    Returns the (n_c, sum of ndof) matrix, the rows per pair and the number of
    interpolated rows.
    """
    names = _names(sets)
    index = {n: i for i, n in enumerate(names)}
    offsets = np.concatenate([[0], np.cumsum([ms.ndof for ms in sets])]).astype(int)
    n_total = int(offsets[-1])
    rows, counts, n_interp = [], [], 0
    for up, uf, lo, lf in interfaces:
        if up not in index or lo not in index:
            raise ValueError(f"interface {up}:{uf} - {lo}:{lf}: the sets are {names}")
        i, k = index[up], index[lo]
        ca, cb, ni = face_rows(sets[i], sets[k], uf, lf)
        m = sp.hstack([sp.csr_matrix((ca.shape[0], int(offsets[i]))), ca,
                       sp.csr_matrix((ca.shape[0], n_total - int(offsets[i + 1])))], format="csr")
        m = m - sp.hstack([sp.csr_matrix((cb.shape[0], int(offsets[k]))), cb,
                           sp.csr_matrix((cb.shape[0], n_total - int(offsets[k + 1])))], format="csr")
        rows.append(m.tocsr())
        counts.append(int(ca.shape[0]))
        n_interp += ni
    if not rows:
        return sp.csr_matrix((0, n_total)), counts, 0
    return sp.vstack(rows, format="csr"), counts, n_interp


def chain_dofs(sets: list[ModalSet], tol_m: float = 1e-6) -> np.ndarray:
    """The stacked DOFs that the stages after coupling read: the ground surface (every
    set's ``face_z0`` at the top z), the far side (every set's ``face_x1`` at the
    largest x) and the bottom (``face_z1`` at the largest z). For plain layers these are
    those of :func:`railvib.ground.chain_dofs`. Sorted indices into the stacked DOFs."""
    offsets = np.concatenate([[0], np.cumsum([ms.ndof for ms in sets])]).astype(int)
    z_top = min(float(ms.coords[:, 2].min()) for ms in sets)
    z_bot = max(float(ms.coords[:, 2].max()) for ms in sets)
    x_far = max(float(ms.coords[:, 0].max()) for ms in sets)
    parts = []
    for ms, off in zip(sets, offsets):
        for g, axis, at in (("face_z0", 2, z_top), ("face_x1", 0, x_far), ("face_z1", 2, z_bot)):
            idx = ms.group(g)
            parts.append(idx[np.abs(ms.coords[idx, axis] - at) < tol_m] + off)
    return np.unique(np.concatenate(parts)).astype(np.int64)


def coupling_dofs(sets: list[ModalSet], interfaces) -> list[np.ndarray]:
    """Per set, the DOFs :func:`couple_blocks` with ``dofs="chain"`` reads (its rows and
    :func:`chain_dofs`); the sets may be read without modes (``ModalSet.load(path,
    modes=False)``) and then with their shapes on these rows only."""
    from railvib.ground import _per_layer

    offsets = np.concatenate([[0], np.cumsum([ms.ndof for ms in sets])]).astype(int)
    C, _, _ = ground_rows(sets, interfaces)
    return _per_layer(np.unique(np.concatenate([sp.csr_matrix(C).indices, chain_dofs(sets)])), offsets)


def couple_blocks(sets: list[ModalSet], interfaces, *, f_max_hz: float, mirror_split: bool = True,
                  dofs: str = "all", progress=None) -> ModalSet:
    """The blocks and layers coupled at the face pairs ``interfaces`` (Secs. 3.7, 8.3),
    modes to ``f_max_hz``.

    As :func:`railvib.ground.couple_layers` (one reduction, the even/odd split about
    y = L_y / 2 when exact; ``dofs="chain"`` keeps :func:`chain_dofs`), with the rows of
    :func:`ground_rows`. Faces in no pair stay free.
    """
    if dofs not in ("all", "chain"):
        raise ValueError(f"dofs must be 'all' or 'chain'; got {dofs!r}")
    from railvib import ground, modal

    say = progress or (lambda s: None)
    C, counts, n_interp = ground_rows(sets, interfaces)
    say(f"coupling {len(sets)} blocks {_names(sets)}: {[ms.n_modes for ms in sets]} modes, rows per face pair "
        f"{counts} ({n_interp} interpolated), keeping modes <= {f_max_hz} Hz")
    classes, info = ground._split_classes(sets, C, None, mirror_split, say)
    keep = chain_dofs(sets) if dofs == "chain" else None
    out = modal.join(sets, C, f_max_hz, names=_names(sets), classes=classes, dofs=keep, progress=say,
                     mirror=ground._layer_maps(sets, classes, keep, say))
    health = dict(out.attrs.get("health", {}))
    health.update(interface_rows=counts, interpolated_rows=int(n_interp), mirror=info,
                  interfaces=[list(p) for p in interfaces])
    say(f"  -> {out.n_modes} modes, constraint rank {health.get('constraint_rank')}")
    return out.replace(attrs={**out.attrs, "health": health})


def free_faces_rows(C, sets: list[ModalSet], faces, tol_m: float = 1e-6) -> int:
    """Rows of ``C`` that act on the DOFs of ``faces`` (``(set name, face group)``) off the
    faces' bottom edge (the line where the face meets the layer below, which is coupled
    as part of the block's bottom): 0 for traction-free trench faces."""
    names = _names(sets)
    offsets = np.concatenate([[0], np.cumsum([ms.ndof for ms in sets])]).astype(int)
    C = sp.csc_matrix(C)
    n = 0
    for name, face in faces:
        ms = sets[names.index(name)]
        idx = ms.group(face)
        idx = idx[ms.coords[idx, 2] < float(ms.coords[:, 2].max()) - tol_m]
        n += int(np.count_nonzero(np.diff(C[:, idx + offsets[names.index(name)]].tocsr().indptr)))
    return n


__all__ = ["Block", "INNER", "OUTER", "INTERPOLATION_POINTS", "trench_edges", "trench_blocks", "check_block_grid",
           "lateral_spacing", "face_rows", "ground_interfaces", "ground_rows", "chain_dofs",
           "coupling_dofs", "couple_blocks", "free_faces_rows"]
