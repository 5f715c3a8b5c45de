"""Structured hexahedral mesh of the half track (sleepers, layers, embankment).

The cross-section (x, z) is a stack of trapezoids, extruded along y.

* **y grid** (common to the rail, sleepers and layers): break points at both
  track ends and at both edges of every sleeper; each interval is split into
  ``ceil(length / mesh_size)`` equal elements. The rail beam has a node at every
  y-grid point. The embankment may use a coarser subset of it.
* **Layer blocks** (ballast, subballast, subgrade, embankment): each is a
  structured block ``(nx, ny, nz)`` whose lateral node lines are skewed:
  ``x = f * hw(z)``, with fixed fractions ``f`` in [0, 1] and ``hw(z)`` the half
  width varying linearly from the top to the bottom of the layer. The break
  fractions (rail position and sleeper end on the top layer, the edge of the
  layer above where a lower layer is wider) are node lines; each segment gets
  ``ceil(width / mesh_size)`` elements measured at the WIDEST level of the layer,
  so no lateral edge exceeds the mesh size; ``nz = ceil(height / mesh_size)``.
  Every element's extent in x, y and z is then at most the mesh size; the
  vertical edges of the skewed outer columns are longer by the side-slope factor
  (sqrt(1 + 1.6^2) = 1.9 for the 1.6:1 slopes of Table 7-2). Elements near the
  top of a widening layer are narrower than the mesh size (down to top/bottom
  width, 0.76 for the ballast of Table 7-2).
* **Sleepers**: rectangular blocks, half sleepers ``0 <= x <= width/2`` RESTING ON
  the top of the top layer (no crib ballast between sleepers; the thesis gives the
  ballast height as the depth under the sleeper and does not describe the crib).
  Their bottom nodes coincide with the ballast top nodes.

Neighbouring layers are meshed independently, so their nodes need not match on
the common face; they are joined by linear constraints ("ties", see
:func:`face_weights`) or by springs (under-ballast mat). Each block has its own
nodes; the global solid node numbering is block after block.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from railvib.track.spec import Material, TrackSpec

#: skfem MeshHex local vertex order as (di, dj, dk) offsets in (x, y, z).
HEX_OFFSETS = ((0, 0, 0), (0, 1, 0), (1, 0, 0), (0, 0, 1), (1, 1, 0), (0, 1, 1), (1, 0, 1), (1, 1, 1))
_TOL = 1e-9


def n_div(length_m: float, h_m: float) -> int:
    """Number of equal elements of size <= ``h_m`` on a segment of ``length_m``."""
    return max(1, math.ceil(length_m / h_m - 1e-9))


def subdivide(breaks: np.ndarray, h_m: float, scale: float = 1.0) -> np.ndarray:
    """Nodes on the break points, each interval split into ``n_div(scale*len, h)`` parts."""
    breaks = np.asarray(breaks, dtype=float)
    out = [breaks[:1]]
    for a, b in zip(breaks[:-1], breaks[1:]):
        out.append(np.linspace(a, b, n_div(scale * (b - a), h_m) + 1)[1:])
    return np.concatenate(out)


def unique_sorted(values, tol: float = _TOL) -> np.ndarray:
    """``values`` sorted, those within ``tol`` (m) of the previous one dropped."""
    v = np.sort(np.asarray(values, dtype=float))
    keep = np.concatenate([[True], np.diff(v) > tol])
    return v[keep]


@dataclass(frozen=True)
class FaceGrid:
    """A structured horizontal face: nodes ``node[i, j]`` at (``x[i]``, ``y[j]``, ``z``)."""

    x: np.ndarray        # (nx+1,) m, increasing from 0
    y: np.ndarray        # (ny,) m, increasing
    z: float             # m (downwards)
    node: np.ndarray     # (nx+1, ny) global solid node index

    def tributary_areas(self) -> np.ndarray:
        """Nodal tributary areas (m^2), shape (nx+1, ny); they sum to the face area."""
        def trib(v):
            d = np.diff(v)
            t = np.zeros(v.size)
            t[:-1] += 0.5 * d
            t[1:] += 0.5 * d
            return t
        return np.outer(trib(self.x), trib(self.y))


@dataclass(frozen=True)
class Block:
    """Hexahedral block of one material; ``p[:, k]`` is global solid node ``offset + k``.

    ``grids`` are the structured node-index arrays (nx+1, ny, nz+1) (global
    indices) of the block's parts (one per sleeper for the sleeper block).
    """

    name: str
    material: Material
    p: np.ndarray        # (3, n_nodes)
    t: np.ndarray        # (8, n_elements), block-local node indices
    offset: int
    grids: tuple

    @property
    def n_nodes(self) -> int:
        """Number of nodes of the block."""
        return self.p.shape[1]

    def face(self, which: str, part: int = 0) -> FaceGrid:
        """Top (k = 0) or bottom (k = nz) face of part ``part`` as a FaceGrid."""
        g = self.grids[part]
        k = 0 if which == "top" else g.shape[2] - 1
        nodes = g[:, :, k]
        loc = nodes - self.offset
        x = self.p[0, loc[:, 0]]
        y = self.p[1, loc[0, :]]
        return FaceGrid(x=x, y=y, z=float(self.p[2, loc[0, 0]]), node=nodes)


def structured_block(fx: np.ndarray, y: np.ndarray, z_top: float, z_bottom: float, nz,
                     hw_top: float, hw_bottom: float, offset: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Nodes and hexes of a skewed structured block.

    Parameters
    ----------
    fx : ndarray (nx+1,)
        Lateral node positions as multiples of the local half width (use
        ``hw_top = hw_bottom = 1`` for a rectangle with ``fx`` in m).
    y : ndarray (ny,)
        Node positions along the track (m).
    z_top, z_bottom : float
        Top and bottom of the block (m, z downwards: ``z_top < z_bottom``).
    nz : int or ndarray
        Element rows through the height (uniform), or the increasing z levels
        (m) from ``z_top`` to ``z_bottom``.
    hw_top, hw_bottom : float
        Half widths (m) at the top and bottom.
    offset : int
        Global index of the block's first node.

    Returns
    -------
    p : ndarray (3, n)
    t : ndarray (8, ne), block-local indices in skfem MeshHex vertex order
    grid : ndarray (nx+1, ny, nz+1), global node indices
    """
    fx, y = np.asarray(fx, float), np.asarray(y, float)
    z = np.linspace(z_top, z_bottom, nz + 1) if np.ndim(nz) == 0 else np.asarray(nz, float)
    nz = z.size - 1
    hw = hw_top + (hw_bottom - hw_top) * (z - z_top) / (z_bottom - z_top)
    F, Y, Z = np.meshgrid(fx, y, z, indexing="ij")
    H = np.broadcast_to(hw[None, None, :], F.shape)
    p = np.vstack([(F * H).ravel(), Y.ravel(), Z.ravel()])
    nx, ny = fx.size - 1, y.size
    idx = np.arange(p.shape[1]).reshape(nx + 1, ny, nz + 1)
    t = np.vstack([idx[di:nx + di, dj:ny - 1 + dj, dk:nz + dk].ravel() for di, dj, dk in HEX_OFFSETS])
    return p, t, idx + offset


