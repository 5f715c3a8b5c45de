"""Newton's third law and momentum of the two FD schemes on a free 12 x 10 x 8 m block.

    python benchmarks/conservation.py

For each scheme: the largest column sum |t^T K| of a rigid translation t relative to
K's largest entry, the symmetry error, and the momentum a unit impulse gives the block
at each DOF, p(j) = sum_r (t^T M phi_r) psi_r[j] over the rigid modes (right phi, left
psi), on surface and interior DOFs (1 everywhere for a conservative discretisation).
"""
import numpy as np

from railvib import fdgrid
from railvib.material import Material
from railvib.soil import grid_band

E, NU, RHO = 150e6, 0.25, 2000.0
for scheme in ("w-afda", "sbp4"):
    grid = fdgrid.Grid.from_size((12.0, 10.0, 8.0), (1.0, 1.0, 1.0), scheme=scheme)
    k, m = fdgrid.system_matrices(grid, Material(E, NU, RHO))
    xyz, comp = grid.coords()
    t = (comp == 2).astype(float)
    colsum = np.abs(t @ k).max() / abs(k).max()
    sym = abs(k - k.T).max() / abs(k).max()
    phi, psi = grid_band(grid, k, m, lam_max=1.0)      # the rigid modes, right and left
    p = (t @ (m[:, None] * phi)) @ psi.T
    own = comp == 2
    surf = own & (np.abs(xyz[:, 2]) < 1e-9)
    inner = own & np.all((xyz > 0.6) & (xyz < np.array(grid.size) - 0.6), axis=1)
    print(f"{scheme}: rigid modes {phi.shape[1]}, |t^T K|/max|K| {colsum:.3g}, |K-K^T|/max|K| {sym:.3g}, "
          f"momentum of a unit vertical impulse: surface {p[surf].min():.3f}-{p[surf].max():.3f} "
          f"(median {np.median(p[surf]):.3f}), interior {p[inner].min():.3f}-{p[inner].max():.3f}")
