"""Geometry of the trench ground of thesis Sec. 8.3, for planning the workflow.

The blocks of layer 1 either side of a trench, the grid they need and the face pairs
that are coupled (:mod:`railvib.trench` builds the ground from them). Standard library
only: the workflow imports this module while Snakemake parses it.
"""

from __future__ import annotations

from dataclasses import dataclass

SBP_MIN_CELLS = 8
"""Fewest cells across a block (railvib.sbp.MIN_CELLS: the two closures must not overlap)."""

INNER, OUTER = "layer_1_inner", "layer_1_outer"
"""Names of the two layer-1 blocks beside the trench (toward the track, beyond it)."""


@dataclass(frozen=True)
class Block:
    """One layer-1 block of the trench ground.

    Parameters
    ----------
    name : group prefix of the block (:data:`INNER`, :data:`OUTER`)
    x0_m : m, the block's face nearest to the track (0 for the inner block)
    width_m : m, its lateral extent
    held_x0 : whether u_x is held on its face x = x0 (the symmetry plane; inner block only)
    """

    name: str
    x0_m: float
    width_m: float
    held_x0: bool

    @property
    def x1_m(self) -> float:
        """m, the block's face farthest from the track."""
        return self.x0_m + self.width_m


def trench_edges(centre_distance_m: float, width_m: float) -> tuple[float, float]:
    """The trench's faces (m from the track centre): ``centre -/+ width / 2``."""
    return centre_distance_m - 0.5 * width_m, centre_distance_m + 0.5 * width_m


def trench_blocks(size_x_m: float, inner_edge_m: float, outer_edge_m: float) -> list[Block]:
    """The two layer-1 blocks either side of a trench spanning ``inner_edge_m`` to
    ``outer_edge_m`` (m from the track centre) in a ground ``size_x_m`` wide; with equal
    edges the blocks touch (no trench: the split ground of the equivalence checks).

    Raises ValueError for edges outside ``0 < inner <= outer < size_x_m``.
    """
    if not (0.0 < inner_edge_m <= outer_edge_m < size_x_m):
        raise ValueError(f"trench edges {inner_edge_m} ... {outer_edge_m} m: allowed 0 < inner <= outer < "
                         f"the ground's width {size_x_m} m")
    return [Block(INNER, 0.0, float(inner_edge_m), True),
            Block(OUTER, float(outer_edge_m), float(size_x_m - outer_edge_m), False)]


def check_block_grid(blocks: list[Block], spacing_x_m: float, min_cells: int | None = None) -> list[int]:
    """Cells across each block at the lateral spacing ``spacing_x_m`` (m).

    Each block edge must be a node of the grid of that spacing (a multiple of it,
    within 1e-9 m), so that the blocks' grid points coincide with the layer below's,
    and each block needs ``min_cells`` cells (default :data:`SBP_MIN_CELLS`).
    Raises ValueError naming the block and the spacing that would fit.
    """
    n_min = SBP_MIN_CELLS if min_cells is None else int(min_cells)
    cells = []
    for b in blocks:
        for edge in (b.x0_m, b.x1_m):
            k = edge / spacing_x_m
            if abs(k - round(k)) * spacing_x_m > 1e-9:
                raise ValueError(f"{b.name}: its edge x = {edge} m is not a node of the {spacing_x_m} m lateral "
                                 f"grid of the layer below; allowed: a lateral spacing that divides the block "
                                 f"edges ({_dividing_spacing(blocks, spacing_x_m)} m fits)")
        n = int(round(b.width_m / spacing_x_m))
        if n < n_min:
            raise ValueError(f"{b.name}: {b.width_m} m wide is {n} cells at {spacing_x_m} m; the sbp4 closures "
                             f"need at least {n_min}")
        cells.append(n)
    return cells


def _dividing_spacing(blocks: list[Block], spacing_x_m: float) -> float:
    """The largest spacing <= ``spacing_x_m`` of the form spacing / k dividing every edge."""
    for k in range(1, 65):
        h = spacing_x_m / k
        if all(abs(e / h - round(e / h)) * h < 1e-9 for b in blocks for e in (b.x0_m, b.x1_m)):
            return h
    return spacing_x_m / 64


def lateral_spacing(edges_m, spacing_m: float) -> float:
    """The lateral grid spacing (m) of a ground whose block edges are ``edges_m``: the
    largest ``spacing_m / k`` (k = 1, 2, ...) of which every edge is a multiple."""
    blocks = [Block("edge", 0.0, float(e), True) for e in edges_m]
    return _dividing_spacing(blocks, spacing_m)


def ground_interfaces(names: list[str], *, touching: bool = False) -> list[tuple[str, str, str, str]]:
    """The coupled face pairs ``(upper, face, lower, face)`` of a ground whose sets are
    ``names`` (top to bottom; the two trench blocks :data:`INNER`, :data:`OUTER` first
    when present): each layer-1 block's bottom on layer 2's top, each layer's bottom
    on the next one's top, and, with ``touching`` (blocks without a trench between
    them), the inner block's face x = x_in on the outer one's face x = x_out. The
    trench's faces and layer 2's top under the trench appear in no pair: they are free.
    """
    names = list(names)
    blocks = [n for n in names if n in (INNER, OUTER)]
    layers = [n for n in names if n not in (INNER, OUTER)]
    pairs = []
    if blocks:
        if not layers:
            raise ValueError("the trench blocks need a layer below them")
        pairs += [(blk, "face_z1", layers[0], "face_z0") for blk in blocks]
        if touching:
            pairs.append((INNER, "face_x1", OUTER, "face_x0"))
    pairs += [(layers[k], "face_z1", layers[k + 1], "face_z0") for k in range(len(layers) - 1)]
    return pairs