@dataclass(frozen=True)
class TrackMesh:
    """The meshed half track.

    Attributes
    ----------
    y : ndarray (ny,)
        The common y grid (m); also the rail nodes.
    rail_z : float
        z of the rail nodes (m): sleeper top minus pad thickness.
    sleeper_centres : ndarray (n_s,)
    blocks : tuple of Block
        ``blocks[0]`` the sleepers (one grid per sleeper), then the layers top to
        bottom, then the embankment if any.
    layer_names : tuple of str
    z_levels : dict
        name -> (z_top, z_bottom) in m.
    """

    y: np.ndarray
    rail_z: float
    sleeper_centres: np.ndarray
    blocks: tuple
    layer_names: tuple
    z_levels: dict

    @property
    def n_solid_nodes(self) -> int:
        """Number of solid nodes over all blocks."""
        return sum(b.n_nodes for b in self.blocks)

    @property
    def n_elements(self) -> int:
        """Number of solid elements over all blocks."""
        return sum(b.t.shape[1] for b in self.blocks)

    def block(self, name: str) -> Block:
        """The block named ``name``; KeyError lists the blocks."""
        for b in self.blocks:
            if b.name == name:
                return b
        raise KeyError(f"no block {name!r}; blocks are {[b.name for b in self.blocks]}")

    @property
    def bottom_block(self) -> Block:
        """The lowest block (the embankment if any)."""
        return self.blocks[-1]


