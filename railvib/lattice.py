"""Reduced constraint point sets on a face: the lattice rule (thesis Sec. 3.10).

The thesis couples and fixes its blocks at a reduced set of points ("fewer
constraints than retained modes", Sec. 3.10) without printing the set. railvib takes,
per displacement component, the DOF nearest to each node of a regular lattice that
spans the face. The same rule chooses the enrichment load points of the layers
(:mod:`railvib.enrich`), the coupling and fixing rows of the ground chain
(:mod:`railvib.ground`) and the track-ground coupling points (:mod:`railvib.system`),
so that they coincide.
"""

from __future__ import annotations

import numpy as np

#: Tie tolerance (m) of the constraint lattices of the ground chain (:func:`thin_points`).
LATTICE_TIE_TOL_M = 1e-9


def thin_points(coords: np.ndarray, comp: np.ndarray, axes: tuple, spacing_m: float | None,
                tie_tol_m: float | None = None) -> np.ndarray:
    """Indices of the points nearest to a lattice of the given spacing, per component.

    The thesis' reduced set of constraint points (Sec. 3.10): on a face (in-face
    ``axes``), for each displacement component, the DOF nearest to each node of a
    regular lattice of spacing ``spacing_m`` spanning the face. ``None`` keeps all.
    The lattice spans the points' extent, so it is symmetric about the face's
    mid-lines; with ``tie_tol_m`` every DOF within ``tie_tol_m`` m of the nearest
    distance is kept too, so that the selection is as symmetric as the DOFs are (a
    staggered component midway between two lattice-node neighbours is otherwise
    picked on one side only, which breaks the mirror split of the ground chain).
    """
    if spacing_m is None:
        return np.arange(coords.shape[0])
    keep = []
    for c in np.unique(comp):
        idx = np.flatnonzero(comp == c)
        d = lattice_distances(coords[idx][:, axes], spacing_m)
        if tie_tol_m is None:
            keep.append(idx[np.unique(np.argmin(d, axis=0))])
        else:
            keep.append(idx[np.flatnonzero((d <= d.min(axis=0)[None, :] + tie_tol_m).any(axis=1))])
    return np.sort(np.concatenate(keep))


def lattice_distances(pts: np.ndarray, spacing_m: float) -> np.ndarray:
    """Distances (n_pts, n_nodes) in m from points to the nodes of a regular lattice
    of about ``spacing_m`` spanning their bounding box (the thesis' reduced point set)."""
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    axes_pts = [np.linspace(l, h, max(2, int(round((h - l) / spacing_m)) + 1)) for l, h in zip(lo, hi)]
    lattice = np.stack(np.meshgrid(*axes_pts, indexing="ij"), axis=-1).reshape(-1, pts.shape[1])
    return np.linalg.norm(pts[:, None, :] - lattice[None, :, :], axis=2)