def add_breaks(breaks, extra, min_gap: float) -> np.ndarray:
    """Sorted break points with ``extra`` added, unless within ``min_gap`` of an existing one."""
    out = list(np.asarray(breaks, float))
    for v in np.atleast_1d(np.asarray(extra, float)):
        if np.min(np.abs(np.asarray(out) - v)) > min_gap:
            out.append(float(v))
    return np.sort(np.array(out))


def receiver_y(spec: TrackSpec) -> np.ndarray:
    """Receiver positions along the track (m) that the meshes should hit (embankment only)."""
    e = spec.embankment
    return np.asarray(e.receiver_y_m if e is not None and e.receiver_x_m else (), float)


def y_grid(spec: TrackSpec) -> np.ndarray:
    """Common y grid: nodes at both ends, at every sleeper edge and at embankment receivers (m)."""
    c = np.asarray(spec.sleeper_centres_m)
    half = 0.5 * spec.sleeper_length_m
    breaks = np.concatenate([[0.0], np.ravel(np.column_stack([c - half, c + half])), [spec.length_m]])
    breaks = add_breaks(breaks, receiver_y(spec), 0.25 * spec.mesh_size_m)
    return subdivide(breaks, spec.mesh_size_m)


def y_subgrid(y: np.ndarray, h_m: float, keep_y=()) -> np.ndarray:
    """A subset of the grid ``y`` with spacings of about ``h_m`` (never below the grid's).

    The ends and the grid points nearest to ``keep_y`` are always kept.
    """
    if h_m <= np.diff(y).max() + _TOL:
        return y.copy()
    forced = {0, y.size - 1} | {int(np.argmin(np.abs(y - v))) for v in np.atleast_1d(keep_y)}
    keep = [0]
    for j in range(1, y.size - 1):
        if j in forced or y[j] - y[keep[-1]] >= h_m - _TOL:
            nxt = min((f for f in forced if f > j), default=y.size - 1)
            if j in forced or y[nxt] - y[j] >= 0.5 * h_m:
                keep.append(j)
    keep.append(y.size - 1)
    return y[np.array(sorted(set(keep)))]


def layer_fractions(breaks_m, hw_top: float, hw_bottom: float, h_m: float) -> np.ndarray:
    """Lateral node fractions of a trapezoidal layer; ``breaks_m`` are x at the top."""
    f = unique_sorted(np.concatenate([[0.0, hw_top], np.asarray(breaks_m, float)])) / hw_top
    f = f[(f >= -_TOL) & (f <= 1 + _TOL)]
    return subdivide(f, h_m, scale=max(hw_top, hw_bottom))


def build_mesh(spec: TrackSpec) -> TrackMesh:
    """Mesh the half track of ``spec`` (see the module docstring)."""
    h = spec.mesh_size_m
    y = y_grid(spec)
    # vertical levels, bottom-up from the ground surface z = 0
    stack = list(spec.layers)
    z_levels: dict = {}
    z = 0.0
    if spec.embankment is not None:
        z_levels["embankment"] = (-spec.embankment.height_m, 0.0)
        z = -spec.embankment.height_m
    for ly in reversed(stack):
        z_levels[ly.name] = (z - ly.height_m, z)
        z -= ly.height_m
    z_levels["sleepers"] = (z - spec.sleeper_height_m, z)
    rail_z = z - spec.sleeper_height_m - spec.pad_thickness_m

    blocks = []
    offset = 0
    # layers (sleepers first in the block list, but their columns come from the top layer)
    layer_blocks = []
    top_cols_x = None
    upper_bottom_hw = None
    specs = [(ly.name, ly.height_m, ly.top_width_m, ly.bottom_width_m, ly.material, h) for ly in stack]
    if spec.embankment is not None:
        e = spec.embankment
        specs.append(("embankment", e.height_m, e.top_width_m, e.bottom_width_m, e.material, e.mesh_size_m))
    for i, (name, height, wt, wb, mat, hl) in enumerate(specs):
        hw_t, hw_b = 0.5 * wt, 0.5 * wb
        breaks = []
        if i == 0:
            breaks = [spec.rail_x_m, 0.5 * spec.sleeper_width_m]
        elif upper_bottom_hw < hw_t - _TOL:
            breaks = [upper_bottom_hw]
        zt, zb = z_levels[name]
        zs = n_div(height, hl)
        yl = y
        if name == "embankment":
            # node lines through the receivers: columns on the exposed top, rows on the slope
            rx = np.asarray(spec.embankment.receiver_x_m, float)
            breaks = add_breaks(breaks, rx[rx <= hw_t + _TOL], 0.25 * hl)
            on_slope = rx[(rx > hw_t + _TOL) & (rx <= hw_b + _TOL)]
            zr = zt + (on_slope - hw_t) / (hw_b - hw_t) * height
            zs = subdivide(add_breaks([zt, zb], zr, 0.25 * hl), hl)
            yl = y_subgrid(y, hl, receiver_y(spec))
        fx = layer_fractions(breaks, hw_t, hw_b, hl)
        if i == 0:
            top_cols_x = fx * hw_t
        layer_blocks.append((name, mat, fx, yl, zt, zb, zs, hw_t, hw_b))
        upper_bottom_hw = hw_b

    # sleeper block: one grid per sleeper, columns = top-layer columns under the half sleeper
    sx = top_cols_x[top_cols_x <= 0.5 * spec.sleeper_width_m + _TOL]
    zt, zb = z_levels["sleepers"]
    nz_s = n_div(spec.sleeper_height_m, h)
    ps, ts, gs = [], [], []
    n_loc = 0
    half = 0.5 * spec.sleeper_length_m
    for c in spec.sleeper_centres_m:
        ys = y[(y >= c - half - _TOL) & (y <= c + half + _TOL)]
        p, t, g = structured_block(sx, ys, zt, zb, nz_s, 1.0, 1.0, offset + n_loc)
        ps.append(p)
        ts.append(t + n_loc)
        gs.append(g)
        n_loc += p.shape[1]
    blocks.append(Block("sleepers", spec.sleeper_material, np.hstack(ps), np.hstack(ts), offset, tuple(gs)))
    offset += n_loc
    for name, mat, fx, yl, zt, zb, nz, hw_t, hw_b in layer_blocks:
        p, t, g = structured_block(fx, yl, zt, zb, nz, hw_t, hw_b, offset)
        blocks.append(Block(name, mat, p, t, offset, (g,)))
        offset += p.shape[1]
    return TrackMesh(y=y, rail_z=rail_z, sleeper_centres=np.asarray(spec.sleeper_centres_m),
                     blocks=tuple(blocks), layer_names=tuple(n for n, *_ in layer_blocks), z_levels=z_levels)


def face_weights(master: FaceGrid, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Bilinear interpolation of a structured face at points (x, y).

    Returns
    -------
    inside : ndarray of bool (n,)
        Points within the face (others get no weights).
    nodes : ndarray (n_in, 4)
        Global node indices of the master cell corners.
    w : ndarray (n_in, 4)
        Weights (sum 1); a point on a master node gets weight 1 there.
    """
    x, y = np.asarray(x, float), np.asarray(y, float)
    inside = (x >= master.x[0] - _TOL) & (x <= master.x[-1] + _TOL) & \
             (y >= master.y[0] - _TOL) & (y <= master.y[-1] + _TOL)
    xi, yi = x[inside], y[inside]
    i = np.clip(np.searchsorted(master.x, xi, side="right") - 1, 0, master.x.size - 2)
    j = np.clip(np.searchsorted(master.y, yi, side="right") - 1, 0, master.y.size - 2)
    s = np.clip((xi - master.x[i]) / (master.x[i + 1] - master.x[i]), 0.0, 1.0)
    t = np.clip((yi - master.y[j]) / (master.y[j + 1] - master.y[j]), 0.0, 1.0)
    s = np.where(s < 1e-9, 0.0, np.where(s > 1 - 1e-9, 1.0, s))
    t = np.where(t < 1e-9, 0.0, np.where(t > 1 - 1e-9, 1.0, t))
    nodes = np.column_stack([master.node[i, j], master.node[i + 1, j], master.node[i, j + 1],
                             master.node[i + 1, j + 1]])
    w = np.column_stack([(1 - s) * (1 - t), s * (1 - t), (1 - s) * t, s * t])
    return inside, nodes, w
